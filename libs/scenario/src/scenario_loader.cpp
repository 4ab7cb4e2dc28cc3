// Strict YAML loader of the scenario format (docs/scenarios.md). Every key is required, unknown and
// duplicate keys are errors, and every problem is collected so a user fixes a file in one pass.
// The checks and messages are the project's one strict reader (bftsmpc/common/yaml_reader.hpp).

#include <algorithm>
#include <cmath>
#include <sstream>

#include "bftsmpc/common/yaml_reader.hpp"
#include "bftsmpc/scenario/commonroad_import.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

const char* to_string(TpType type) {
  switch (type) {
    case TpType::vehicle: return "vehicle";
    case TpType::cyclist: return "cyclist";
    case TpType::pedestrian: return "pedestrian";
  }
  return "?";
}
const char* to_string(Anchor anchor) {
  switch (anchor) {
    case Anchor::path: return "path";
    case Anchor::measured: return "measured";
    case Anchor::progress: return "progress";
  }
  return "?";
}
const char* to_string(EvidenceKind kind) { return kind == EvidenceKind::scripted ? "scripted" : "measurement"; }
const char* to_string(SizeLaw law) {
  return law == SizeLaw::confidence_region ? "confidence_region" : "linearized_gaussian";
}
Result<SizeLaw> parse_size_law(const std::string& name) {
  if (name == "confidence_region") return SizeLaw::confidence_region;
  if (name == "linearized_gaussian") return SizeLaw::linearized_gaussian;
  return make_error("unknown size law '" + name + "' (valid: confidence_region, linearized_gaussian)");
}

std::optional<std::size_t> RoadSpec::lane_index(const std::string& name) const {
  for (std::size_t i = 0; i < lanes.size(); ++i)
    if (lanes[i].name == name) return i;
  return std::nullopt;
}

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

using yaml::Reader;

/// [x, y] point.
Vec2 read_point(Reader& r, const YAML::Node& n, const std::string& p) {
  if (!n.IsSequence() || n.size() != 2) {
    r.error(n, p, "expected a point [x, y], got " + yaml::describe(n));
    return {};
  }
  double lim = 1e6;
  return {r.number_node(n[0], p + "[0]", -lim, lim), r.number_node(n[1], p + "[1]", -lim, lim)};
}

/// [lo, hi] interval within [min, max].
Bounds read_bounds(Reader& r, const YAML::Node& parent, const std::string& path, const std::string& key, double min,
                   double max) {
  YAML::Node at;
  YAML::Node n = Reader::value(parent, key, &at);
  if (!n.IsDefined()) return {};
  std::string p = yaml::join_path(path, key);
  if (!n.IsSequence() || n.size() != 2) {
    r.error(at, p, "expected an interval [lo, hi], got " + yaml::describe(n));
    return {};
  }
  Bounds b{r.number_node(n[0], p + "[0]", min, max), r.number_node(n[1], p + "[1]", min, max)};
  if (b.lo > b.hi) r.error(n, p, "interval [" + fmt(b.lo) + ", " + fmt(b.hi) + "] has lo > hi");
  return b;
}

constexpr double kBig = 1e6;

EgoState read_ego_state(Reader& r, const YAML::Node& n, const std::string& p) {
  EgoState s;
  if (!r.map(n, p, {"x_m", "vx_mps", "y_m", "vy_mps"})) return s;
  s.x_m = r.number(n, p, "x_m", -kBig, kBig);
  s.vx_mps = r.number(n, p, "vx_mps", -100, 100);
  s.y_m = r.number(n, p, "y_m", -kBig, kBig);
  s.vy_mps = r.number(n, p, "vy_mps", -100, 100);
  return s;
}

