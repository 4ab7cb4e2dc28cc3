#pragma once
// The CommonRoad XML reader (formats 2018b and 2020a, https://commonroad.in.tum.de): the lanelet
// network, static and dynamic obstacles and the planning problems of one scenario file, as plain
// values in the file's own (global, metric) coordinates. Elements the planner has no use for
// (traffic signs and lights, intersections, phantom and environment obstacles, occupancy-set
// predictions, signal states, location, tags) are read past and listed in Document::ignored.
//
// Errors: every problem of a file is collected and reported at once, one per line, as
// "FILE:LINE: element.path: message" — e.g. "a.xml:12: lanelet[3].leftBound.point[1].x: expected a
// number, got 'abc'". The element path names each element by its tag, with its id or its position
// among its siblings of that tag in brackets.
//
// Units: metres, seconds, radians, m/s; time steps are integers (time = step × time_step_s).
// Thread-safety: plain value types; the readers are pure functions.

#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::commonroad {

struct Point {
  double x = 0.0;
  double y = 0.0;
};

/// A value as CommonRoad writes it: <exact> (lo == hi) or <intervalStart>/<intervalEnd>.
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  double mid() const { return 0.5 * (lo + hi); }
};

enum class DrivingDir { same, opposite };

struct Adjacency {
  int lanelet = 0;
  DrivingDir dir = DrivingDir::same;
};

struct Lanelet {
  int id = 0;
  int line = 0;  ///< line of the <lanelet> element
  /// Bounds, in driving direction; both have the same number (>= 2) of points.
  std::vector<Point> left;
  std::vector<Point> right;
  std::string left_marking;   ///< <lineMarking> of the left bound, "" if none
  std::string right_marking;  ///< <lineMarking> of the right bound, "" if none
  std::vector<int> predecessors;
  std::vector<int> successors;
  std::optional<Adjacency> adjacent_left;
  std::optional<Adjacency> adjacent_right;
  std::vector<std::string> types;  ///< <laneletType> values (2018b files have none)
  /// Centre line: the mean of each pair of bound points.
  std::vector<Point> centre() const;
};

enum class ShapeKind { rectangle, circle, polygon };
const char* to_string(ShapeKind kind);

/// A shape in its own frame (obstacle shapes: centred on the state's position, rotated by its
/// orientation) or in the world (goal positions).
struct Shape {
  ShapeKind kind = ShapeKind::rectangle;
  double length_m = 0.0;         ///< rectangle
  double width_m = 0.0;          ///< rectangle
  double orientation_rad = 0.0;  ///< rectangle
  double radius_m = 0.0;         ///< circle
  Point centre;                  ///< rectangle, circle
  std::vector<Point> points;     ///< polygon, >= 3
};

/// One state of an obstacle or the ego. Interval values are read as their midpoint.
struct State {
  int time_step = 0;
  Point position;
  double orientation_rad = 0.0;
  std::optional<double> velocity_mps;
  std::optional<double> acceleration_mps2;
};

/// CommonRoad's obstacle types (2020a: unknown, car, truck, bus, motorcycle, bicycle, pedestrian,
/// priorityVehicle, train, taxi; static: parkedVehicle, constructionZone, roadBoundary, ...).
struct Obstacle {
  int id = 0;
  int line = 0;
  std::string type;
  Shape shape;
  State initial;
  /// Dynamic obstacles: the recorded states after the initial one, by increasing time step.
  std::vector<State> trajectory;
};

struct GoalState {
  Interval time_step;  ///< required
  std::vector<Shape> shapes;    ///< any of them (world frame)
  std::vector<int> lanelets;    ///< any of them
  std::optional<Interval> velocity_mps;
  std::optional<Interval> orientation_rad;
};

struct PlanningProblem {
  int id = 0;
  int line = 0;
  State initial;
  std::vector<GoalState> goals;  ///< >= 1; reaching any one is reaching the goal
};

/// An element read past: its path, line, and why.
struct Ignored {
  std::string element;
  int line = 0;
  std::string reason;
};

struct Document {
  std::string file;
  std::string version;  ///< "2018b" | "2020a"
  std::string benchmark_id;
  double time_step_s = 0.1;
  std::vector<Lanelet> lanelets;
  std::vector<Obstacle> static_obstacles;
  std::vector<Obstacle> dynamic_obstacles;
  std::vector<PlanningProblem> planning_problems;
  std::vector<Ignored> ignored;

  /// The lanelet with this id, or null.
  const Lanelet* lanelet(int id) const;
  /// Distinct integer time steps 0..T over every obstacle's states and goal time intervals: T + 1.
  int time_steps() const;
  /// One line per kind of ignored element: "trafficSign ×79 (first at line 5): not used by the planner".
  std::vector<std::string> ignored_summary() const;
};

/// Reads a CommonRoad file. Errors: the file cannot be read ("PATH: cannot read the CommonRoad
/// file: <reason>"); malformed XML ("PATH:LINE: malformed XML: <parser message>"); then, all at once:
/// a root that is not <commonRoad> or a commonRoadVersion other than 2018b/2020a; a missing required
/// element or attribute; a value that is not a number (or an integer where one is required); a
/// non-positive timeStepSize, length, width or radius; bounds with fewer than two points or left and
/// right bounds of different lengths; a polygon with fewer than three points; an unknown drivingDir;
/// a duplicate id; a reference (successor, predecessor, adjacency, goal lanelet) to a lanelet that
/// does not exist; trajectory time steps that do not increase; an element CommonRoad does not define.
Result<Document> read_file(const std::string& path);

/// As read_file, from text; `file_name` is used in the messages.
Result<Document> parse(const std::string& xml_text, const std::string& file_name);

}  // namespace bftsmpc::commonroad
