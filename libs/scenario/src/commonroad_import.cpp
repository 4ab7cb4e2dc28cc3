#include "bftsmpc/scenario/commonroad_import.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>

#include "bftsmpc/commonroad/document.hpp"
#include "bftsmpc/commonroad/lanelet_graph.hpp"

namespace bftsmpc::scenario {

namespace cr = bftsmpc::commonroad;

std::vector<EvidenceSource> CommonRoadImportOptions::default_sources() {
  // scenarios/highway_sensors.yaml's two position sensors.
  EvidenceSource camera;
  camera.name = "camera";
  camera.kind = EvidenceKind::measurement;
  camera.position_noise_std_m = 0.3;
  camera.likelihood_std_m = 1.2;
  camera.discount_rate = 0.1;
  camera.perturbation_gain = 0.3;
  camera.perturbation_window_steps = 10;
  EvidenceSource radar = camera;
  radar.name = "radar";
  radar.position_noise_std_m = 0.5;
  radar.likelihood_std_m = 1.5;
  radar.discount_rate = 0.2;
  return {camera, radar};
}

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string fmt(double v, int precision = 3) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

/// Map → scenario frame: p' = R(−φ)(p − o).
struct Frame {
  cr::Point origin;
  double heading = 0.0;
  Vec2 point(cr::Point p) const {
    const double dx = p.x - origin.x, dy = p.y - origin.y, c = std::cos(heading), s = std::sin(heading);
    return {c * dx + s * dy, -s * dx + c * dy};
  }
  std::vector<Vec2> points(const std::vector<cr::Point>& ps) const {
    std::vector<Vec2> out;
    for (auto p : ps) out.push_back(point(p));
    return out;
  }
  double angle(double a) const { return std::remainder(a - heading, 2.0 * kPi); }
};

/// Nearest point of a polyline to p and the direction of its segment.
struct OnLine {
  cr::Point point;
  double heading = 0.0;
  double s = 0.0;  // arc length of the point
};
OnLine nearest_on(const std::vector<cr::Point>& line, cr::Point p) {
  OnLine best;
  double best_d = std::numeric_limits<double>::infinity(), s0 = 0.0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    cr::Point a = line[i], b = line[i + 1];
    const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
    if (l2 < 1e-18) continue;
    const double t = std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0);
    const cr::Point q{a.x + t * dx, a.y + t * dy};
    const double d = std::hypot(p.x - q.x, p.y - q.y);
    if (d < best_d) {
      best_d = d;
      best = {q, std::atan2(dy, dx), s0 + t * std::sqrt(l2)};
    }
    s0 += std::sqrt(l2);
  }
  return best;
}

/// Consecutive points closer than 1 cm merged (Path needs distinct points).
std::vector<Vec2> distinct(std::vector<Vec2> pts) {
  std::vector<Vec2> out;
  for (auto p : pts)
    if (out.empty() || norm(p - out.back()) > 0.01) out.push_back(p);
  return out;
}

TpType tp_type(const std::string& t) {
  if (t == "bicycle") return TpType::cyclist;
  if (t == "pedestrian") return TpType::pedestrian;
  return TpType::vehicle;
}

/// Length × width of an obstacle's shape along its own axes.
Vec2 footprint(const cr::Shape& s) {
  switch (s.kind) {
    case cr::ShapeKind::rectangle: return {s.length_m, s.width_m};
    case cr::ShapeKind::circle: return {2 * s.radius_m, 2 * s.radius_m};
    case cr::ShapeKind::polygon: {
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
      for (auto p : s.points) {
        x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
      }
      return {std::max(x1 - x0, 0.1), std::max(y1 - y0, 0.1)};
    }
  }
  return {1.0, 1.0};
}

/// Recorded states in the scenario frame; velocities from <velocity> along the orientation, or
/// from the positions when the file gives none.
std::vector<RecordedState> recording(const cr::Obstacle& o, const Frame& f, double dt) {
  std::vector<cr::State> states{o.initial};
  states.insert(states.end(), o.trajectory.begin(), o.trajectory.end());
  std::vector<RecordedState> out;
  for (std::size_t i = 0; i < states.size(); ++i) {
    const cr::State& s = states[i];
    RecordedState r;
    r.t_s = s.time_step * dt;
    r.position_m = f.point(s.position);
    r.heading_rad = f.angle(s.orientation_rad);
    if (s.velocity_mps) {
      r.velocity_mps = *s.velocity_mps * Vec2{std::cos(r.heading_rad), std::sin(r.heading_rad)};
    } else if (states.size() > 1) {
      const std::size_t a = i + 1 < states.size() ? i : i - 1, b = a + 1;
      const double span = (states[b].time_step - states[a].time_step) * dt;
      r.velocity_mps = (1.0 / span) * (f.point(states[b].position) - f.point(states[a].position));
    }
    out.push_back(r);
  }
  return out;
}