std::vector<Vec2> read_path(Reader& r, const YAML::Node& parent, const std::string& p, const std::string& key) {
  std::vector<Vec2> pts;
  r.sequence(parent, p, key, 2, 10000, [&](const YAML::Node& item, const std::string& ip, std::size_t) {
    pts.push_back(read_point(r, item, ip));
  });
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (norm(pts[i] - pts[i - 1]) <= 1e-6)
      r.error(parent[key][i], yaml::join_path(p, key) + "[" + std::to_string(i) + "]",
              "point repeats the previous one (consecutive path points must differ)");
  return pts;
}

/// The optional yield_to_ev block of a TP: every key optional (YieldSpec's defaults), unknown keys
/// rejected, ranges checked.
YieldSpec read_yield(Reader& r, const YAML::Node& n, const std::string& p) {
  YieldSpec y;
  const std::vector<std::string> keys = {"time_gap_s",  "min_gap_m", "max_accel_mps2",  "comfort_decel_mps2",
                                         "exponent",    "max_decel_mps2", "lateral_margin_m"};
  if (!r.map(n, p, {}, keys)) return y;
  auto read = [&](const char* key, double& out, double lo, double hi, bool lo_open) {
    if (n[key].IsDefined()) out = r.number(n, p, key, lo, hi, lo_open);
  };
  read("time_gap_s", y.time_gap_s, 0.0, 10.0, false);
  read("min_gap_m", y.min_gap_m, 0.0, 50.0, false);
  read("max_accel_mps2", y.max_accel_mps2, 0.0, 20.0, true);
  read("comfort_decel_mps2", y.comfort_decel_mps2, 0.0, 20.0, true);
  read("exponent", y.exponent, 0.0, 20.0, true);
  read("max_decel_mps2", y.max_decel_mps2, 0.0, 50.0, true);
  read("lateral_margin_m", y.lateral_margin_m, 0.0, 10.0, false);
  return y;
}

}  // namespace

