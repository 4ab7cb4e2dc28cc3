#include "bftsmpc/service/codec.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <sstream>

#include "bftsmpc/belief/frame.hpp"
#include "bftsmpc/common/check.hpp"
#include "bftsmpc/belief/fusion.hpp"

namespace bftsmpc::service {

namespace {

std::string key_of(const char* topic, int64_t step, int tp, int source = -1) {
  std::ostringstream os;
  os << topic << " step " << step << " tp_id " << tp;
  if (source >= 0) os << " source_id " << source;
  os << ": ";
  return os.str();
}

bool finite_all(std::initializer_list<double> xs) {
  for (double x : xs)
    if (!std::isfinite(x)) return false;
  return true;
}

/// A sample's step must be one of the run's: 0..total_steps-1. A step from the future (beyond the
/// run) or a negative one is rejected before it can take a slot in a service's step assembler.
std::string step_error(int64_t step, const scenario::RunSpec& spec) {
  if (step >= 0 && step < spec.total_steps) return {};
  return "step " + std::to_string(step) + " outside the run's steps 0.." + std::to_string(spec.total_steps - 1);
}

/// The values of each planner enum the run spec carries by name.
constexpr const auto& all_values(planner::SizeLaw) { return planner::kSizeLaws; }
constexpr const auto& all_values(planner::DegradedChoice) { return planner::kDegradedChoices; }
constexpr const auto& all_values(planner::LinearSolver) { return planner::kLinearSolvers; }

const char* wire_kind(scenario::EvidenceKind k) {
  return k == scenario::EvidenceKind::scripted ? "mass_function" : "measurement";
}

Result<scenario::EvidenceKind> parse_wire_kind(const std::string& name) {
  if (name == "mass_function") return scenario::EvidenceKind::scripted;
  if (name == "measurement") return scenario::EvidenceKind::measurement;
  return make_error("kind '" + name + "' unknown (valid: mass_function, measurement)");
}

// The problem's fields under the same names; enums travel by name.
msg::RunSpecPlanner encode_problem(const planner::PlannerConfig& core_config) {
  msg::RunSpecPlanner m;
  scenario::for_each_problem_field(m, core_config, [](const char*, auto& wire, const auto& core) {
    using W = std::decay_t<decltype(wire)>;
    if constexpr (std::is_same_v<W, std::string>)
      wire = to_string(core);
    else
      wire = core;
  });
  return m;
}

}  // namespace

msg::RunSpec encode_run_spec(const scenario::RunSpec& s) {
  msg::RunSpec m;
  m.step = -1;
  m.run_id = s.run_id;
  m.scenario = s.scenario;
  m.mode = scenario::to_string(s.mode);
  m.seed = s.seed;
  m.total_steps = s.total_steps;
  m.dt_s = s.step_s;
  for (const auto& tp : s.tps) {
    msg::RunSpecTp t;
    t.name = tp.name;
    t.tp_kind = planner::to_string(tp.type);
    t.length_m = tp.length_m;
    t.width_m = tp.width_m;
    t.candidate_labels = tp.candidates;
    m.tps.push_back(std::move(t));
  }
  for (const auto& src : s.sources) {
    msg::RunSpecSource w;
    w.name = src.name;
    w.kind = wire_kind(src.kind);
    for (std::size_t t : src.tps) w.tp_ids.push_back(static_cast<int32_t>(t));
    w.likelihood_std_m = src.likelihood_std_m;
    w.discount_rate = src.discount_rate;
    w.perturbation_gain = src.perturbation_gain;
    w.perturbation_window_steps = src.perturbation_window_steps;
    m.sources.push_back(std::move(w));
  }
  m.fusion_time_update = s.fusion_time_update;
  m.method = std::string(belief::to_string(s.method));
  m.beta_most_likely = s.risk.beta_most_likely;
  m.beta_all = s.risk.beta_all;
  m.gamma = s.risk.gamma;
  m.alpha = s.risk.alpha;
  m.planner = encode_problem(s.planner);
  for (const auto& ev : s.evs)
    m.evs.push_back({ev.id, static_cast<int32_t>(ev.tp), encode_problem(ev.planner), ev.plan_uncertainty});
  return m;
}

Result<scenario::RunSpec> decode_run_spec(const msg::RunSpec& m, const planner::PlannerConfig& settings) {
  std::vector<std::string> errors;
  auto note = [&errors](const std::string& e) { errors.push_back(e); };
  scenario::RunSpec s;
  s.run_id = m.run_id;
  s.scenario = m.scenario;
  if (auto mode = scenario::parse_run_mode(m.mode)) s.mode = *mode; else note("mode: " + mode.error().message);
  s.seed = m.seed;
  if (m.total_steps < 1 || m.total_steps > std::numeric_limits<int>::max())
    note("total_steps " + std::to_string(m.total_steps) + " out of range");
  else
    s.total_steps = static_cast<int>(m.total_steps);
  s.step_s = m.dt_s;
  for (std::size_t i = 0; i < m.tps.size(); ++i) {
    const auto& w = m.tps[i];
    scenario::RunTp t;
    t.name = w.name;
    auto type = planner::parse_name(planner::kTpTypes, w.tp_kind, "tps[" + std::to_string(i) + "].tp_kind");
    if (type) t.type = *type; else note(type.error().message);
    t.length_m = w.length_m;
    t.width_m = w.width_m;
    t.candidates = w.candidate_labels;
    s.tps.push_back(std::move(t));
  }
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    const auto& w = m.sources[i];
    scenario::SourceModel src;
    src.name = w.name;
    if (auto k = parse_wire_kind(w.kind)) src.kind = *k; else note("sources[" + std::to_string(i) + "]: " + k.error().message);
    for (int32_t t : w.tp_ids) {
      if (t < 0) note("sources[" + std::to_string(i) + "]: tp_id " + std::to_string(t) + " negative");
      else src.tps.push_back(static_cast<std::size_t>(t));
    }
    src.likelihood_std_m = w.likelihood_std_m;
    src.discount_rate = w.discount_rate;
    src.perturbation_gain = w.perturbation_gain;
    src.perturbation_window_steps = w.perturbation_window_steps;
    s.sources.push_back(std::move(src));
  }
  s.fusion_time_update = m.fusion_time_update;
  if (auto meth = belief::parse_risk_method(m.method)) s.method = *meth; else note("method: " + meth.error().message);
  s.risk.beta_most_likely = m.beta_most_likely;
  s.risk.beta_all = m.beta_all;
  s.risk.gamma = m.gamma;
  s.risk.alpha = m.alpha;
  // The problem from the wire on the service's solver settings (and the lockstep limits).
  auto problem = [&](const msg::RunSpecPlanner& w, const std::string& where) {
    planner::PlannerConfig c;
    scenario::for_each_problem_field(c, w, [&](const char* name, auto& core, const auto& wire) {
      using C = std::decay_t<decltype(core)>;
      if constexpr (std::is_enum_v<C>) {
        if (auto v = planner::parse_name(all_values(C{}), wire, where + "." + name)) core = *v;
        else note(v.error().message);
      } else {
        core = wire;
      }
    });
    c = scenario::with_problem(settings, c);
    return s.mode == scenario::RunMode::lockstep ? scenario::apply_lockstep_limits(c) : c;
  };
  s.planner = problem(m.planner, "planner");
  for (std::size_t i = 0; i < m.evs.size(); ++i) {
    const auto& w = m.evs[i];
    scenario::RunEv ev;
    ev.id = w.ev_id;
    if (w.tp_id < 0) note("evs[" + std::to_string(i) + "]: tp_id " + std::to_string(w.tp_id) + " negative");
    else ev.tp = static_cast<std::size_t>(w.tp_id);
    ev.planner = problem(w.planner, "evs[" + std::to_string(i) + "].planner");
    ev.plan_uncertainty = w.plan_uncertainty;
    s.evs.push_back(std::move(ev));
  }
  if (errors.empty())
    if (auto st = scenario::validate(s); !st) errors.push_back(st.error().message);
  if (!errors.empty()) {
    std::string all;
    for (const auto& e : errors) all += (all.empty() ? "" : "; ") + e;
    return make_error("run_spec run_id " + std::to_string(m.run_id) + ": " + all);
  }
  return s;
}

