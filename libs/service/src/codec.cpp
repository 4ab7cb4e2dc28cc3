#include "bftsmpc/service/codec.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "bftsmpc/belief/frame.hpp"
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

}  // namespace

Result<msg::Evidence> encode_evidence(const scenario::EvidenceSample& s, const scenario::Scenario& sc, int64_t step) {
  msg::Evidence e;
  e.step = step;
  e.tp_id = static_cast<int32_t>(s.tp);
  e.source_id = static_cast<int32_t>(s.source);
  const auto& src = sc.evidence.at(s.source);
  if (s.kind == scenario::EvidenceKind::scripted) {
    e.frame_size = static_cast<uint32_t>(s.masses.size());
    for (std::size_t i = 0; i < s.masses.size(); ++i)
      e.focal_sets.push_back({belief::singleton(static_cast<int>(i)), s.masses[i]});
    e.focal_sets.push_back({belief::full_set(static_cast<int>(s.masses.size())), s.uncertainty});
    e.discount_rate = 0.0;
  } else {
    // The same call FusionStage::fuse makes (offset of the measurement from each candidate path).
    auto b = scenario::measurement_beliefs(s, src);
    if (!b) return make_error(key_of("evidence", step, e.tp_id, e.source_id) + b.error().message);
    e.frame_size = static_cast<uint32_t>(b->size());
    for (std::size_t i = 0; i < b->size(); ++i) e.focal_sets.push_back({belief::singleton(static_cast<int>(i)), (*b)[i]});
    e.discount_rate = src.discount_rate;
  }
  return e;
}

Result<DecodedEvidence> decode_evidence(const msg::Evidence& e, const scenario::Scenario& sc) {
  const std::string where = key_of("evidence", e.step, e.tp_id, e.source_id);
  if (e.tp_id < 0 || static_cast<std::size_t>(e.tp_id) >= sc.tps.size())
    return make_error(where + "unknown tp_id " + std::to_string(e.tp_id) + " (scenario has " +
                      std::to_string(sc.tps.size()) + " TPs)");
  if (e.source_id < 0 || static_cast<std::size_t>(e.source_id) >= sc.evidence.size())
    return make_error(where + "unknown source_id " + std::to_string(e.source_id) + " (scenario has " +
                      std::to_string(sc.evidence.size()) + " sources)");
  const auto& src = sc.evidence[e.source_id];
  const std::size_t m = sc.tps[e.tp_id].candidates.size();
  if (e.frame_size != m)
    return make_error(where + "frame_size " + std::to_string(e.frame_size) + " but TP '" + sc.tps[e.tp_id].id +
                      "' has " + std::to_string(m) + " candidates");
  DecodedEvidence d;
  d.source = e.source_id;
  d.tp = e.tp_id;
  d.kind = src.kind;
  const std::size_t expected = src.kind == scenario::EvidenceKind::scripted ? m + 1 : m;
  if (e.focal_sets.size() != expected)
    return make_error(where + std::to_string(e.focal_sets.size()) + " focal sets, expected " +
                      std::to_string(expected) + " for a " + scenario::to_string(src.kind) + " source");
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
  if (src.kind == scenario::EvidenceKind::scripted) {
    for (std::size_t i = 0; i < m; ++i) d.masses.push_back(e.focal_sets[i].mass);
    d.uncertainty = e.focal_sets[m].mass;
    if (e.discount_rate != 0.0)
      return make_error(where + "discount_rate " + std::to_string(e.discount_rate) + " on a scripted source (expected 0)");
  } else {
    for (std::size_t i = 0; i < m; ++i) d.beliefs.push_back(e.focal_sets[i].mass);
    if (e.discount_rate != src.discount_rate)
      return make_error(where + "discount_rate " + std::to_string(e.discount_rate) + " but source '" + src.name +
                        "' has " + std::to_string(src.discount_rate));
  }
  return d;
}

