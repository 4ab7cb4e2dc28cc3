#include "bftsmpc/scenario/multi_ev.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/planner/prediction.hpp"
#include "bftsmpc/scenario/pipeline.hpp"

namespace bftsmpc::scenario {

std::size_t ev_count(const Scenario& sc) { return 1 + sc.other_egos.vehicles.size(); }

const std::string& ev_id(const Scenario& sc, std::size_t ev) {
  static const std::string first = kFirstEgoId;
  BFTSMPC_CHECK(ev < ev_count(sc), "EV " << ev << " of " << ev_count(sc));
  return ev == 0 ? first : sc.other_egos.vehicles[ev - 1].id;
}

const EgoSpec& ev_spec(const Scenario& sc, std::size_t ev) {
  BFTSMPC_CHECK(ev < ev_count(sc), "EV " << ev << " of " << ev_count(sc));
  return ev == 0 ? sc.ego : sc.other_egos.vehicles[ev - 1].spec;
}

Result<std::size_t> find_ev(const Scenario& sc, const std::string& id) {
  std::string valid;
  for (std::size_t i = 0; i < ev_count(sc); ++i) {
    if (ev_id(sc, i) == id) return i;
    valid += (i ? ", " : "") + ev_id(sc, i);
  }
  return make_error("unknown EV '" + id + "' in scenario '" + sc.name + "' (its EVs: " + valid + ")");
}

Scenario single_ev_view(const Scenario& sc, std::size_t ev) {
  Scenario view = sc;
  view.ego = ev_spec(sc, ev);
  view.other_egos.vehicles.clear();
  return view;
}

RunSpec make_multi_ev_run_spec(const Scenario& sc, belief::RiskMethod method, SizeLaw size_law, std::uint64_t seed,
                               RunMode mode, std::uint32_t run_id) {
  if (ev_count(sc) == 1) return make_run_spec(sc, method, size_law, seed, mode, run_id);
  RunSpec spec = make_run_spec(single_ev_view(sc, 0), method, size_law, seed, mode, run_id);
  SourceModel plans;
  plans.name = kEvPlanSource;
  plans.kind = EvidenceKind::scripted;
  for (std::size_t j = 0; j < ev_count(sc); ++j) {
    const EgoSpec& e = ev_spec(sc, j);
    plans.tps.push_back(spec.tps.size());
    spec.evs.push_back({ev_id(sc, j), spec.tps.size(),
                        make_run_spec(single_ev_view(sc, j), method, size_law, seed, mode, run_id).planner,
                        sc.other_egos.plan_uncertainty});
    spec.tps.push_back({ev_id(sc, j), planner::TpType::vehicle, e.length_m, e.width_m,
                        {kEvPlanCandidate, kEvDeviatesCandidate}});
  }
  spec.sources.push_back(std::move(plans));
  return spec;
}

std::vector<int> ev_view_tps(const RunSpec& run, std::size_t ev) {
  BFTSMPC_CHECK(run.evs.empty() ? ev == 0 : ev < run.evs.size(), "EV " << ev << " of " << run.evs.size());
  std::vector<int> local;
  int next = 0;
  for (std::size_t t = 0; t < run.tps.size(); ++t) local.push_back(!run.evs.empty() && run.evs[ev].tp == t ? -1 : next++);
  return local;
}

RunSpec ev_view(const RunSpec& run, std::size_t ev) {
  const std::vector<int> local = ev_view_tps(run, ev);
  if (run.evs.empty()) return run;
  RunSpec v = run;
  v.tps.clear();
  for (std::size_t t = 0; t < run.tps.size(); ++t)
    if (local[t] >= 0) v.tps.push_back(run.tps[t]);
  for (SourceModel& src : v.sources) {
    std::vector<std::size_t> tps;
    for (std::size_t t : src.tps)
      if (local[t] >= 0) tps.push_back(static_cast<std::size_t>(local[t]));
    src.tps = std::move(tps);
  }
  v.planner = run.evs[ev].planner;
  v.evs.clear();
  return v;
}

Result<std::size_t> find_run_ev(const RunSpec& run, const std::string& id) {
  if (run.evs.empty()) {
    if (id == kDefaultEvId) return std::size_t{0};
    return make_error("unknown EV '" + id + "' in run " + std::to_string(run.run_id) + " of scenario '" + run.scenario +
                      "' (its one EV: " + kDefaultEvId + ")");
  }
  std::string valid;
  for (std::size_t i = 0; i < run.evs.size(); ++i) {
    if (run.evs[i].id == id) return i;
    valid += (i ? ", " : "") + run.evs[i].id;
  }
  return make_error("unknown EV '" + id + "' in run " + std::to_string(run.run_id) + " of scenario '" + run.scenario +
                    "' (its EVs: " + valid + ")");
}

RunSpec make_ev_run_spec(const Scenario& sc, std::size_t ev, belief::RiskMethod method, SizeLaw size_law,
                         std::uint64_t seed, RunMode mode, std::uint32_t run_id) {
  return ev_view(make_multi_ev_run_spec(sc, method, size_law, seed, mode, run_id), ev);
}

double stated_plan_uncertainty(planner::PlanStatus status, double plan_uncertainty) {
  const bool met = status == planner::PlanStatus::optimal || status == planner::PlanStatus::degraded_acceptable;
  return met ? plan_uncertainty : 1.0;
}

namespace {

// Positions k = 1..steps of a point moving from `p` at velocity `v`.
std::vector<Eigen::Vector2d> constant_velocity(Eigen::Vector2d p, Eigen::Vector2d v, double T, int steps) {
  std::vector<Eigen::Vector2d> out;
  for (int k = 1; k <= steps; ++k) out.push_back(p + k * T * v);
  return out;
}

// The plan published one step ago, at the times k = 1..steps from now: its ξ_{k+1}, after its last
// state that state moved on at its velocity.
std::vector<Eigen::Vector2d> plan_positions(const std::vector<planner::EgoState>& plan, double T, int steps) {
  const std::size_t last = plan.size() - 1;
  std::vector<Eigen::Vector2d> out;
  for (int k = 1; k <= steps; ++k) {
    const std::size_t idx = static_cast<std::size_t>(k) + 1;
    const planner::EgoState& s = plan[std::min(idx, last)];
    const double ahead = idx > last ? static_cast<double>(idx - last) * T : 0.0;
    out.emplace_back(s.x_m + ahead * s.vx_mps, s.y_m + ahead * s.vy_mps);
  }
  return out;
}

}  // namespace

TpObservation ev_as_tp(std::size_t tp, const EgoState& state, const EgoSpec& spec, const PublishedPlan& plan,
                       const TpModelSpec& model, double T, int steps) {
  TpObservation o;
  o.tp = tp;
  o.position_m = {state.x_m, state.y_m};
  o.velocity_mps = {state.vx_mps, state.vy_mps};
  const OrientedRect footprint = ego_footprint(state, spec);
  o.heading_rad = footprint.heading_rad;
  const Vec2 ext = axis_aligned_extent(footprint);
  o.extent_x_m = ext.x;
  o.extent_y_m = ext.y;
  const planner::NoiseModel noise = planner::default_noise_model(planner::TpType::vehicle);
  Eigen::Matrix<double, 2, 4> K;
  K << 0, -model.speed_gain_per_s, 0, 0, 0, 0, -model.lateral_gain_per_s2, -model.lateral_damping_per_s;
  const std::vector<Eigen::Matrix4d> cov = planner::propagate_covariance(noise.sigma_0, noise, K, T, steps);
  std::vector<Eigen::Matrix2d> pos_cov;
  for (const auto& c : cov) {
    Eigen::Matrix2d m;
    m << c(0, 0), c(0, 2), c(2, 0), c(2, 2);
    pos_cov.push_back(m);
  }
  const Eigen::Vector2d p(state.x_m, state.y_m), v(state.vx_mps, state.vy_mps);
  planner::CandidatePrediction deviates{constant_velocity(p, v, T, steps), pos_cov};
  planner::CandidatePrediction follows = deviates;
  if (plan.states.size() >= 2) follows.positions_m = plan_positions(plan.states, T, steps);
  o.candidates = {std::move(follows), std::move(deviates)};
  return o;
}

EvidenceSample ev_plan_evidence(std::size_t source, std::size_t tp, const PublishedPlan& plan) {
  EvidenceSample e;
  e.source = source;
  e.tp = tp;
  e.kind = EvidenceKind::scripted;
  const double mu = plan.states.size() >= 2 ? plan.uncertainty : 1.0;
  e.masses = {1.0 - mu, 0.0};
  e.uncertainty = mu;
  return e;
}

namespace {

// Every EV but `skip` (none when skip >= the EV count) as TPs M, M+1, ... in EV order.
void add_evs(Observation& obs, const Scenario& sc, std::size_t skip, const std::vector<EgoState>& states,
             const std::vector<PublishedPlan>& plans) {
  const std::size_t n = ev_count(sc);
  BFTSMPC_CHECK(states.size() == n && plans.size() == n, states.size() << " states, " << plans.size() << " plans, " << n
                                                                       << " EVs");
  std::size_t tp = sc.tps.size();
  const std::size_t source = sc.evidence.size();
  for (std::size_t j = 0; j < n; ++j) {
    if (j == skip) continue;
    obs.tps.push_back(ev_as_tp(tp, states[j], ev_spec(sc, j), plans[j], sc.tp_model, sc.simulation.step_s,
                               sc.planner.horizon_steps));
    obs.evidence.push_back(ev_plan_evidence(source, tp, plans[j]));
    ++tp;
  }
}

// Every EV planned by its own in-process pipeline.
class InProcessMultiEv final : public MultiEvPipeline {
 public:
  static Result<std::unique_ptr<InProcessMultiEv>> create(const Scenario& sc, const RunOptions& opt) {
    std::unique_ptr<InProcessMultiEv> m(new InProcessMultiEv());
    for (std::size_t i = 0; i < ev_count(sc); ++i) {
      auto p = InProcessPipeline::create(make_ev_run_spec(sc, i, opt.method, opt.size_law, opt.seed, RunMode::lockstep, 0));
      if (!p) return make_error("EV '" + ev_id(sc, i) + "': " + p.error().message);
      m->ids_.push_back(ev_id(sc, i));
      m->pipelines_.push_back(std::move(p.value()));
    }
    return m;
  }
  Result<std::vector<Decision>> decide_all(const std::vector<Observation>& views, const Observation&) override {
    std::vector<Decision> out;
    for (std::size_t i = 0; i < pipelines_.size(); ++i) {
      auto d = pipelines_[i]->decide(views[i]);
      if (!d) return make_error("EV '" + ids_[i] + "': " + d.error().message);
      out.push_back(std::move(d.value()));
    }
    return out;
  }