msg::Evidence encode_evidence(const scenario::EvidenceSample& s, uint32_t run_id, int64_t step) {
  msg::Evidence e;
  e.step = step;
  e.run_id = run_id;
  e.tp_id = static_cast<int32_t>(s.tp);
  e.source_id = static_cast<int32_t>(s.source);
  e.kind = wire_kind(s.kind);
  if (s.kind == scenario::EvidenceKind::scripted) {
    e.frame_size = static_cast<uint32_t>(s.masses.size());
    for (std::size_t i = 0; i < s.masses.size(); ++i)
      e.focal_sets.push_back({belief::singleton(static_cast<int>(i)), s.masses[i]});
    e.focal_sets.push_back({belief::full_set(static_cast<int>(s.masses.size())), s.uncertainty});
  } else {
    e.frame_size = static_cast<uint32_t>(s.candidate_offsets_m.size());
    e.candidate_offsets_m = s.candidate_offsets_m;
  }
  return e;
}

Result<scenario::EvidenceSample> decode_evidence(const msg::Evidence& e, const scenario::RunSpec& spec) {
  const std::string where = key_of("evidence", e.step, e.tp_id, e.source_id);
  if (auto bad = step_error(e.step, spec); !bad.empty()) return make_error(where + bad);
  if (e.tp_id < 0 || static_cast<std::size_t>(e.tp_id) >= spec.tps.size())
    return make_error(where + "unknown tp_id " + std::to_string(e.tp_id) + " (run has " +
                      std::to_string(spec.tps.size()) + " TPs)");
  if (e.source_id < 0 || static_cast<std::size_t>(e.source_id) >= spec.sources.size())
    return make_error(where + "unknown source_id " + std::to_string(e.source_id) + " (run has " +
                      std::to_string(spec.sources.size()) + " sources)");
  const auto& src = spec.sources[e.source_id];
  const auto& tps = src.tps;
  if (std::find(tps.begin(), tps.end(), static_cast<std::size_t>(e.tp_id)) == tps.end())
    return make_error(where + "source '" + src.name + "' does not report on TP '" + spec.tps[e.tp_id].name + "'");
  auto kind = parse_wire_kind(e.kind);
  if (!kind) return make_error(where + kind.error().message);
  if (*kind != src.kind)
    return make_error(where + "kind '" + e.kind + "' but source '" + src.name + "' sends '" + wire_kind(src.kind) + "'");
  const std::size_t m = spec.tps[e.tp_id].candidates.size();
  if (e.frame_size != m)
    return make_error(where + "frame_size " + std::to_string(e.frame_size) + " but TP '" + spec.tps[e.tp_id].name +
                      "' has " + std::to_string(m) + " candidates");
  scenario::EvidenceSample d;
  d.source = static_cast<std::size_t>(e.source_id);
  d.tp = static_cast<std::size_t>(e.tp_id);
  d.kind = src.kind;
  if (src.kind == scenario::EvidenceKind::scripted) {
    if (!e.candidate_offsets_m.empty())
      return make_error(where + std::to_string(e.candidate_offsets_m.size()) + " offsets on a mass_function sample");
    if (e.focal_sets.size() != m + 1)
      return make_error(where + std::to_string(e.focal_sets.size()) + " focal sets, expected " + std::to_string(m + 1) +
                        " (the singletons, then Theta)");
    for (std::size_t i = 0; i < e.focal_sets.size(); ++i) {
      const auto& f = e.focal_sets[i];
      const uint32_t want = i < m ? belief::singleton(static_cast<int>(i)) : belief::full_set(static_cast<int>(m));
      if (f.set_mask != want)
        return make_error(where + "focal set " + std::to_string(i) + " has mask " + std::to_string(f.set_mask) +
                          ", expected " + std::to_string(want));
      if (!std::isfinite(f.mass) || f.mass < 0.0 || f.mass > 1.0)
        return make_error(where + "mass " + std::to_string(f.mass) + " of focal set " + std::to_string(f.set_mask) +
                          " outside [0, 1]");
    }
    for (std::size_t i = 0; i < m; ++i) d.masses.push_back(e.focal_sets[i].mass);
    d.uncertainty = e.focal_sets[m].mass;
  } else {
    if (!e.focal_sets.empty())
      return make_error(where + std::to_string(e.focal_sets.size()) + " focal sets on a measurement sample");
    if (e.candidate_offsets_m.size() != m)
      return make_error(where + std::to_string(e.candidate_offsets_m.size()) + " offsets, expected " +
                        std::to_string(m) + " (one per candidate)");
    for (std::size_t i = 0; i < m; ++i)
      if (!std::isfinite(e.candidate_offsets_m[i]))
        return make_error(where + "offset " + std::to_string(i) + " is " + std::to_string(e.candidate_offsets_m[i]));
    d.candidate_offsets_m = e.candidate_offsets_m;
  }
  return d;
}

