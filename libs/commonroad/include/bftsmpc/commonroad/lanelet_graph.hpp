#pragma once
// The lanelet network as a graph: which lanelet holds a point, the routes that go on from a
// lanelet (one per successor branch at every fork), and the lane candidates of a traffic
// participant (follow its lane, change to the adjacent same-direction lanelet on the left / right),
// each as the centre line of its route.
//
// Thread-safety: pure functions of a Document.

#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/commonroad/document.hpp"

namespace bftsmpc::commonroad {

/// The lanelet that holds `p` and whose direction is closest to `heading_rad` (within
/// `max_heading_error_rad`); if none holds it, the lanelet whose centre line is nearest within
/// `max_offset_m` with such a direction. nullopt if there is none.
std::optional<int> locate(const Document& doc, Point p, double heading_rad, double max_heading_error_rad = 1.2,
                          double max_offset_m = 3.0);

/// True if `p` lies inside the lanelet's polygon (left bound, then right bound reversed).
bool contains(const Lanelet& lanelet, Point p);

/// Length (m) of a lanelet's centre line.
double centre_length(const Lanelet& lanelet);

/// Every route that starts at `start` and follows successors until it is at least `min_length_m`
/// long (counted from the start lanelet's first point) or has no successor; a route branches at
/// every lanelet with several successors. Cycles end a route. At most `max_routes` (the first in
/// depth-first order, successors in file order).
std::vector<std::vector<int>> routes_from(const Document& doc, int start, double min_length_m, std::size_t max_routes = 16);

/// The centre lines of a route's lanelets joined into one polyline (shared end points once).
std::vector<Point> route_centre(const Document& doc, const std::vector<int>& route);

enum class Manoeuvre { follow, left, right };
const char* to_string(Manoeuvre m);

/// A candidate trajectory's path from the lanelet graph.
struct LaneCandidate {
  /// "follow", "left", "right"; with "_<id>…" (the lanelets chosen at each fork) when a manoeuvre
  /// has several routes.
  std::string name;
  Manoeuvre manoeuvre = Manoeuvre::follow;
  std::vector<int> route;
  std::vector<Point> path;  ///< route_centre(route)
};

/// The candidates of a TP on lanelet `start`: follow (every route from `start`), left / right (every
/// route from the adjacent lanelet on that side, if it exists and has the same driving direction).
/// Routes are at least `min_length_m` long (see routes_from). At most `max_candidates`, follow first.
std::vector<LaneCandidate> lane_candidates(const Document& doc, int start, double min_length_m,
                                           std::size_t max_candidates = 16);

}  // namespace bftsmpc::commonroad