namespace {

/// The keys of an EV (`ego`, and every `other_egos.vehicles` entry besides its `id`) into `e`;
/// `p` is the key path for the messages. `n` by value: yaml-cpp's const operator[] gives an invalid node
/// (which throws on use) for a missing key, the non-const one an undefined node.
void read_ego(Reader& r, YAML::Node n, const std::string& p, const RoadSpec& road, EgoSpec& e) {
  e.length_m = r.number(n, p, "length_m", 0.0, 50.0, true);
  e.width_m = r.number(n, p, "width_m", 0.0, 10.0, true);
  if (n["initial_state"].IsDefined()) e.initial = read_ego_state(r, n["initial_state"], p + ".initial_state");
  e.v_ref_mps = r.number(n, p, "v_ref_mps", 0.0, 100.0);
  std::string lane = r.string(n, p, "reference_lane");
  if (n["reference_lane"].IsScalar()) {
    if (auto idx = road.lane_index(lane)) e.reference_lane = *idx;
    else r.error(n["reference_lane"], p + ".reference_lane", "unknown lane '" + lane + "' (not in road.lanes)");
  }
  const std::string lp = p + ".limits";
  if (auto l = n["limits"]; l.IsDefined() && r.map(l, lp, {"y_m", "vx_mps", "vy_mps", "ax_mps2", "ay_mps2"})) {
    e.limits.y_m = read_bounds(r, l, lp, "y_m", -kBig, kBig);
    e.limits.vx_mps = read_bounds(r, l, lp, "vx_mps", -100, 100);
    e.limits.vy_mps = read_bounds(r, l, lp, "vy_mps", -100, 100);
    e.limits.ax_mps2 = read_bounds(r, l, lp, "ax_mps2", -50, 50);
    e.limits.ay_mps2 = read_bounds(r, l, lp, "ay_mps2", -50, 50);
    auto inside = [&](double v, const Bounds& b, const char* key, const char* what) {
      if (v < b.lo - 1e-9 || v > b.hi + 1e-9)
        r.error(n["initial_state"], p + ".initial_state." + key,
                std::string(what) + " " + fmt(v) + " is outside " + lp + "." + key + " [" + fmt(b.lo) + ", " + fmt(b.hi) + "]");
    };
    if (n["initial_state"].IsMap()) {
      inside(e.initial.y_m, e.limits.y_m, "y_m", "initial lateral position");
      inside(e.initial.vx_mps, e.limits.vx_mps, "vx_mps", "initial speed");
      inside(e.initial.vy_mps, e.limits.vy_mps, "vy_mps", "initial lateral speed");
    }
  }
}

/// The optional `other_egos` block (docs/scenarios.md "Several ego vehicles"): the stated plan
/// uncertainty and 1..7 further EVs, each an `ego` block with an `id` unique among the EVs and TPs.
/// TPs that yield to an EV are refused there (yield_to_ev knows one EV).
void read_other_egos(Reader& r, const YAML::Node& root, Scenario& sc) {
  YAML::Node n = root["other_egos"];
  if (!n.IsDefined() || !r.map(n, "other_egos", {"plan_uncertainty", "vehicles"})) return;
  sc.other_egos.plan_uncertainty = r.number(n, "other_egos", "plan_uncertainty", 0.0, 1.0);
  r.sequence(n, "other_egos", "vehicles", 1, 7, [&](const YAML::Node& item, const std::string& p, std::size_t) {
    OtherEgo ev;
    if (r.map(item, p, {"id", "length_m", "width_m", "initial_state", "v_ref_mps", "reference_lane", "limits"})) {
      ev.id = r.string(item, p, "id");
      bool clash = ev.id == kFirstEgoId;
      for (const auto& tp : sc.tps) clash |= tp.id == ev.id;
      for (const auto& other : sc.other_egos.vehicles) clash |= other.id == ev.id;
      if (!ev.id.empty() && clash)
        r.error(item["id"], p + ".id", "duplicate id '" + ev.id + "' (the first EV is '" + kFirstEgoId +
                                           "'; EV and TP ids are one name space)");
      read_ego(r, item, p, sc.road, ev.spec);
    }
    sc.other_egos.vehicles.push_back(ev);
  });
  for (const auto& tp : sc.tps)
    if (tp.yield_to_ev)
      r.error(n, "other_egos", "TP '" + tp.id + "' has yield_to_ev, which a scenario with several EVs does not support");
}

Result<Scenario> read_scenario(const YAML::Node& root, const std::string& file_name) {
  Reader r(file_name);
  Scenario sc;
  sc.source_file = file_name;
  if (!r.map(root, "", {"name", "description", "seed", "simulation", "road", "ego", "tp_model", "observation",
                        "traffic_participants", "evidence", "method", "planner"},
             {"other_egos"}))
    return r.status().error();
  sc.name = r.string(root, "", "name");
  sc.description = r.string(root, "", "description", true);
  sc.seed = r.unsigned_integer(root, "", "seed");

  if (auto n = root["simulation"]; n.IsDefined() && r.map(n, "simulation", {"step_s", "steps"})) {
    sc.simulation.step_s = r.number(n, "simulation", "step_s", 0.0, 10.0, true);
    sc.simulation.steps = r.integer(n, "simulation", "steps", 1, 1000000);
  }

  // road
  if (auto n = root["road"]; n.IsDefined() && r.map(n, "road", {"lanes", "markings"})) {
    r.sequence(n, "road", "lanes", 1, 64, [&](const YAML::Node& item, const std::string& p, std::size_t) {
      Lane lane;
      if (r.map(item, p, {"name", "centre_y_m"})) {
        lane.name = r.string(item, p, "name");
        lane.centre_y_m = r.number(item, p, "centre_y_m", -kBig, kBig);
        if (sc.road.lane_index(lane.name)) r.error(item["name"], p + ".name", "duplicate lane name '" + lane.name + "'");
      }
      sc.road.lanes.push_back(lane);
    });
    r.sequence(n, "road", "markings", 0, 10000, [&](const YAML::Node& item, const std::string& p, std::size_t) {
      Marking m;
      if (r.map(item, p, {"style", "points"})) {
        m.style = r.choice(item, p, "style", {"solid", "dashed"});
        m.points = read_path(r, item, p, "points");
      }
      sc.road.markings.push_back(m);
    });
  }

  // ego
  if (auto n = root["ego"]; n.IsDefined() &&
      r.map(n, "ego", {"length_m", "width_m", "initial_state", "v_ref_mps", "reference_lane", "limits"}))
    read_ego(r, n, "ego", sc.road, sc.ego);

  if (auto n = root["tp_model"]; n.IsDefined() &&
      r.map(n, "tp_model", {"speed_gain_per_s", "lateral_gain_per_s2", "lateral_damping_per_s"})) {
    sc.tp_model.speed_gain_per_s = r.number(n, "tp_model", "speed_gain_per_s", 0.0, 100.0);
    sc.tp_model.lateral_gain_per_s2 = r.number(n, "tp_model", "lateral_gain_per_s2", 0.0, 100.0);
    sc.tp_model.lateral_damping_per_s = r.number(n, "tp_model", "lateral_damping_per_s", 0.0, 100.0);
  }

  if (auto n = root["observation"]; n.IsDefined() && r.map(n, "observation", {"position_std_m", "velocity_std_mps"})) {
    sc.observation.position_std_m = r.number(n, "observation", "position_std_m", 0.0, 100.0);
    sc.observation.velocity_std_mps = r.number(n, "observation", "velocity_std_mps", 0.0, 100.0);
  }

  // traffic participants
  r.sequence(root, "", "traffic_participants", 0, 256, [&](const YAML::Node& item, const std::string& p, std::size_t) {
    TpSpec tp;
    if (r.map(item, p, {"id", "type", "length_m", "width_m", "initial_state", "candidates", "behaviour",
                        "motion_noise_std_mps2"},
                {"yield_to_ev"})) {
      tp.id = r.string(item, p, "id");
      for (const auto& other : sc.tps)
        if (!tp.id.empty() && other.id == tp.id) r.error(item["id"], p + ".id", "duplicate TP id '" + tp.id + "'");
      std::string type = r.choice(item, p, "type", {"vehicle", "cyclist", "pedestrian"});
      tp.type = type == "vehicle" ? TpType::vehicle : type == "cyclist" ? TpType::cyclist : TpType::pedestrian;
      tp.length_m = r.number(item, p, "length_m", 0.0, 50.0, true);
      tp.width_m = r.number(item, p, "width_m", 0.0, 10.0, true);
      if (auto s = item["initial_state"]; s.IsDefined() && r.map(s, p + ".initial_state", {"x_m", "y_m", "speed_mps"})) {
        tp.initial_position = {r.number(s, p + ".initial_state", "x_m", -kBig, kBig),
                               r.number(s, p + ".initial_state", "y_m", -kBig, kBig)};
        tp.initial_speed_mps = r.number(s, p + ".initial_state", "speed_mps", 0.0, 100.0);
      }
      r.sequence(item, p, "candidates", 1, 16, [&](const YAML::Node& c, const std::string& cp, std::size_t) {
        CandidateSpec cand;
        if (r.map(c, cp, {"name", "anchor", "speed_mps", "path"})) {
          cand.name = r.string(c, cp, "name");
          for (const auto& other : tp.candidates)
            if (!cand.name.empty() && other.name == cand.name)
              r.error(c["name"], cp + ".name", "duplicate candidate name '" + cand.name + "'");
          std::string anchor = r.choice(c, cp, "anchor", {"path", "measured", "progress"});
          cand.anchor = anchor == "path" ? Anchor::path : anchor == "measured" ? Anchor::measured : Anchor::progress;
          cand.speed_mps = r.number(c, cp, "speed_mps", 0.0, 100.0);
          cand.path = read_path(r, c, cp, "path");
        }
        tp.candidates.push_back(cand);
      });
      for (std::size_t c = 0; c < tp.candidates.size(); ++c) {
        const auto& cand = tp.candidates[c];
        if (cand.anchor == Anchor::progress && !cand.path.empty() && !tp.candidates[0].path.empty() &&
            norm(cand.path.front() - tp.candidates[0].path.front()) > 1e-6)
          r.error(item["candidates"][c]["path"], p + ".candidates[" + std::to_string(c) + "].path",
                  "anchor 'progress' needs every candidate path of the TP to start at the same point as the first one");
      }
      r.sequence(item, p, "behaviour", 1, 1000, [&](const YAML::Node& b, const std::string& bp, std::size_t i) {
        BehaviourSegment seg;
        if (r.map(b, bp, {"from_s", "candidate"})) {
          seg.from_s = r.number(b, bp, "from_s", 0.0, kBig);
          std::string cname = r.string(b, bp, "candidate");
          bool found = false;
          for (std::size_t c = 0; c < tp.candidates.size(); ++c)
            if (tp.candidates[c].name == cname) {
              seg.candidate = c;
              found = true;
            }
          if (!found && r.value(b, "candidate").IsScalar())
            r.error(b["candidate"], bp + ".candidate", "unknown candidate '" + cname + "' (not in " + p + ".candidates)");
          if (i == 0 && seg.from_s != 0.0) r.error(b["from_s"], bp + ".from_s", "the first segment must start at 0, got " + fmt(seg.from_s));
          if (i > 0 && !tp.behaviour.empty() && seg.from_s <= tp.behaviour.back().from_s)
            r.error(b["from_s"], bp + ".from_s", "segment times must increase strictly, got " + fmt(seg.from_s) +
                                                     " after " + fmt(tp.behaviour.back().from_s));
        }
        tp.behaviour.push_back(seg);
      });
      if (auto s = item["motion_noise_std_mps2"]; s.IsDefined()) {
        if (!s.IsSequence() || s.size() != 2) {
          r.error(s, p + ".motion_noise_std_mps2", "expected [along, across] standard deviations");
        } else {
          tp.noise_along_mps2 = r.number_node(s[0], p + ".motion_noise_std_mps2[0]", 0.0, 20.0);
          tp.noise_across_mps2 = r.number_node(s[1], p + ".motion_noise_std_mps2[1]", 0.0, 20.0);
        }
      }
      if (auto y = item["yield_to_ev"]; y.IsDefined()) {
        tp.yield_to_ev = read_yield(r, y, p + ".yield_to_ev");
        // The IDM's free-road term divides by the desired speed (the followed candidate's speed).
        for (std::size_t c = 0; c < tp.candidates.size(); ++c)
          if (tp.candidates[c].speed_mps <= 0.0 && item["candidates"][c].IsMap())
            r.error(item["candidates"][c]["speed_mps"], p + ".candidates[" + std::to_string(c) + "].speed_mps",
                    "a TP with yield_to_ev needs speed_mps > 0 on every candidate (the IDM's desired speed), got " +
                        fmt(tp.candidates[c].speed_mps));
      }
    }
    sc.tps.push_back(tp);
  });

  auto tp_index = [&](const std::string& id) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < sc.tps.size(); ++i)
      if (sc.tps[i].id == id) return i;
    return std::nullopt;
  };

  // evidence
  if (auto n = root["evidence"]; n.IsDefined() && r.map(n, "evidence", {"time_update", "sources"})) {
    sc.fusion.time_update = r.boolean(n, "evidence", "time_update");
    r.sequence(n, "evidence", "sources", 1, 64, [&](const YAML::Node& s, const std::string& p, std::size_t) {
      EvidenceSource src;
      if (!s.IsMap() || !r.value(s, "kind").IsScalar()) {
        r.error(s, p, "expected a map with a 'kind' (scripted or measurement)");
        sc.evidence.push_back(src);
        return;
      }
      std::string kind = r.choice(s, p, "kind", {"scripted", "measurement"});
      if (kind == "scripted") {
        src.kind = EvidenceKind::scripted;
        r.map(s, p, {"name", "kind", "mass_noise_std", "profiles"});
        src.name = r.string(s, p, "name");
        src.mass_noise_std = r.number(s, p, "mass_noise_std", 0.0, 1.0);
        r.sequence(s, p, "profiles", 1, 256, [&](const YAML::Node& pr, const std::string& pp, std::size_t) {
          BeliefProfile prof;
          if (r.map(pr, pp, {"tp", "keyframes"})) {
            std::string id = r.string(pr, pp, "tp");
            auto ti = tp_index(id);
            if (!ti && r.value(pr, "tp").IsScalar()) r.error(pr["tp"], pp + ".tp", "unknown TP '" + id + "'");
            prof.tp = ti.value_or(0);
            const TpSpec* tp = ti ? &sc.tps[*ti] : nullptr;
            r.sequence(pr, pp, "keyframes", 1, 100000, [&](const YAML::Node& k, const std::string& kp, std::size_t i) {
              Keyframe kf;
              if (r.map(k, kp, {"t_s", "masses", "uncertainty"})) {
                kf.t_s = r.number(k, kp, "t_s", 0.0, kBig);
                if (i == 0 && kf.t_s != 0.0) r.error(k["t_s"], kp + ".t_s", "the first keyframe must be at 0, got " + fmt(kf.t_s));
                if (i > 0 && !prof.keyframes.empty() && kf.t_s <= prof.keyframes.back().t_s)
                  r.error(k["t_s"], kp + ".t_s", "keyframe times must increase strictly, got " + fmt(kf.t_s));
                kf.uncertainty = r.number(k, kp, "uncertainty", 0.0, 1.0);
                double sum = kf.uncertainty;
                if (tp) {
                  kf.masses.assign(tp->candidates.size(), 0.0);
                  std::vector<std::string> names;
                  for (const auto& c : tp->candidates) names.push_back(c.name);
                  if (k["masses"].IsDefined() && r.map(k["masses"], kp + ".masses", names)) {
                    for (std::size_t c = 0; c < names.size(); ++c) {
                      kf.masses[c] = r.number(k["masses"], kp + ".masses", names[c], 0.0, 1.0);
                      sum += kf.masses[c];
                    }
                    if (std::abs(sum - 1.0) > 1e-6)
                      r.error(k, kp, "masses + uncertainty sum to " + fmt(sum) + ", must be 1");
                  }
                }
              }
              prof.keyframes.push_back(kf);
            });
          }
          src.profiles.push_back(prof);
        });
      } else {
        src.kind = EvidenceKind::measurement;
        r.map(s, p, {"name", "kind", "tps", "position_noise_std_m", "likelihood_std_m", "discount_rate", "perturbation"});
        src.name = r.string(s, p, "name");
        r.sequence(s, p, "tps", 1, 256, [&](const YAML::Node& t, const std::string& tp_path, std::size_t) {
          if (!t.IsScalar()) {
            r.error(t, tp_path, "expected a TP id");
            return;
          }
          auto ti = tp_index(t.Scalar());
          if (!ti) r.error(t, tp_path, "unknown TP '" + t.Scalar() + "'");
          else src.tps.push_back(*ti);
        });
        src.position_noise_std_m = r.number(s, p, "position_noise_std_m", 0.0, 100.0);
        src.likelihood_std_m = r.number(s, p, "likelihood_std_m", 0.0, 100.0, true);
        src.discount_rate = r.number(s, p, "discount_rate", 0.0, 1.0);
        if (auto pt = s["perturbation"]; pt.IsDefined() && r.map(pt, p + ".perturbation", {"gain", "window_steps"})) {
          src.perturbation_gain = r.number(pt, p + ".perturbation", "gain", 0.0, 100.0, true);
          src.perturbation_window_steps = r.integer(pt, p + ".perturbation", "window_steps", 2, 100000);
        }
      }
      for (const auto& other : sc.evidence)
        if (!src.name.empty() && other.name == src.name) r.error(s["name"], p + ".name", "duplicate source name '" + src.name + "'");
      sc.evidence.push_back(src);
    });
    // Every TP needs evidence, or it would have no opinion.
    for (std::size_t t = 0; t < sc.tps.size(); ++t) {
      bool covered = false;
      for (const auto& src : sc.evidence) {
        for (const auto& pr : src.profiles) covered |= pr.tp == t;
        for (auto ti : src.tps) covered |= ti == t;
      }
      if (!covered && !sc.tps[t].id.empty())
        r.error(n["sources"], "evidence.sources", "TP '" + sc.tps[t].id + "' has no evidence source");
    }
  }

  if (auto n = root["method"]; n.IsDefined() && r.map(n, "method", {"beta_most_likely", "beta_all", "gamma", "alpha"})) {
    sc.method.beta_most_likely = r.number(n, "method", "beta_most_likely", 0.0, 1.0, false, true);
    sc.method.beta_all = r.number(n, "method", "beta_all", 0.0, 1.0, false, true);
    sc.method.gamma = r.number(n, "method", "gamma", 0.0, 1.0, true, true);
    sc.method.alpha = r.number(n, "method", "alpha", 0.0, 1.0, true, true);
  }

  if (auto n = root["planner"]; n.IsDefined() &&
      r.map(n, "planner", {"size_law", "footprint_factor", "beta_cap", "horizon_steps"},
            {"linear_solver", "degraded_choice"})) {
    sc.planner.size_law = r.choice(n, "planner", "size_law", {"confidence_region", "linearized_gaussian"}) == "confidence_region"
                              ? SizeLaw::confidence_region
                              : SizeLaw::linearized_gaussian;
    sc.planner.footprint_factor = r.number(n, "planner", "footprint_factor", 0.0, 10.0, true);
    sc.planner.beta_cap = r.number(n, "planner", "beta_cap", 0.0, 1.0, true, true);
    sc.planner.horizon_steps = r.integer(n, "planner", "horizon_steps", 1, 200);
    if (n["degraded_choice"].IsDefined()) {
      std::vector<std::string> names;
      for (planner::DegradedChoice c : planner::kDegradedChoices) names.emplace_back(planner::to_string(c));
      const std::string name = r.choice(n, "planner", "degraded_choice", names);
      for (planner::DegradedChoice c : planner::kDegradedChoices)
        if (name == planner::to_string(c)) sc.planner.degraded_choice = c;
    }
    if (n["linear_solver"].IsDefined()) {
      // choice() has recorded any error (wrong type, empty, unknown) and then returns "" or the
      // first option: take the value only when it parses.
      const std::string name = r.choice(n, "planner", "linear_solver", {"mumps", "eigen_ldlt", "automatic"});
      if (auto ls = planner::parse_linear_solver(name); ls.ok()) sc.planner.linear_solver = ls.value();
    }
  }

  read_other_egos(r, root, sc);

  if (!r.ok()) return r.status().error();
  return sc;
}

}  // namespace

Result<Scenario> parse_scenario(const std::string& yaml_text, const std::string& file_name) {
  auto root = yaml::parse(yaml_text, file_name);
  if (!root) return root.error();
  return read_scenario(root.value(), file_name);
}

Result<Scenario> load_scenario(const std::string& path) {
  if (is_commonroad_file(path)) return load_commonroad_scenario(path);
  auto root = yaml::load_file(path, "scenario file");
  if (!root) return root.error();
  return read_scenario(root.value(), path);
}

}  // namespace bftsmpc::scenario