msg::Opinion encode_opinion(const scenario::FusedOpinion& f, uint32_t run_id, int64_t step, int tp_id) {
  const belief::Opinion& fused = f.opinion;
  msg::Opinion o;
  o.step = step;
  o.run_id = run_id;
  o.tp_id = tp_id;
  o.frame_size = static_cast<uint32_t>(fused.frame_size());
  for (const auto& fe : fused.focal()) o.focal_sets.push_back({fe.set, fe.mass});
  o.uncertainty = fused.uncertainty();
  o.conflict = f.conflict;
  for (int i = 0; i < fused.frame_size(); ++i) o.belief.push_back(belief::belief(fused, belief::singleton(i)));
  o.plausibility = belief::singleton_plausibilities(fused);
  o.num_sources = f.num_sources;
  return o;
}

Result<belief::Opinion> decode_opinion(const msg::Opinion& o, const scenario::RunSpec* spec) {
  const std::string where = key_of("opinion", o.step, o.tp_id);
  if (spec) {
    if (auto bad = step_error(o.step, *spec); !bad.empty()) return make_error(where + bad);
    if (o.tp_id < 0 || static_cast<std::size_t>(o.tp_id) >= spec->tps.size())
      return make_error(where + "unknown tp_id " + std::to_string(o.tp_id) + " (run has " +
                        std::to_string(spec->tps.size()) + " TPs)");
    const std::size_t m = spec->tps[o.tp_id].candidates.size();
    if (o.frame_size != m)
      return make_error(where + "frame_size " + std::to_string(o.frame_size) + " but TP '" + spec->tps[o.tp_id].name +
                        "' has " + std::to_string(m) + " candidates");
  }
  if (o.frame_size < 1 || o.frame_size > static_cast<uint32_t>(belief::kMaxFrameSize))
    return make_error(where + "frame_size " + std::to_string(o.frame_size) + " outside 1..16");
  std::vector<belief::FocalEntry> entries;
  const uint32_t full = belief::full_set(static_cast<int>(o.frame_size));
  for (const auto& f : o.focal_sets) {
    if (f.set_mask == 0 || (f.set_mask & ~full) != 0)
      return make_error(where + "focal set mask " + std::to_string(f.set_mask) + " outside the frame of " +
                        std::to_string(o.frame_size));
    entries.push_back({f.set_mask, f.mass});
  }
  auto m = belief::MassFunction::create(static_cast<int>(o.frame_size), std::move(entries));
  if (!m) return make_error(where + m.error().message);
  return m;
}