msg::Opinion encode_opinion(const belief::Opinion& fused, int64_t step, int tp_id, double conflict,
                            uint32_t num_sources) {
  msg::Opinion o;
  o.step = step;
  o.tp_id = tp_id;
  o.frame_size = static_cast<uint32_t>(fused.frame_size());
  for (const auto& f : fused.focal()) o.focal_sets.push_back({f.set, f.mass});
  o.uncertainty = fused.uncertainty();
  o.conflict = conflict;
  for (int i = 0; i < fused.frame_size(); ++i) o.belief.push_back(belief::belief(fused, belief::singleton(i)));
  o.plausibility = belief::singleton_plausibilities(fused);
  o.num_sources = num_sources;
  return o;
}

Result<belief::Opinion> decode_opinion(const msg::Opinion& o) {
  const std::string where = key_of("opinion", o.step, o.tp_id);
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

msg::RiskAssessment encode_risk(const std::vector<belief::CandidateRisk>& risk, belief::RiskMethod method, int64_t step,
                                int tp_id) {
  msg::RiskAssessment r;
  r.step = step;
  r.tp_id = tp_id;
  r.method = std::string(belief::to_string(method));
  for (std::size_t i = 0; i < risk.size(); ++i)
    r.candidates.push_back({static_cast<int32_t>(i), risk[i].beta, risk[i].scale, risk[i].active});
  return r;
}

Result<std::vector<belief::CandidateRisk>> decode_risk(const msg::RiskAssessment& r, int expected) {
  const std::string where = key_of("risk_assessment", r.step, r.tp_id);
  if (expected >= 0 && r.candidates.size() != static_cast<std::size_t>(expected))
    return make_error(where + std::to_string(r.candidates.size()) + " candidates, expected " + std::to_string(expected));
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

msg::EgoState encode_ego(const scenario::EgoState& ego, const scenario::Command& last_u, int64_t step, double time_s,
                         const scenario::Scenario& sc) {
  msg::EgoState e;
  e.step = step;
  e.time_s = time_s;
  e.x_m = ego.x_m;
  e.vx_mps = ego.vx_mps;
  e.y_m = ego.y_m;
  e.vy_mps = ego.vy_mps;
  e.ax_mps2 = last_u.ax_mps2;
  e.ay_mps2 = last_u.ay_mps2;
  e.length_m = sc.ego.length_m;
  e.width_m = sc.ego.width_m;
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

msg::CandidateTrajectories encode_candidates(const scenario::TpObservation& tp, const scenario::Scenario& sc,
                                             int64_t step) {
  msg::CandidateTrajectories c;
  c.step = step;
  c.tp_id = static_cast<int32_t>(tp.tp);
  const auto& spec = sc.tps.at(tp.tp);
  c.tp_kind = scenario::to_string(spec.type);
  c.length_m = tp.extent_x_m;
  c.width_m = tp.extent_y_m;
  c.dt_s = sc.simulation.step_s;
  for (std::size_t i = 0; i < tp.candidates.size(); ++i) {
    msg::Candidate cand;
    cand.candidate_index = static_cast<int32_t>(i);
    cand.label = spec.candidates.at(i).name;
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
      p.t_s = static_cast<double>(k + 1) * sc.simulation.step_s;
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

Result<scenario::TpObservation> decode_candidates(const msg::CandidateTrajectories& c, const scenario::Scenario& sc) {
  const std::string where = key_of("candidate_trajectories", c.step, c.tp_id);
  if (c.tp_id < 0 || static_cast<std::size_t>(c.tp_id) >= sc.tps.size())
    return make_error(where + "unknown tp_id " + std::to_string(c.tp_id));
  const auto& spec = sc.tps[c.tp_id];
  if (c.candidates.size() != spec.candidates.size())
    return make_error(where + std::to_string(c.candidates.size()) + " candidates, TP '" + spec.id + "' has " +
                      std::to_string(spec.candidates.size()));
  if (!finite_all({c.length_m, c.width_m}) || c.length_m <= 0.0 || c.width_m <= 0.0)
    return make_error(where + "footprint extents " + std::to_string(c.length_m) + " x " + std::to_string(c.width_m) +
                      " must be finite and > 0");
  const std::size_t n = static_cast<std::size_t>(sc.planner.horizon_steps);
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

msg::ControlCommand encode_command(const planner::PlanResult& plan, int64_t step, int64_t input_step,
                                   int64_t input_source_timestamp_ns, double step_s) {
  msg::ControlCommand c;
  c.step = step;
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
  return d;
}

}  // namespace bftsmpc::service
