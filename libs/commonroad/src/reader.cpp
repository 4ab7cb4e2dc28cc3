// CommonRoad XML reader on pugixml (Debian's libpugixml-dev). pugixml rather than tinyxml2 because
// it keeps each node's byte offset in the source (xml_node::offset_debug), which gives the
// "FILE:LINE:" of every message without a second pass over the text.
//
// The walk never stops at a problem: every accessor records an error and returns a neutral value,
// so one run reports everything wrong with a file (as the YAML scenario loader does).

#include <pugixml.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "bftsmpc/commonroad/document.hpp"

namespace bftsmpc::commonroad {

const char* to_string(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::rectangle: return "rectangle";
    case ShapeKind::circle: return "circle";
    case ShapeKind::polygon: return "polygon";
  }
  return "?";
}

std::vector<Point> Lanelet::centre() const {
  std::vector<Point> c;
  const std::size_t n = std::min(left.size(), right.size());
  for (std::size_t i = 0; i < n; ++i) c.push_back({0.5 * (left[i].x + right[i].x), 0.5 * (left[i].y + right[i].y)});
  return c;
}

const Lanelet* Document::lanelet(int id) const {
  for (const auto& l : lanelets)
    if (l.id == id) return &l;
  return nullptr;
}

int Document::time_steps() const {
  int last = 0;
  auto see = [&last](const Obstacle& o) {
    last = std::max(last, o.initial.time_step);
    for (const auto& s : o.trajectory) last = std::max(last, s.time_step);
  };
  for (const auto& o : dynamic_obstacles) see(o);
  for (const auto& o : static_obstacles) see(o);
  for (const auto& p : planning_problems)
    for (const auto& g : p.goals) last = std::max(last, static_cast<int>(std::lround(g.time_step.hi)));
  return last + 1;
}

std::vector<std::string> Document::ignored_summary() const {
  struct Kind {
    int count = 0;
    int first_line = 0;
    std::string reason;
  };
  std::map<std::string, Kind> kinds;
  std::vector<std::string> order;
  for (const auto& ig : ignored) {
    std::string tag = ig.element.substr(ig.element.rfind('.') + 1);
    tag = tag.substr(0, tag.find('['));
    auto [it, fresh] = kinds.try_emplace(tag);
    if (fresh) {
      order.push_back(tag);
      it->second.first_line = ig.line;
      it->second.reason = ig.reason;
    }
    it->second.count += 1;
  }
  std::vector<std::string> out;
  for (const auto& tag : order) {
    const Kind& k = kinds[tag];
    out.push_back(tag + " x" + std::to_string(k.count) + " (first at line " + std::to_string(k.first_line) +
                  "): " + k.reason);
  }
  return out;
}

namespace {

constexpr const char* kNotUsed = "not used by the planner";

std::string trim(const char* s) {
  std::string t(s ? s : "");
  auto b = t.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  auto e = t.find_last_not_of(" \t\r\n");
  return t.substr(b, e - b + 1);
}

class Walker {
 public:
  Walker(std::string file, const std::string& text) : file_(std::move(file)) {
    line_starts_.push_back(0);
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') line_starts_.push_back(i + 1);
  }

  int line_of(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    auto it = std::upper_bound(line_starts_.begin(), line_starts_.end(), static_cast<std::size_t>(offset));
    return static_cast<int>(it - line_starts_.begin());
  }
  int line(const pugi::xml_node& n) const { return line_of(n.offset_debug()); }

  void error(const pugi::xml_node& n, const std::string& path, const std::string& message) {
    errors_.push_back(file_ + ":" + std::to_string(line(n)) + ": " + path + ": " + message);
  }
  void ignore(const pugi::xml_node& n, const std::string& path, const std::string& reason) {
    ignored_.push_back({path, line(n), reason});
  }
  bool ok() const { return errors_.empty(); }
  std::string message() const {
    std::string m;
    for (const auto& e : errors_) m += (m.empty() ? "" : "\n") + e;
    return m;
  }
  std::vector<Ignored> take_ignored() { return std::move(ignored_); }