msg::RiskAssessment encode_risk(const std::vector<belief::CandidateRisk>& risk, belief::RiskMethod method,
                                uint32_t run_id, int64_t step, int tp_id) {
  msg::RiskAssessment r;
  r.step = step;
  r.run_id = run_id;
  r.tp_id = tp_id;
  r.method = std::string(belief::to_string(method));
  for (std::size_t i = 0; i < risk.size(); ++i)
    r.candidates.push_back({static_cast<int32_t>(i), risk[i].beta, risk[i].scale, risk[i].active});
  return r;
}

Result<std::vector<belief::CandidateRisk>> decode_risk(const msg::RiskAssessment& r, const scenario::RunSpec* spec) {
  const std::string where = key_of("risk_assessment", r.step, r.tp_id);
  if (spec) {
    if (auto bad = step_error(r.step, *spec); !bad.empty()) return make_error(where + bad);
    if (r.tp_id < 0 || static_cast<std::size_t>(r.tp_id) >= spec->tps.size())
      return make_error(where + "unknown tp_id " + std::to_string(r.tp_id) + " (run has " +
                        std::to_string(spec->tps.size()) + " TPs)");
    const std::size_t m = spec->tps[r.tp_id].candidates.size();
    if (r.candidates.size() != m)
      return make_error(where + std::to_string(r.candidates.size()) + " candidates, TP '" + spec->tps[r.tp_id].name +
                        "' has " + std::to_string(m));
  }
  std::vector<belief::CandidateRisk> out;
  for (std::size_t i = 0; i < r.candidates.size(); ++i) {
    const auto& c = r.candidates[i];
    if (c.candidate_index != static_cast<int32_t>(i))
      return make_error(where + "candidate_index " + std::to_string(c.candidate_index) + " at position " +
                        std::to_string(i));
    if (!finite_all({c.beta, c.ellipse_scale}))
      return make_error(where + "non-finite beta/ellipse_scale of candidate " + std::to_string(i));
    out.push_back({c.beta, c.ellipse_scale, c.active});
  }
  return out;
}