 private:
  InProcessMultiEv() = default;
  std::vector<std::string> ids_;
  std::vector<std::unique_ptr<InProcessPipeline>> pipelines_;
};

}  // namespace

void add_other_evs(Observation& obs, const Scenario& sc, std::size_t ev, const std::vector<EgoState>& states,
                   const std::vector<PublishedPlan>& plans) {
  add_evs(obs, sc, ev, states, plans);
}

void add_all_evs(Observation& obs, const Scenario& sc, const std::vector<EgoState>& states,
                 const std::vector<PublishedPlan>& plans) {
  add_evs(obs, sc, ev_count(sc), states, plans);
}

int MultiEvSummary::total_collisions() const {
  int c = 0;
  for (const auto& e : evs) c += e.metrics.collisions;
  for (const auto& p : pairs) c += p.collisions;
  return c;
}

namespace {

nlohmann::json state_json(const EgoState& s) {
  return {{"x_m", s.x_m}, {"vx_mps", s.vx_mps}, {"y_m", s.y_m}, {"vy_mps", s.vy_mps}};
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// One EV's part of a step line of the recording.
nlohmann::json ev_step_json(const std::string& id, const EgoState& state, const Decision& d, double stated_mu,
                            const StepMetrics& m) {
  nlohmann::json plan = nlohmann::json::array();
  for (const auto& p : d.plan) plan.push_back({p.x_m, p.y_m});
  return {{"id", id},
          {"ego", state_json(state)},
          {"command", {{"ax_mps2", d.command.ax_mps2}, {"ay_mps2", d.command.ay_mps2}}},
          {"status", planner::to_string(d.status)},
          {"plan", plan},
          {"plan_uncertainty", stated_mu},
          {"collision", m.collision},
          {"min_distance_m", num(m.min_distance_m)}};
}

// The pair's metrics at the state after a step (time t_s): footprint overlap, distance, and the
// overtake of the EV that started behind (a_behind: EV a).
void add_pair_step(EvPairSummary& pr, const Scenario& sc, const std::vector<EgoState>& after, bool a_behind,
                   double t_s) {
  const OrientedRect ra = ego_footprint(after[pr.a], ev_spec(sc, pr.a));
  const OrientedRect rb = ego_footprint(after[pr.b], ev_spec(sc, pr.b));
  if (overlap(ra, rb)) pr.collisions += 1;
  pr.min_distance_m = std::min(pr.min_distance_m, distance(ra, rb));
  const std::size_t back = a_behind ? pr.a : pr.b, front = a_behind ? pr.b : pr.a;
  if (pr.overtake_time_s < 0 && after[back].x_m > after[front].x_m) {
    pr.overtake_time_s = t_s;
    pr.overtaker = back;
  }
}

}  // namespace

Result<MultiEvSummary> run_multi_ev(const Scenario& sc, const RunOptions& opt, std::ostream* record) {
  auto pipeline = InProcessMultiEv::create(sc, opt);
  if (!pipeline) return make_error(pipeline.error().message);
  return run_multi_ev(sc, opt, *pipeline.value(), record);
}

Result<MultiEvSummary> run_multi_ev(const Scenario& sc, const RunOptions& opt, MultiEvPipeline& pipeline,
                                    std::ostream* record) {
  const std::size_t n = ev_count(sc);
  std::vector<Scenario> views;
  std::vector<std::unique_ptr<World>> worlds;
  for (std::size_t i = 0; i < n; ++i) views.push_back(single_ev_view(sc, i));
  for (std::size_t i = 0; i < n; ++i) worlds.push_back(std::make_unique<World>(views[i], opt.seed, cost_weights(views[i])));
  MultiEvSummary s;
  s.scenario = sc.name;
  s.method = belief::to_string(opt.method);
  s.seed = opt.seed;
  std::vector<std::vector<double>> solve(n);
  for (std::size_t i = 0; i < n; ++i) s.evs.push_back({ev_id(sc, i), {}, 0, {}, {}});
  std::vector<bool> a_behind;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      s.pairs.push_back({a, b, 0, std::numeric_limits<double>::infinity(), -1.0, 0});
      a_behind.push_back(worlds[a]->ego().x_m < worlds[b]->ego().x_m);
    }
  if (record) {
    nlohmann::json evs = nlohmann::json::array();
    for (std::size_t i = 0; i < n; ++i)
      evs.push_back({{"id", ev_id(sc, i)}, {"length_m", ev_spec(sc, i).length_m}, {"width_m", ev_spec(sc, i).width_m}});
    *record << nlohmann::json{{"type", "header"}, {"format", "bftsmpc-multi-ev-record/1"}, {"scenario", sc.name},
                              {"method", s.method}, {"seed", opt.seed}, {"step_s", sc.simulation.step_s},
                              {"steps", sc.simulation.steps}, {"evs", evs}}
                   .dump()
            << "\n";
  }
  std::vector<PublishedPlan> plans(n);
  while (!worlds[0]->done()) {
    std::vector<EgoState> states;
    for (const auto& w : worlds) states.push_back(w->ego());
    const int k = worlds[0]->step_index();
    // The scenario's TPs do not react to the EVs: every World observes the same traffic, so the
    // run's observation takes them from EV 0's.
    std::vector<Observation> obs;
    Observation run;
    for (std::size_t i = 0; i < n; ++i) {
      obs.push_back(worlds[i]->observe());
      if (i == 0) {
        run = obs[0];
        add_all_evs(run, sc, states, plans);
      }
      add_other_evs(obs[i], sc, i, states, plans);
    }
    auto decided = pipeline.decide_all(obs, run);
    if (!decided) return make_error("step " + std::to_string(k) + ": " + decided.error().message);
    BFTSMPC_CHECK(decided->size() == n, decided->size() << " decisions for " << n << " EVs");
    const std::vector<Decision>& decisions = decided.value();
    nlohmann::json line = {{"type", "step"}, {"k", k}, {"t_s", worlds[0]->time_s()}, {"evs", nlohmann::json::array()}};
    for (std::size_t i = 0; i < n; ++i) {
      const Decision& d = decisions[i];
      // The μ the EV stated on the wire (its planner computes it the same way), else computed here.
      plans[i] = {d.plan, d.plan_uncertainty.value_or(stated_plan_uncertainty(d.status, sc.other_egos.plan_uncertainty))};
      const StepMetrics m = worlds[i]->step(d.command);
      EvRunSummary& e = s.evs[i];
      solve[i].push_back(d.solve_ms);
      e.status_counts[planner::to_string(d.status)] += 1;
      if (d.status == planner::PlanStatus::degraded_soft || d.status == planner::PlanStatus::fallback_brake)
        e.degraded_steps += 1;
      line["evs"].push_back(ev_step_json(e.id, states[i], d, plans[i].uncertainty, m));
    }
    std::vector<EgoState> after;
    for (const auto& w : worlds) after.push_back(w->ego());
    for (std::size_t p = 0; p < s.pairs.size(); ++p) add_pair_step(s.pairs[p], sc, after, a_behind[p], worlds[0]->time_s());
    if (record) *record << line.dump() << "\n";
  }
  for (std::size_t i = 0; i < n; ++i) {
    s.evs[i].metrics = worlds[i]->metrics().summary();
    s.evs[i].solve_ms = summarize(solve[i]);
  }
  if (record) *record << nlohmann::json{{"type", "summary"}, {"summary", to_json(s)}}.dump() << "\n";
  return s;
}

nlohmann::json to_json(const MultiEvSummary& s) {
  nlohmann::json evs = nlohmann::json::array();
  for (const auto& e : s.evs)
    evs.push_back({{"id", e.id},
                   {"steps", e.metrics.steps},
                   {"j_sim", num(e.metrics.j_sim)},
                   {"collisions", e.metrics.collisions},
                   {"safety_violations", e.metrics.safety_violations},
                   {"min_distance_m", num(e.metrics.min_distance_m)},
                   {"mean_speed_mps", num(e.metrics.mean_speed_mps)},
                   {"progress_m", num(e.metrics.progress_m)},
                   {"degraded_steps", e.degraded_steps},
                   {"status_counts", e.status_counts},
                   {"solve_ms", {{"median", e.solve_ms.median}, {"p99", e.solve_ms.p99}, {"max", e.solve_ms.max}}}});
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : s.pairs)
    pairs.push_back({{"evs", {s.evs[p.a].id, s.evs[p.b].id}},
                     {"collisions", p.collisions},
                     {"min_distance_m", num(p.min_distance_m)},
                     {"overtake_time_s", p.overtake_time_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(p.overtake_time_s)},
                     {"overtaker", p.overtake_time_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(s.evs[p.overtaker].id)}});
  return {{"scenario", s.scenario}, {"method", s.method}, {"seed", s.seed}, {"evs", evs}, {"ev_pairs", pairs},
          {"total_collisions", s.total_collisions()}};
}