  /// Checks the element children of `n`: `known` are read by the caller, `skipped` are listed as
  /// ignored with their reason, `silent` are dropped without a note; anything else is an error.
  void children(const pugi::xml_node& n, const std::string& path, const std::set<std::string>& known,
                const std::map<std::string, std::string>& skipped = {}, const std::set<std::string>& silent = {}) {
    for (const auto& c : n.children()) {
      if (c.type() != pugi::node_element) continue;
      const std::string tag = c.name();
      if (known.count(tag) || silent.count(tag)) continue;
      if (auto it = skipped.find(tag); it != skipped.end()) {
        ignore(c, path + "." + tag, it->second);
        continue;
      }
      error(c, path + "." + tag, "unknown element (CommonRoad 2018b/2020a define no <" + tag + "> here)");
    }
  }

  /// The one child `name`; an error if absent (when `required`) or repeated.
  pugi::xml_node child(const pugi::xml_node& n, const std::string& path, const char* name, bool required = true) {
    pugi::xml_node c = n.child(name);
    if (!c) {
      if (required) error(n, path, std::string("missing <") + name + ">");
      return c;
    }
    if (c.next_sibling(name)) error(c.next_sibling(name), path + "." + name, "repeated (expected one)");
    return c;
  }

  double number(const pugi::xml_node& n, const std::string& path) {
    const std::string t = trim(n.child_value());
    if (t.size() == 0) {
      error(n, path, "expected a number, got nothing");
      return 0.0;
    }
    char* end = nullptr;
    errno = 0;
    double v = std::strtod(t.c_str(), &end);
    if (end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v)) {
      error(n, path, "expected a finite number, got '" + t + "'");
      return 0.0;
    }
    return v;
  }
  double number(const pugi::xml_node& parent, const std::string& path, const char* name, double fallback,
                bool required = true) {
    pugi::xml_node c = child(parent, path, name, required);
    return c ? number(c, path + "." + name) : fallback;
  }
  double positive(const pugi::xml_node& parent, const std::string& path, const char* name) {
    double v = number(parent, path, name, 1.0);
    if (parent.child(name) && !(v > 0.0))
      error(parent.child(name), path + "." + name, "must be > 0, got " + trim(parent.child(name).child_value()));
    return v;
  }
  int integer(const pugi::xml_node& n, const std::string& path) {
    double v = number(n, path);
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      error(n, path, "expected an integer, got '" + trim(n.child_value()) + "'");
      return 0;
    }
    return static_cast<int>(v);
  }

  /// A CommonRoad value element: <exact> or <intervalStart> + <intervalEnd>.
  Interval interval(const pugi::xml_node& n, const std::string& path, bool integral = false) {
    children(n, path, {"exact", "intervalStart", "intervalEnd"});
    auto read = [&](const pugi::xml_node& c, const std::string& p) {
      return integral ? static_cast<double>(integer(c, p)) : number(c, p);
    };
    if (auto e = n.child("exact")) {
      if (n.child("intervalStart") || n.child("intervalEnd")) error(n, path, "has both <exact> and an interval");
      double v = read(e, path + ".exact");
      return {v, v};
    }
    auto s = n.child("intervalStart"), e = n.child("intervalEnd");
    if (!s || !e) {
      error(n, path, "expected <exact> or <intervalStart> and <intervalEnd>");
      return {};
    }
    Interval iv{read(s, path + ".intervalStart"), read(e, path + ".intervalEnd")};
    if (iv.lo > iv.hi) error(n, path, "interval [" + fmt(iv.lo) + ", " + fmt(iv.hi) + "] has start > end");
    return iv;
  }

  Point point(const pugi::xml_node& n, const std::string& path) {
    children(n, path, {"x", "y"}, {}, {"z"});
    return {number(n, path, "x", 0.0), number(n, path, "y", 0.0)};
  }

  std::vector<Point> points(const pugi::xml_node& n, const std::string& path, std::size_t min_count) {
    std::vector<Point> out;
    int i = 0;
    for (const auto& p : n.children("point")) out.push_back(point(p, path + ".point[" + std::to_string(++i) + "]"));
    if (out.size() < min_count)
      error(n, path, "has " + std::to_string(out.size()) + " points, needs at least " + std::to_string(min_count));
    return out;
  }

  Shape shape_element(const pugi::xml_node& s, const std::string& path) {
    Shape sh;
    const std::string tag = s.name();
    if (tag == "rectangle") {
      children(s, path, {"length", "width", "orientation", "center"});
      sh.kind = ShapeKind::rectangle;
      sh.length_m = positive(s, path, "length");
      sh.width_m = positive(s, path, "width");
      sh.orientation_rad = number(s, path, "orientation", 0.0, false);
      if (auto c = s.child("center")) sh.centre = point(c, path + ".center");
    } else if (tag == "circle") {
      children(s, path, {"radius", "center"});
      sh.kind = ShapeKind::circle;
      sh.radius_m = positive(s, path, "radius");
      if (auto c = s.child("center")) sh.centre = point(c, path + ".center");
    } else {
      children(s, path, {"point"});
      sh.kind = ShapeKind::polygon;
      sh.points = points(s, path, 3);
    }
    return sh;
  }

  /// An obstacle's <shape>: exactly one rectangle, circle or polygon.
  Shape shape(const pugi::xml_node& n, const std::string& path) {
    children(n, path, {"rectangle", "circle", "polygon"});
    std::vector<Shape> found;
    for (const auto& s : n.children())
      if (s.type() == pugi::node_element && std::string(s.name()) != "")
        if (std::set<std::string>{"rectangle", "circle", "polygon"}.count(s.name()))
          found.push_back(shape_element(s, path + "." + s.name()));
    if (found.size() != 1) {
      error(n, path, "expected exactly one <rectangle>, <circle> or <polygon>, got " + std::to_string(found.size()));
      if (!found.empty()) return found.front();
      Shape unit;
      unit.length_m = unit.width_m = 1.0;
      return unit;
    }
    return found.front();
  }

  /// A state (initial or trajectory). `position` must be a point.
  State state(const pugi::xml_node& n, const std::string& path) {
    static const std::map<std::string, std::string> extra = {
        {"yawRate", kNotUsed},       {"slipAngle", kNotUsed},  {"steeringAngle", kNotUsed},
        {"rollAngle", kNotUsed},     {"rollRate", kNotUsed},   {"pitchAngle", kNotUsed},
        {"pitchRate", kNotUsed},     {"velocityY", kNotUsed},  {"positionZ", kNotUsed},
        {"velocityZ", kNotUsed},     {"rollAngleFront", kNotUsed}, {"rollRateFront", kNotUsed},
        {"velocityYFront", kNotUsed}, {"positionZFront", kNotUsed}, {"velocityZFront", kNotUsed},
        {"rollAngleRear", kNotUsed}, {"rollRateRear", kNotUsed}, {"velocityYRear", kNotUsed},
        {"positionZRear", kNotUsed}, {"velocityZRear", kNotUsed}, {"leftFrontWheelAngularSpeed", kNotUsed},
        {"rightFrontWheelAngularSpeed", kNotUsed}, {"leftRearWheelAngularSpeed", kNotUsed},
        {"rightRearWheelAngularSpeed", kNotUsed}, {"deltaYFront", kNotUsed}, {"deltaYRear", kNotUsed},
        {"curvature", kNotUsed},     {"curvatureChange", kNotUsed}, {"jerk", kNotUsed},
        {"jounce", kNotUsed}};
    children(n, path, {"position", "orientation", "time", "velocity", "acceleration"}, extra);
    State s;
    if (auto p = child(n, path, "position")) {
      const std::string pp = path + ".position";
      children(p, pp, {"point"}, {}, {});
      if (auto pt = child(p, pp, "point")) s.position = point(pt, pp + ".point");
    }
    if (auto o = child(n, path, "orientation")) s.orientation_rad = interval(o, path + ".orientation").mid();
    if (auto t = child(n, path, "time")) {
      Interval iv = interval(t, path + ".time", true);
      if (iv.lo != iv.hi) error(t, path + ".time", "a state's time must be <exact>");
      s.time_step = static_cast<int>(iv.lo);
      if (s.time_step < 0) error(t, path + ".time", "time step " + std::to_string(s.time_step) + " is negative");
    }
    if (auto v = child(n, path, "velocity", false)) s.velocity_mps = interval(v, path + ".velocity").mid();
    if (auto a = child(n, path, "acceleration", false)) s.acceleration_mps2 = interval(a, path + ".acceleration").mid();
    return s;
  }

  int id(const pugi::xml_node& n, const std::string& tag) {
    pugi::xml_attribute a = n.attribute("id");
    if (!a) {
      error(n, tag, "missing attribute id");
      return 0;
    }
    const std::string t = trim(a.value());
    char* end = nullptr;
    long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || end != t.c_str() + t.size()) {
      error(n, tag, "id '" + t + "' is not an integer");
      return 0;
    }
    return static_cast<int>(v);
  }
  int ref(const pugi::xml_node& n, const std::string& path) {
    const std::string t = trim(n.attribute("ref").value());
    char* end = nullptr;
    long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || end != t.c_str() + t.size()) {
      error(n, path, "ref '" + t + "' is not an integer id");
      return 0;
    }
    return static_cast<int>(v);
  }

  static std::string fmt(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

 private:
  std::string file_;
  std::vector<std::size_t> line_starts_;
  std::vector<std::string> errors_;
  std::vector<Ignored> ignored_;
};