/// Outline of a lanelet (left bound, right bound reversed) in the scenario frame.
std::vector<Vec2> outline(const cr::Lanelet& l, const Frame& f) {
  std::vector<Vec2> poly = f.points(l.left);
  auto right = f.points(l.right);
  poly.insert(poly.end(), right.rbegin(), right.rend());
  return poly;
}

/// Polygon of a goal shape (rectangles: corners of length × width rotated by its orientation).
std::vector<Vec2> shape_polygon(const cr::Shape& s, const Frame& f) {
  std::vector<cr::Point> pts;
  if (s.kind == cr::ShapeKind::polygon) {
    pts = s.points;
  } else {
    const double c = std::cos(s.orientation_rad), sn = std::sin(s.orientation_rad);
    for (auto [u, v] : {std::pair{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}) {
      const double lx = 0.5 * u * s.length_m, ly = 0.5 * v * s.width_m;
      pts.push_back({s.centre.x + c * lx - sn * ly, s.centre.y + sn * lx + c * ly});
    }
  }
  return f.points(pts);
}

/// The same-direction cross-section of the road at lanelet `id`: right-most first.
std::vector<int> cross_section(const cr::Document& doc, int id) {
  std::vector<int> right, left;
  std::set<int> seen{id};
  for (const cr::Lanelet* l = doc.lanelet(id); l && l->adjacent_right && l->adjacent_right->dir == cr::DrivingDir::same;) {
    if (!seen.insert(l->adjacent_right->lanelet).second) break;
    right.push_back(l->adjacent_right->lanelet);
    l = doc.lanelet(l->adjacent_right->lanelet);
  }
  for (const cr::Lanelet* l = doc.lanelet(id); l && l->adjacent_left && l->adjacent_left->dir == cr::DrivingDir::same;) {
    if (!seen.insert(l->adjacent_left->lanelet).second) break;
    left.push_back(l->adjacent_left->lanelet);
    l = doc.lanelet(l->adjacent_left->lanelet);
  }
  std::vector<int> out(right.rbegin(), right.rend());
  out.push_back(id);
  out.insert(out.end(), left.begin(), left.end());
  return out;
}

/// True if a goal lanelet is `from` or reachable from it along successors (breadth-first, bounded).
bool reaches_goal(const cr::Document& doc, int from, const std::set<int>& goals) {
  std::vector<int> frontier{from};
  std::set<int> seen{from};
  for (int depth = 0; depth < 50 && !frontier.empty(); ++depth) {
    std::vector<int> next;
    for (int id : frontier) {
      if (goals.count(id)) return true;
      if (const cr::Lanelet* l = doc.lanelet(id))
        for (int s : l->successors)
          if (seen.insert(s).second) next.push_back(s);
    }
    frontier = std::move(next);
  }
  return false;
}

/// Candidates of one TP from the lanelet graph (or one straight constant-velocity path when it is
/// on no lanelet in its direction of travel).
std::vector<CandidateSpec> candidates_for(const cr::Document& doc, const cr::Obstacle& o, const Frame& f, double speed,
                                          double reach_m, bool* on_lanelet) {
  std::vector<CandidateSpec> out;
  if (auto lid = cr::locate(doc, o.initial.position, o.initial.orientation_rad)) {
    const double s0 = nearest_on(doc.lanelet(*lid)->centre(), o.initial.position).s;
    for (const auto& lc : cr::lane_candidates(doc, *lid, s0 + reach_m)) {
      auto path = distinct(f.points(lc.path));
      if (path.size() < 2) continue;
      CandidateSpec c;
      c.name = lc.name;
      // Follow: on the lane centre from where the TP is; change: from the measured offset,
      // converging to the neighbour's centre (docs/scenarios.md "Anchoring").
      c.anchor = lc.manoeuvre == cr::Manoeuvre::follow ? Anchor::path : Anchor::measured;
      c.speed_mps = speed;
      c.path = std::move(path);
      out.push_back(std::move(c));
    }
  }
  *on_lanelet = !out.empty();
  if (out.empty()) {
    const Vec2 p = f.point(o.initial.position);
    const double h = f.angle(o.initial.orientation_rad);
    CandidateSpec c;
    c.name = "constant_velocity";
    c.anchor = Anchor::path;
    c.speed_mps = speed;
    c.path = {p, p + std::max(reach_m, 10.0) * Vec2{std::cos(h), std::sin(h)}};
    out.push_back(std::move(c));
  }
  return out;
}

std::string marking_style(const std::string& marking, bool has_neighbour) {
  if (marking.find("dashed") != std::string::npos) return "dashed";
  if (marking.empty()) return has_neighbour ? "dashed" : "solid";
  return "solid";
}

}  // namespace