msg::EgoState encode_ego(const scenario::EgoState& ego, const scenario::Command& last_u, const scenario::RunSpec& spec,
                         int64_t step, double time_s, std::size_t ev) {
  BFTSMPC_CHECK(spec.evs.empty() ? ev == 0 : ev < spec.evs.size(), "EV " << ev << " of " << spec.evs.size());
  const planner::PlannerConfig& problem = spec.evs.empty() ? spec.planner : spec.evs[ev].planner;
  msg::EgoState e;
  e.ev_id = spec.evs.empty() ? std::string(scenario::kDefaultEvId) : spec.evs[ev].id;
  e.step = step;
  e.run_id = spec.run_id;
  e.time_s = time_s;
  e.x_m = ego.x_m;
  e.vx_mps = ego.vx_mps;
  e.y_m = ego.y_m;
  e.vy_mps = ego.vy_mps;
  e.ax_mps2 = last_u.ax_mps2;
  e.ay_mps2 = last_u.ay_mps2;
  e.length_m = problem.ev_length_m;
  e.width_m = problem.ev_width_m;
  return e;
}

Result<scenario::EgoState> decode_ego(const msg::EgoState& e) {
  if (!finite_all({e.ax_mps2, e.ay_mps2}))
    return make_error("ego_state step " + std::to_string(e.step) + ": non-finite applied input (ax_mps2 " +
                      std::to_string(e.ax_mps2) + ", ay_mps2 " + std::to_string(e.ay_mps2) + ")");
  if (!finite_all({e.x_m, e.vx_mps, e.y_m, e.vy_mps}))
    return make_error("ego_state step " + std::to_string(e.step) + ": non-finite state (x_m " + std::to_string(e.x_m) +
                      ", vx_mps " + std::to_string(e.vx_mps) + ", y_m " + std::to_string(e.y_m) + ", vy_mps " +
                      std::to_string(e.vy_mps) + ")");
  return scenario::EgoState{e.x_m, e.vx_mps, e.y_m, e.vy_mps};
}