struct LaneletRef {
  int id;
  pugi::xml_node at;
  std::string path;
};

Lanelet read_lanelet(Walker& w, const pugi::xml_node& n, std::vector<LaneletRef>& refs) {
  Lanelet l;
  l.id = w.id(n, "lanelet");
  l.line = w.line(n);
  const std::string path = "lanelet[" + std::to_string(l.id) + "]";
  w.children(n, path, {"leftBound", "rightBound", "predecessor", "successor", "adjacentLeft", "adjacentRight", "laneletType"},
             {{"stopLine", kNotUsed},
              {"userOneWay", kNotUsed},
              {"userBidirectional", kNotUsed},
              {"trafficSignRef", "traffic signs are not modelled"},
              {"trafficLightRef", "traffic lights are not modelled"},
              {"speedLimit", kNotUsed},
              {"lineMarking", kNotUsed}});
  auto bound = [&](const char* name, std::vector<Point>& pts, std::string& marking) {
    pugi::xml_node b = w.child(n, path, name);
    if (!b) return;
    const std::string bp = path + "." + name;
    w.children(b, bp, {"point", "lineMarking"});
    pts = w.points(b, bp, 2);
    if (auto m = b.child("lineMarking")) marking = trim(m.child_value());
  };
  bound("leftBound", l.left, l.left_marking);
  bound("rightBound", l.right, l.right_marking);
  if (l.left.size() >= 2 && l.right.size() >= 2 && l.left.size() != l.right.size())
    w.error(n, path, "leftBound has " + std::to_string(l.left.size()) + " points, rightBound " +
                         std::to_string(l.right.size()) + " (they must pair up)");
  int i = 0;
  for (const auto& p : n.children("predecessor")) {
    std::string pp = path + ".predecessor[" + std::to_string(++i) + "]";
    l.predecessors.push_back(w.ref(p, pp));
    refs.push_back({l.predecessors.back(), p, pp});
  }
  i = 0;
  for (const auto& s : n.children("successor")) {
    std::string sp = path + ".successor[" + std::to_string(++i) + "]";
    l.successors.push_back(w.ref(s, sp));
    refs.push_back({l.successors.back(), s, sp});
  }
  auto adjacent = [&](const char* name) -> std::optional<Adjacency> {
    pugi::xml_node a = w.child(n, path, name, false);
    if (!a) return std::nullopt;
    const std::string ap = path + "." + name;
    Adjacency adj;
    adj.lanelet = w.ref(a, ap);
    refs.push_back({adj.lanelet, a, ap});
    const std::string dir = trim(a.attribute("drivingDir").value());
    if (dir == "same") adj.dir = DrivingDir::same;
    else if (dir == "opposite") adj.dir = DrivingDir::opposite;
    else w.error(a, ap, "drivingDir '" + dir + "' is neither 'same' nor 'opposite'");
    return adj;
  };
  l.adjacent_left = adjacent("adjacentLeft");
  l.adjacent_right = adjacent("adjacentRight");
  for (const auto& t : n.children("laneletType")) l.types.push_back(trim(t.child_value()));
  return l;
}