bool is_commonroad_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".xml";
}

Result<Scenario> import_commonroad(const cr::Document& doc, const std::string& name, const CommonRoadImportOptions& opt,
                                   ImportReport* report) {
  if (!(opt.step_s > 0.0) || opt.horizon_steps < 1 || opt.sources.empty())
    return make_error("import options: step_s=" + fmt(opt.step_s) + " must be > 0, horizon_steps=" +
                      std::to_string(opt.horizon_steps) + " >= 1, and at least one evidence source (got " +
                      std::to_string(opt.sources.size()) + ")");

  ImportReport rep;
  rep.ignored = doc.ignored_summary();
  const cr::PlanningProblem& pp = doc.planning_problems.front();
  const double v0 = pp.initial.velocity_mps.value_or(0.0);

  // The frame: origin at the EV, x along its lanelet (or its heading when it is on none).
  const auto ev_lanelet = cr::locate(doc, pp.initial.position, pp.initial.orientation_rad);
  Frame f{pp.initial.position, pp.initial.orientation_rad};
  if (ev_lanelet) f.heading = nearest_on(doc.lanelet(*ev_lanelet)->centre(), pp.initial.position).heading;

  Scenario sc;
  sc.name = name;
  sc.source_file = doc.file;
  sc.seed = 1;
  sc.simulation.step_s = opt.step_s;
  const double duration_s = (doc.time_steps() - 1) * doc.time_step_s;
  sc.simulation.steps = std::max(1, static_cast<int>(std::floor(duration_s / opt.step_s + 1e-9)));
  sc.tp_model = opt.tp_model;
  sc.observation = opt.observation;
  sc.fusion.time_update = opt.fusion_time_update;
  sc.method = opt.method;
  sc.planner = opt.planner;
  sc.planner.horizon_steps = opt.horizon_steps;
  sc.road.map_frame = MapFrame{{f.origin.x, f.origin.y}, f.heading};

  // Road: every lanelet drawn; the EV's cross-section as the planner's lanes.
  for (const auto& l : doc.lanelets) {
    sc.road.lanelets.push_back({std::to_string(l.id), f.points(l.left), f.points(l.right)});
    sc.road.markings.push_back({marking_style(l.left_marking, l.adjacent_left.has_value()), f.points(l.left)});
    sc.road.markings.push_back({marking_style(l.right_marking, l.adjacent_right.has_value()), f.points(l.right)});
  }
  std::set<int> goal_lanelets;
  for (const auto& g : pp.goals) goal_lanelets.insert(g.lanelets.begin(), g.lanelets.end());
  double y_right = -1.75, y_left = 1.75;
  std::size_t ref_lane = 0;
  if (ev_lanelet) {
    const auto section = cross_section(doc, *ev_lanelet);
    std::size_t own = 0;
    for (std::size_t i = 0; i < section.size(); ++i) {
      const cr::Lanelet& l = *doc.lanelet(section[i]);
      sc.road.lanes.push_back({"lanelet_" + std::to_string(l.id), f.point(nearest_on(l.centre(), pp.initial.position).point).y});
      if (section[i] == *ev_lanelet) own = i;
    }
    y_right = f.point(nearest_on(doc.lanelet(section.front())->right, pp.initial.position).point).y;
    y_left = f.point(nearest_on(doc.lanelet(section.back())->left, pp.initial.position).point).y;
    // The reference lane: the EV's own if its route reaches a goal lanelet, else the nearest whose route does.
    ref_lane = own;
    if (!goal_lanelets.empty() && !reaches_goal(doc, section[own], goal_lanelets)) {
      std::size_t best = section.size();
      for (std::size_t i = 0; i < section.size(); ++i)
        if (reaches_goal(doc, section[i], goal_lanelets) &&
            (best == section.size() || std::abs(static_cast<long>(i) - static_cast<long>(own)) <
                                           std::abs(static_cast<long>(best) - static_cast<long>(own))))
          best = i;
      if (best < section.size()) ref_lane = best;
    }
  } else {
    sc.road.lanes.push_back({"ego_heading", 0.0});
  }

  // Ego.
  sc.ego.length_m = opt.ego_length_m;
  sc.ego.width_m = opt.ego_width_m;
  const double dh = f.angle(pp.initial.orientation_rad);
  sc.ego.initial = {0.0, v0 * std::cos(dh), 0.0, v0 * std::sin(dh)};
  if (sc.ego.initial.vx_mps < opt.vx_mps.lo - 1e-9 || sc.ego.initial.vx_mps > opt.vx_mps.hi + 1e-9)
    return make_error("planningProblem[" + std::to_string(pp.id) + "]: initial longitudinal speed " +
                      fmt(sc.ego.initial.vx_mps) + " m/s is outside the EV's limits [" + fmt(opt.vx_mps.lo) + ", " +
                      fmt(opt.vx_mps.hi) + "]");
  sc.ego.reference_lane = ref_lane;
  sc.ego.limits.y_m = {std::min(y_right + 0.5 * opt.ego_width_m, 0.0), std::max(y_left - 0.5 * opt.ego_width_m, 0.0)};
  sc.ego.limits.vx_mps = opt.vx_mps;
  sc.ego.limits.vy_mps = opt.vy_mps;
  sc.ego.limits.ax_mps2 = opt.ax_mps2;
  sc.ego.limits.ay_mps2 = opt.ay_mps2;

  // Goals in the scenario frame; the reference speed from the goal: its velocity interval's middle,
  // else the speed that reaches the goal position by the middle of its time window, else v0.
  std::optional<double> v_goal;
  for (const auto& g : pp.goals) {
    GoalRegion r;
    r.time_s = {g.time_step.lo * doc.time_step_s, g.time_step.hi * doc.time_step_s};
    for (const auto& s : g.shapes) {
      if (s.kind == cr::ShapeKind::circle) r.circles.push_back({f.point(s.centre), s.radius_m});
      else r.polygons.push_back(shape_polygon(s, f));
    }
    for (int id : g.lanelets) r.polygons.push_back(outline(*doc.lanelet(id), f));
    if (g.velocity_mps) r.speed_mps = Bounds{g.velocity_mps->lo, g.velocity_mps->hi};
    if (g.orientation_rad)
      r.heading_rad = Bounds{g.orientation_rad->lo - f.heading, g.orientation_rad->hi - f.heading};
    if (!v_goal && g.velocity_mps) v_goal = g.velocity_mps->mid();
    if (!v_goal && !r.polygons.empty() && r.time_s.hi > 0) {
      Vec2 c{};
      for (auto p : r.polygons.front()) c = c + (1.0 / r.polygons.front().size()) * p;
      v_goal = norm(c) / std::max(0.5 * (r.time_s.lo + r.time_s.hi), opt.step_s);
    }
    if (!v_goal && !r.circles.empty() && r.time_s.hi > 0)
      v_goal = norm(r.circles.front().centre_m) / std::max(0.5 * (r.time_s.lo + r.time_s.hi), opt.step_s);
    sc.goals.push_back(std::move(r));
  }
  sc.ego.v_ref_mps = std::clamp(v_goal.value_or(v0), opt.vx_mps.lo, opt.vx_mps.hi);

  // How far the reference lane bends away from y = const within the EV's reach.
  const double reach_ev = std::max(v0, sc.ego.v_ref_mps) * (duration_s + opt.horizon_steps * opt.step_s) + 10.0;
  if (ev_lanelet) {
    const int ref_id = std::stoi(sc.road.lanes[ref_lane].name.substr(8));
    const cr::Lanelet& rl = *doc.lanelet(ref_id);
    const double s0 = nearest_on(rl.centre(), pp.initial.position).s;
    auto routes = cr::routes_from(doc, ref_id, s0 + reach_ev, 1);
    const double y_lane = sc.road.lanes[ref_lane].centre_y_m;
    for (auto p : f.points(cr::route_centre(doc, routes.front())))
      if (p.x >= 0.0 && p.x <= reach_ev) rep.reference_lane_deviation_m = std::max(rep.reference_lane_deviation_m, std::abs(p.y - y_lane));
  }

  // TPs: dynamic obstacles replay their recordings; static ones stand.
  const double run_s = duration_s + opt.horizon_steps * opt.step_s;
  for (const auto& o : doc.dynamic_obstacles) {
    if (o.id == pp.id) {
      // The ego's own recording (OSC_PedestrianCollision gives it the planning problem's id).
      rep.ignored.push_back("dynamicObstacle[" + std::to_string(o.id) +
                            "]: has the planning problem's id, so it is the ego's own recording, not a TP");
      continue;
    }
    TpSpec tp;
    tp.id = o.type + "_" + std::to_string(o.id);
    tp.type = tp_type(o.type);
    const Vec2 fp = footprint(o.shape);
    tp.length_m = fp.x;
    tp.width_m = fp.y;
    tp.recorded = recording(o, f, doc.time_step_s);
    tp.initial_position = tp.recorded.front().position_m;
    tp.initial_speed_mps = norm(tp.recorded.front().velocity_mps);
    double vmax = 0.0;
    for (const auto& r : tp.recorded) vmax = std::max(vmax, norm(r.velocity_mps));
    bool on_lanelet = false;
    tp.candidates = candidates_for(doc, o, f, tp.initial_speed_mps, vmax * run_s + opt.path_margin_m, &on_lanelet);
    rep.obstacles_without_lanelet += on_lanelet ? 0 : 1;
    tp.behaviour = {{0.0, 0}};
    sc.tps.push_back(std::move(tp));
    rep.dynamic_tps += 1;
  }
  for (const auto& o : doc.static_obstacles) {
    TpSpec tp;
    tp.id = o.type + "_" + std::to_string(o.id);
    tp.type = TpType::vehicle;
    const Vec2 fp = footprint(o.shape);
    tp.length_m = fp.x;
    tp.width_m = fp.y;
    RecordedState r;
    r.position_m = f.point(o.initial.position);
    r.heading_rad = f.angle(o.initial.orientation_rad);
    tp.recorded = {r};
    tp.initial_position = r.position_m;
    CandidateSpec c;
    c.name = "standing";
    c.anchor = Anchor::path;
    c.path = {r.position_m, r.position_m + 10.0 * Vec2{std::cos(r.heading_rad), std::sin(r.heading_rad)}};
    tp.candidates = {c};
    tp.behaviour = {{0.0, 0}};
    sc.tps.push_back(std::move(tp));
    rep.static_tps += 1;
  }
  if (sc.tps.empty())
    return make_error("no dynamic or static obstacle besides the ego: nothing for the planner to meet (a run needs at least one TP)");
  for (EvidenceSource src : opt.sources) {
    src.tps.clear();
    for (std::size_t t = 0; t < sc.tps.size(); ++t) src.tps.push_back(t);
    sc.evidence.push_back(std::move(src));
  }

  std::ostringstream d;
  d << "CommonRoad " << doc.version << " scenario " << doc.benchmark_id << " (" << doc.file << "): "
    << rep.dynamic_tps << " dynamic + " << rep.static_tps << " static obstacles as TPs, " << doc.lanelets.size()
    << " lanelets, " << duration_s << " s recorded at dt " << doc.time_step_s << " s; EV on "
    << (ev_lanelet ? "lanelet " + std::to_string(*ev_lanelet) : std::string("no lanelet")) << ", reference lane "
    << sc.road.lanes[ref_lane].name << ", v_ref " << fmt(sc.ego.v_ref_mps) << " m/s; the reference lane bends "
    << fmt(rep.reference_lane_deviation_m, 2) << " m away from a straight lane within " << fmt(reach_ev, 3) << " m";
  if (rep.obstacles_without_lanelet > 0)
    d << "; " << rep.obstacles_without_lanelet << " TP(s) on no lanelet in their direction (one constant-velocity candidate)";
  if (doc.planning_problems.size() > 1)
    d << "; planning problem " << pp.id << " used, " << doc.planning_problems.size() - 1 << " more ignored";
  if (!rep.ignored.empty()) {
    d << ". Ignored:";
    for (const auto& i : rep.ignored) d << " " << i << ";";
  }
  sc.description = d.str();
  if (report) *report = rep;
  return sc;
}

Result<Scenario> load_commonroad_scenario(const std::string& path) {
  auto doc = cr::read_file(path);
  if (!doc) return doc.error();
  auto sc = import_commonroad(doc.value(), std::filesystem::path(path).stem().string());
  if (!sc) return make_error(path + ": " + sc.error().message);
  return sc;
}

}  // namespace bftsmpc::scenario