std::string multi_ev_table(const MultiEvSummary& s) {
  std::ostringstream os;
  char line[512];
  std::snprintf(line, sizeof line, "%-8s %10s %6s %6s %8s %8s %9s %5s %8s %8s\n", "EV", "J_sim", "coll", "viol",
                "min_d_m", "v_mean", "progress", "degr", "solve_md", "solve_mx");
  os << line;
  for (const auto& e : s.evs) {
    const auto& m = e.metrics;
    std::snprintf(line, sizeof line, "%-8s %10.1f %6d %6d %8.2f %8.2f %9.1f %5d %8.2f %8.2f\n", e.id.c_str(), m.j_sim,
                  m.collisions, m.safety_violations, m.min_distance_m, m.mean_speed_mps, m.progress_m, e.degraded_steps,
                  e.solve_ms.median, e.solve_ms.max);
    os << line;
  }
  for (const auto& p : s.pairs) {
    std::snprintf(line, sizeof line, "EVs %s-%s: collisions %d, min distance %.2f m, ", s.evs[p.a].id.c_str(),
                  s.evs[p.b].id.c_str(), p.collisions, p.min_distance_m);
    os << line;
    if (p.overtake_time_s < 0) os << "no overtake\n";
    else {
      std::snprintf(line, sizeof line, "%s ahead from t = %.1f s\n", s.evs[p.overtaker].id.c_str(), p.overtake_time_s);
      os << line;
    }
  }
  return os.str();
}

}  // namespace bftsmpc::scenario