msg::CandidateTrajectories encode_candidates(const scenario::TpObservation& tp, const scenario::RunSpec& run,
                                             int64_t step) {
  msg::CandidateTrajectories c;
  c.step = step;
  c.run_id = run.run_id;
  c.tp_id = static_cast<int32_t>(tp.tp);
  const auto& spec = run.tps.at(tp.tp);
  c.tp_kind = planner::to_string(spec.type);
  c.length_m = tp.extent_x_m;
  c.width_m = tp.extent_y_m;
  c.dt_s = run.step_s;
  for (std::size_t i = 0; i < tp.candidates.size(); ++i) {
    msg::Candidate cand;
    cand.candidate_index = static_cast<int32_t>(i);
    cand.label = spec.candidates.at(i);
    msg::TrajectoryPoint p0;
    p0.t_s = 0.0;
    p0.x_m = tp.position_m.x;
    p0.y_m = tp.position_m.y;
    p0.vx_mps = tp.velocity_mps.x;
    p0.vy_mps = tp.velocity_mps.y;
    cand.points.push_back(p0);
    const auto& pred = tp.candidates[i];
    for (std::size_t k = 0; k < pred.positions_m.size(); ++k) {
      msg::TrajectoryPoint p;
      p.t_s = static_cast<double>(k + 1) * run.step_s;
      p.x_m = pred.positions_m[k](0);
      p.y_m = pred.positions_m[k](1);
      const auto& cv = pred.position_covariance_m2.at(k);
      p.position_cov_m2 = {cv(0, 0), cv(0, 1), cv(1, 0), cv(1, 1)};
      cand.points.push_back(p);
    }
    c.candidates.push_back(std::move(cand));
  }
  // heading is not on this topic; the planner does not use it.
  return c;
}

Result<scenario::TpObservation> decode_candidates(const msg::CandidateTrajectories& c, const scenario::RunSpec& run) {
  const std::string where = key_of("candidate_trajectories", c.step, c.tp_id);
  if (auto bad = step_error(c.step, run); !bad.empty()) return make_error(where + bad);
  if (c.tp_id < 0 || static_cast<std::size_t>(c.tp_id) >= run.tps.size())
    return make_error(where + "unknown tp_id " + std::to_string(c.tp_id));
  const auto& spec = run.tps[c.tp_id];
  if (c.candidates.size() != spec.candidates.size())
    return make_error(where + std::to_string(c.candidates.size()) + " candidates, TP '" + spec.name + "' has " +
                      std::to_string(spec.candidates.size()));
  if (!finite_all({c.length_m, c.width_m}) || c.length_m <= 0.0 || c.width_m <= 0.0)
    return make_error(where + "footprint extents " + std::to_string(c.length_m) + " x " + std::to_string(c.width_m) +
                      " must be finite and > 0");
  const std::size_t n = static_cast<std::size_t>(run.planner.horizon_steps);
  scenario::TpObservation o;
  o.tp = static_cast<std::size_t>(c.tp_id);
  o.extent_x_m = c.length_m;
  o.extent_y_m = c.width_m;
  for (std::size_t i = 0; i < c.candidates.size(); ++i) {
    const auto& cand = c.candidates[i];
    if (cand.candidate_index != static_cast<int32_t>(i))
      return make_error(where + "candidate_index " + std::to_string(cand.candidate_index) + " at position " +
                        std::to_string(i));
    if (cand.points.size() < n + 1)
      return make_error(where + "candidate " + std::to_string(i) + " has " + std::to_string(cand.points.size()) +
                        " points, expected " + std::to_string(n + 1) + " (k = 0..N)");
    planner::CandidatePrediction pred;
    for (std::size_t k = 0; k < cand.points.size(); ++k) {
      const auto& p = cand.points[k];
      const auto& cv = p.position_cov_m2;
      if (!finite_all({p.x_m, p.y_m, p.vx_mps, p.vy_mps, cv[0], cv[1], cv[2], cv[3]}))
        return make_error(where + "candidate " + std::to_string(i) + " point " + std::to_string(k) +
                          " has a non-finite value");
      // Rounding of the world's rotation leaves ~1e-17 asymmetry; the planner accepts that.
      if (std::abs(cv[1] - cv[2]) > 1e-9 * std::max({1.0, std::abs(cv[0]), std::abs(cv[3])}))
        return make_error(where + "candidate " + std::to_string(i) + " point " + std::to_string(k) +
                          ": covariance not symmetric (xy " + std::to_string(cv[1]) + ", yx " + std::to_string(cv[2]) +
                          ")");
      if (k == 0) {
        if (i == 0) {
          o.position_m = {p.x_m, p.y_m};
          o.velocity_mps = {p.vx_mps, p.vy_mps};
        }
        continue;
      }
      pred.positions_m.emplace_back(p.x_m, p.y_m);
      Eigen::Matrix2d m;
      m << cv[0], cv[1], cv[2], cv[3];
      pred.position_covariance_m2.push_back(m);
    }
    o.candidates.push_back(std::move(pred));
  }
  return o;
}