Obstacle read_obstacle(Walker& w, const pugi::xml_node& n, const std::string& tag, bool dynamic) {
  Obstacle o;
  o.id = w.id(n, tag);
  o.line = w.line(n);
  const std::string path = tag + "[" + std::to_string(o.id) + "]";
  w.children(n, path, {"role", "type", "shape", "initialState", "trajectory"},
             {{"occupancySet", "occupancy-set predictions are not recorded behaviour"},
              {"initialSignalState", kNotUsed},
              {"signalSeries", kNotUsed},
              {"initialMetaInformationState", kNotUsed},
              {"metaInformationSeries", kNotUsed}});
  if (auto t = w.child(n, path, "type")) o.type = trim(t.child_value());
  if (auto s = w.child(n, path, "shape")) o.shape = w.shape(s, path + ".shape");
  if (auto s = w.child(n, path, "initialState")) o.initial = w.state(s, path + ".initialState");
  if (auto t = w.child(n, path, "trajectory", false)) {
    if (!dynamic) w.error(t, path + ".trajectory", "a static obstacle has no trajectory");
    w.children(t, path + ".trajectory", {"state"});
    int i = 0, last = o.initial.time_step;
    for (const auto& s : t.children("state")) {
      const std::string sp = path + ".trajectory.state[" + std::to_string(++i) + "]";
      o.trajectory.push_back(w.state(s, sp));
      if (o.trajectory.back().time_step <= last)
        w.error(s, sp + ".time", "time step " + std::to_string(o.trajectory.back().time_step) +
                                     " does not follow the previous state's " + std::to_string(last));
      last = o.trajectory.back().time_step;
    }
    if (i == 0) w.error(t, path + ".trajectory", "has no <state>");
  }
  return o;
}

