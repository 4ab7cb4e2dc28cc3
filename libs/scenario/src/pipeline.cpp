#include "bftsmpc/scenario/pipeline.hpp"

#include <algorithm>
#include <cmath>

#include "bftsmpc/belief/combination.hpp"
#include "bftsmpc/common/check.hpp"

namespace bftsmpc::scenario {

Result<FusionStage> FusionStage::create(const RunSpec& spec, std::vector<bool> served) {
  BFTSMPC_CHECK(served.empty() || served.size() == spec.tps.size(),
                "served flags " << served.size() << " for " << spec.tps.size() << " TPs");
  FusionStage f;
  f.tps_ = spec.tps;
  for (std::size_t t = 0; t < spec.tps.size(); ++t)
    if (served.empty() || served[t]) f.served_.push_back(t);
  f.sources_ = spec.sources;
  f.time_update_ = spec.fusion_time_update;
  f.estimate_.resize(spec.tps.size());
  f.estimators_.resize(spec.sources.size());
  for (std::size_t s = 0; s < spec.sources.size(); ++s) {
    const auto& src = spec.sources[s];
    if (src.kind != EvidenceKind::measurement) continue;
    belief::PerturbationConfig cfg;
    cfg.gain = src.perturbation_gain;
    cfg.window = src.perturbation_window_steps;
    for (std::size_t t = 0; t < spec.tps.size(); ++t) {
      auto est = belief::PerturbationEstimator::create(static_cast<int>(spec.tps[t].candidates.size()), cfg);
      if (!est) return make_error("evidence source '" + src.name + "': " + est.error().message);
      f.estimators_[s].push_back(std::move(est.value()));
    }
  }
  return f;
}

Result<std::vector<double>> measurement_beliefs(const EvidenceSample& e, const SourceModel& src) {
  const double sigma = src.likelihood_std_m;
  return belief::likelihood_beliefs(0.0, e.candidate_offsets_m, std::span<const double>(&sigma, 1));
}

Result<std::vector<FusedOpinion>> FusionStage::fuse(std::vector<EvidenceSample> evidence) {
  // World::observe's order (by source, then TP): the fusion of several sources is order-dependent
  // in floating point, and the perturbation estimators are per (source, TP).
  std::stable_sort(evidence.begin(), evidence.end(), [](const auto& a, const auto& b) {
    return a.source != b.source ? a.source < b.source : a.tp < b.tp;
  });
  std::vector<std::vector<belief::Opinion>> per_tp(tps_.size());
  for (const auto& e : evidence) {
    BFTSMPC_CHECK(e.tp < tps_.size() && e.source < sources_.size(), "tp=" << e.tp << " source=" << e.source);
    BFTSMPC_CHECK(std::binary_search(served_.begin(), served_.end(), e.tp), "tp=" << e.tp << " not served");
    const auto& src = sources_[e.source];
    BFTSMPC_CHECK(e.kind == src.kind, "source " << src.name << ": sample kind " << to_string(e.kind));
    const std::string where = "TP '" + tps_[e.tp].name + "', source '" + src.name + "': ";
    if (e.kind == EvidenceKind::scripted) {
      auto op = belief::MassFunction::from_singletons(e.masses, e.uncertainty, 1e-9);
      if (!op) return make_error(where + op.error().message);
      per_tp[e.tp].push_back(std::move(op.value()));
    } else {
      auto b = measurement_beliefs(e, src);
      if (!b) return make_error(where + b.error().message);
      auto op = estimators_[e.source][e.tp].update_opinion(b.value());
      if (!op) return make_error(where + op.error().message);
      auto disc = belief::discount(op.value(), src.discount_rate);
      if (!disc) return make_error(where + disc.error().message);
      per_tp[e.tp].push_back(std::move(disc.value()));
    }
  }
  std::vector<FusedOpinion> out;
  for (std::size_t t : served_) {
    const auto& ops = per_tp[t];
    const std::string who = "TP '" + tps_[t].name + "': ";
    if (ops.empty()) return make_error(who + "no evidence this step");
    belief::Opinion fused = ops.front();
    double conflict = 0.0;
    if (ops.size() > 1) {
      auto cbf = belief::cumulative_fusion(ops);
      if (!cbf) return make_error(who + cbf.error().message);
      auto c2u = belief::conflict_to_uncertainty(cbf.value(), ops);
      if (!c2u) return make_error(who + c2u.error().message);
      fused = c2u.value();
      int pairs = 0;
      for (std::size_t i = 0; i < ops.size(); ++i)
        for (std::size_t j = i + 1; j < ops.size(); ++j) {
          auto d = belief::degree_of_conflict(ops[i], ops[j]);
          if (d) conflict += d.value();
          ++pairs;
        }
      conflict /= pairs;
    }
    if (time_update_) {
      if (!estimate_[t]) {
        auto init = belief::initial_opinion(static_cast<int>(tps_[t].candidates.size()));
        if (!init) return make_error(init.error().message);
        estimate_[t] = init.value();
      }
      auto upd = belief::time_update(*estimate_[t], fused);
      if (!upd) return make_error(who + upd.error().message);
      fused = upd.value();
    }
    estimate_[t] = fused;
    out.push_back({fused, conflict, static_cast<uint32_t>(ops.size())});
  }
  return out;
}

planner::PlannerConfig planner_config(const Scenario& sc, SizeLaw size_law) {
  planner::PlannerConfig c;
  c.sample_time_s = sc.simulation.step_s;
  c.horizon_steps = sc.planner.horizon_steps;
  c.v_ref_mps = sc.ego.v_ref_mps;
  c.lane_centre_y_m = sc.road.lanes[sc.ego.reference_lane].centre_y_m;
  c.lane_centres_m.clear();
  for (const auto& l : sc.road.lanes) c.lane_centres_m.push_back(l.centre_y_m);
  const auto& lim = sc.ego.limits;
  c.y_min_m = lim.y_m.lo;
  c.y_max_m = lim.y_m.hi;
  c.vx_min_mps = lim.vx_mps.lo;
  c.vx_max_mps = lim.vx_mps.hi;
  c.vy_min_mps = lim.vy_mps.lo;
  c.vy_max_mps = lim.vy_mps.hi;
  c.ax_min_mps2 = lim.ax_mps2.lo;
  c.ax_max_mps2 = lim.ax_mps2.hi;
  c.ay_min_mps2 = lim.ay_mps2.lo;
  c.ay_max_mps2 = lim.ay_mps2.hi;
  c.ev_length_m = sc.ego.length_m;
  c.ev_width_m = sc.ego.width_m;
  c.size_law = size_law == SizeLaw::confidence_region ? planner::SizeLaw::confidence_region
                                                      : planner::SizeLaw::linearized_gaussian;
  c.footprint_enclosing_factor = sc.planner.footprint_factor;
  c.beta_cap = sc.planner.beta_cap;
  c.degraded_choice = sc.planner.degraded_choice;
  c.linear_solver = sc.planner.linear_solver;
  return c;
}

belief::RiskParams risk_params(const Scenario& sc) {
  belief::RiskParams p;
  p.beta_all = sc.method.beta_all;
  p.beta_most_likely = sc.method.beta_most_likely;
  p.gamma = sc.method.gamma;
  p.alpha = sc.method.alpha;
  return p;
}

Result<PlanningStage> PlanningStage::create(const RunSpec& spec) {
  auto p = planner::Planner::create(spec.planner);
  if (!p) return make_error(p.error().message);
  PlanningStage s(std::move(p.value()));
  s.tps_ = spec.tps;
  return s;
}

planner::PlanResult PlanningStage::plan(const Observation& obs, const std::vector<std::vector<belief::CandidateRisk>>& risk) {
  BFTSMPC_CHECK(risk.size() == obs.tps.size(), "risk for " << risk.size() << " TPs, " << obs.tps.size() << " observed");
  std::vector<planner::TrafficParticipant> tps;
  for (std::size_t i = 0; i < obs.tps.size(); ++i) {
    const auto& o = obs.tps[i];
    BFTSMPC_CHECK(o.tp < tps_.size(), "tp " << o.tp << " of " << tps_.size());
    const auto& spec = tps_[o.tp];
    BFTSMPC_CHECK(risk[i].size() == o.candidates.size(), "TP " << spec.name << ": " << risk[i].size() << " risks, "
                                                                << o.candidates.size() << " candidates");
    planner::TrafficParticipant tp;
    tp.id = static_cast<int>(o.tp);
    tp.type = spec.type;
    tp.length_m = o.extent_x_m;
    tp.width_m = o.extent_y_m;
    for (std::size_t c = 0; c < o.candidates.size(); ++c) {
      planner::TpCandidate cand;
      cand.prediction = o.candidates[c];
      cand.risk = {risk[i][c].beta, risk[i][c].scale, risk[i][c].active};
      tp.candidates.push_back(std::move(cand));
    }
    tps.push_back(std::move(tp));
  }
  planner::EgoState ego{obs.ego.x_m, obs.ego.vx_mps, obs.ego.y_m, obs.ego.vy_mps};
  // u_{-1} is what the world applied, not what this planner last commanded (they differ when a
  // late command was replaced by the previous one). Checked finite where it is decoded.
  planner_.set_last_applied_input(Eigen::Vector2d(obs.last_applied.ax_mps2, obs.last_applied.ay_mps2));
  return planner_.plan(ego, tps);
}

Result<std::unique_ptr<InProcessPipeline>> InProcessPipeline::create(const RunSpec& spec) {
  if (auto st = validate(spec); !st) return make_error(st.error().message);
  auto f = FusionStage::create(spec);
  if (!f) return make_error(f.error().message);
  auto p = PlanningStage::create(spec);
  if (!p) return make_error(p.error().message);
  std::unique_ptr<InProcessPipeline> out(new InProcessPipeline(std::move(f.value()), std::move(p.value())));
  out->method_ = spec.method;
  out->params_ = spec.risk;
  return out;
}

Result<Decision> InProcessPipeline::decide(const Observation& obs) {
  auto opinions = fusion_.fuse(obs.evidence);
  if (!opinions) return make_error(opinions.error().message);
  Decision d;
  std::vector<std::vector<belief::CandidateRisk>> risk;
  for (const auto& fused : opinions.value()) {
    const auto& op = fused.opinion;
    auto r = belief::compute_risk(op, method_, params_);
    if (!r) return make_error(r.error().message);
    TpDecision td;
    td.masses = op.singleton_masses();
    td.uncertainty = op.uncertainty();
    td.risk = r.value();
    risk.push_back(r.value());
    d.tps.push_back(std::move(td));
  }
  planner::PlanResult pr = planning_.plan(obs, risk);
  d.command = {pr.u0(0), pr.u0(1)};
  d.status = pr.status;
  d.reason = pr.reason;
  d.solve_ms = pr.solve_ms;
  d.iterations = pr.iterations_total;
  d.plan = pr.states;
  return d;
}

}  // namespace bftsmpc::scenario