msg::ControlCommand encode_command(const planner::PlanResult& plan, uint32_t run_id, int64_t step, int64_t input_step,
                                   int64_t input_source_timestamp_ns, double step_s, const std::string& ev_id) {
  msg::ControlCommand c;
  c.ev_id = ev_id;
  c.step = step;
  c.run_id = run_id;
  c.ax_mps2 = plan.u0(0);
  c.ay_mps2 = plan.u0(1);
  for (std::size_t k = 0; k < plan.states.size(); ++k) {
    const auto& s = plan.states[k];
    msg::PlannedState p;
    p.t_s = static_cast<double>(k) * step_s;
    p.x_m = s.x_m;
    p.vx_mps = s.vx_mps;
    p.y_m = s.y_m;
    p.vy_mps = s.vy_mps;
    if (k < plan.inputs.size()) {
      p.ax_mps2 = plan.inputs[k](0);
      p.ay_mps2 = plan.inputs[k](1);
    }
    c.planned.push_back(p);
  }
  c.solver_status = planner::to_string(plan.status);
  c.reason = plan.reason;
  c.iterations = plan.iterations_total;
  c.solve_time_s = plan.solve_ms * 1e-3;
  c.cost = plan.cost;
  c.input_step = input_step;
  c.input_source_timestamp_ns = input_source_timestamp_ns;
  return c;
}

Result<planner::PlanStatus> parse_plan_status(const std::string& name) {
  for (auto s : {planner::PlanStatus::optimal, planner::PlanStatus::degraded_acceptable,
                 planner::PlanStatus::degraded_soft, planner::PlanStatus::fallback_brake})
    if (name == planner::to_string(s)) return s;
  return make_error("unknown solver_status '" + name +
                    "' (valid: optimal, degraded_acceptable, degraded_soft, fallback_brake)");
}

Result<scenario::Decision> decode_command(const msg::ControlCommand& c) {
  const std::string where = "control_command step " + std::to_string(c.step) + ": ";
  if (!finite_all({c.ax_mps2, c.ay_mps2}))
    return make_error(where + "non-finite command (" + std::to_string(c.ax_mps2) + ", " + std::to_string(c.ay_mps2) + ")");
  auto st = parse_plan_status(c.solver_status);
  if (!st) return make_error(where + st.error().message);
  scenario::Decision d;
  d.command = {c.ax_mps2, c.ay_mps2};
  d.status = st.value();
  d.reason = c.reason;
  d.solve_ms = c.solve_time_s * 1e3;
  d.iterations = c.iterations;
  for (const auto& p : c.planned) d.plan.push_back({p.x_m, p.vx_mps, p.y_m, p.vy_mps});
  if (!(c.plan_uncertainty >= 0.0 && c.plan_uncertainty <= 1.0))
    return make_error(where + "plan_uncertainty " + std::to_string(c.plan_uncertainty) + " outside [0, 1]");
  d.plan_uncertainty = c.plan_uncertainty;
  return d;
}

}  // namespace bftsmpc::service