GoalState read_goal(Walker& w, const pugi::xml_node& n, const std::string& path, std::vector<LaneletRef>& refs) {
  GoalState g;
  w.children(n, path, {"position", "time", "velocity", "orientation"});
  if (auto t = w.child(n, path, "time")) g.time_step = w.interval(t, path + ".time", true);
  if (auto p = w.child(n, path, "position", false)) {
    const std::string pp = path + ".position";
    w.children(p, pp, {"rectangle", "circle", "polygon", "lanelet"});
    int i = 0;
    for (const auto& c : p.children()) {
      if (c.type() != pugi::node_element) continue;
      const std::string tag = c.name();
      const std::string cp = pp + "." + tag + "[" + std::to_string(++i) + "]";
      if (tag == "lanelet") {
        g.lanelets.push_back(w.ref(c, cp));
        refs.push_back({g.lanelets.back(), c, cp});
      } else if (tag == "rectangle" || tag == "circle" || tag == "polygon") {
        g.shapes.push_back(w.shape_element(c, cp));
      }
    }
    if (i == 0) w.error(p, pp, "has no shape and no lanelet");
  }
  if (auto v = w.child(n, path, "velocity", false)) g.velocity_mps = w.interval(v, path + ".velocity");
  if (auto o = w.child(n, path, "orientation", false)) g.orientation_rad = w.interval(o, path + ".orientation");
  return g;
}

PlanningProblem read_problem(Walker& w, const pugi::xml_node& n, std::vector<LaneletRef>& refs) {
  PlanningProblem p;
  p.id = w.id(n, "planningProblem");
  p.line = w.line(n);
  const std::string path = "planningProblem[" + std::to_string(p.id) + "]";
  w.children(n, path, {"initialState", "goalState"});
  if (auto s = w.child(n, path, "initialState")) {
    p.initial = w.state(s, path + ".initialState");
    if (!p.initial.velocity_mps) w.error(s, path + ".initialState", "missing <velocity>");
  }
  int i = 0;
  for (const auto& g : n.children("goalState")) p.goals.push_back(read_goal(w, g, path + ".goalState[" + std::to_string(++i) + "]", refs));
  if (p.goals.empty()) w.error(n, path, "missing <goalState>");
  return p;
}

Result<Document> parse_text(const std::string& text, const std::string& file) {
  pugi::xml_document xml;
  pugi::xml_parse_result pr = xml.load_buffer(text.data(), text.size());
  Walker w(file, text);
  if (!pr) return make_error(file + ":" + std::to_string(w.line_of(pr.offset)) + ": malformed XML: " + pr.description());
  Document doc;
  doc.file = file;
  pugi::xml_node root = xml.document_element();
  if (std::string(root.name()) != "commonRoad") {
    w.error(root, root.name(), "the root element must be <commonRoad>");
    return make_error(w.message());
  }
  const std::string r = "commonRoad";
  doc.version = trim(root.attribute("commonRoadVersion").value());
  if (doc.version != "2018b" && doc.version != "2020a")
    w.error(root, r, "commonRoadVersion '" + doc.version + "' is not supported (supported: 2018b, 2020a)");
  doc.benchmark_id = trim(root.attribute("benchmarkID").value());
  if (doc.benchmark_id.empty()) w.error(root, r, "missing attribute benchmarkID");
  {
    const std::string t = trim(root.attribute("timeStepSize").value());
    char* end = nullptr;
    doc.time_step_s = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size() || !(doc.time_step_s > 0.0) || !std::isfinite(doc.time_step_s)) {
      w.error(root, r, "timeStepSize '" + t + "' must be a number > 0");
      doc.time_step_s = 0.1;
    }
  }
  w.children(root, r, {"lanelet", "obstacle", "staticObstacle", "dynamicObstacle", "planningProblem"},
             {{"location", kNotUsed},
              {"scenarioTags", kNotUsed},
              {"trafficSign", "traffic signs are not modelled"},
              {"trafficLight", "traffic lights are not modelled"},
              {"intersection", "intersection rules are not modelled (the lanelet graph gives the branches)"},
              {"phantomObstacle", "phantom obstacles are not modelled"},
              {"environmentObstacle", "environment obstacles (buildings) are not modelled"}});
  std::vector<LaneletRef> refs;
  // Ids are checked per kind (lanelets, obstacles, planning problems): the XSD wants them unique
  // across the file, but OSC_PedestrianCollision-1_1_T-1 gives an obstacle and its planning
  // problem the same id, and only lanelet ids are referred to.
  std::map<std::string, std::map<int, int>> id_lines;
  auto note_id = [&](const pugi::xml_node& n, int id, const std::string& path) {
    std::string kind = n.name();
    if (kind == "staticObstacle" || kind == "dynamicObstacle") kind = "obstacle";
    if (auto [it, fresh] = id_lines[kind].try_emplace(id, w.line(n)); !fresh)
      w.error(n, path, "duplicate id " + std::to_string(id) + " (also at line " + std::to_string(it->second) + ")");
  };
  for (const auto& c : root.children()) {
    if (c.type() != pugi::node_element) continue;
    const std::string tag = c.name();
    if (tag == "lanelet") {
      doc.lanelets.push_back(read_lanelet(w, c, refs));
      note_id(c, doc.lanelets.back().id, "lanelet[" + std::to_string(doc.lanelets.back().id) + "]");
    } else if (tag == "staticObstacle" || tag == "dynamicObstacle") {
      Obstacle o = read_obstacle(w, c, tag, tag == "dynamicObstacle");
      note_id(c, o.id, tag + "[" + std::to_string(o.id) + "]");
      if (tag == "dynamicObstacle" && c.child("occupancySet") && !c.child("trajectory"))
        w.ignore(c, tag + "[" + std::to_string(o.id) + "]", "a dynamic obstacle with an occupancy set only (no recorded trajectory) is not a TP");
      else (tag == "dynamicObstacle" ? doc.dynamic_obstacles : doc.static_obstacles).push_back(std::move(o));
    } else if (tag == "obstacle") {
      // 2018b: <obstacle><role>static|dynamic</role>…
      const std::string role = trim(c.child("role").child_value());
      const int id = w.id(c, "obstacle");
      const std::string path = "obstacle[" + std::to_string(id) + "]";
      if (role != "static" && role != "dynamic") {
        w.error(c.child("role") ? c.child("role") : c, path + ".role", "role '" + role + "' is neither 'static' nor 'dynamic'");
        continue;
      }
      Obstacle o = read_obstacle(w, c, "obstacle", role == "dynamic");
      note_id(c, o.id, path);
      if (role == "dynamic" && c.child("occupancySet") && !c.child("trajectory"))
        w.ignore(c, path, "a dynamic obstacle with an occupancy set only (no recorded trajectory) is not a TP");
      else (role == "dynamic" ? doc.dynamic_obstacles : doc.static_obstacles).push_back(std::move(o));
    } else if (tag == "planningProblem") {
      doc.planning_problems.push_back(read_problem(w, c, refs));
      note_id(c, doc.planning_problems.back().id, "planningProblem[" + std::to_string(doc.planning_problems.back().id) + "]");
    }
  }
  if (doc.lanelets.empty()) w.error(root, r, "has no <lanelet>");
  if (doc.planning_problems.empty()) w.error(root, r, "has no <planningProblem>");
  for (const auto& ref : refs)
    if (!doc.lanelet(ref.id)) w.error(ref.at, ref.path, "refers to lanelet " + std::to_string(ref.id) + ", which does not exist");
  doc.ignored = w.take_ignored();
  if (!w.ok()) return make_error(w.message());
  return doc;
}

}  // namespace

Result<Document> parse(const std::string& xml_text, const std::string& file_name) {
  return parse_text(xml_text, file_name);
}

Result<Document> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(path + ": cannot read the CommonRoad file: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_text(ss.str(), path);
}

}  // namespace bftsmpc::commonroad
