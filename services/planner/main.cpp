// bftsmpc-planner: the SMPC planner service. For step k it waits for the tick
// (bftsmpc/scenario_step), the EV state (bftsmpc/ego_state), the candidates of every TP
// (bftsmpc/candidate_trajectories) and their risk parameters (bftsmpc/risk_assessment), plans with
// scenario::PlanningStage (libs/planner, Ipopt) and publishes bftsmpc/control_command. The
// planning problem and the TPs come from bftsmpc/run_spec (the service opens no scenario file);
// the solver settings are the library's, with the lockstep limits in lockstep runs and the
// library's real-time limits in real-time runs. Inputs, outputs, QoS and failure modes:
// docs/services.md.
//
// With several EVs (docs/services.md "Several ego vehicles") one planner process plans one EV
// (--ev ID, or the config key planner.ev; default ev0): it takes only that EV's ego_state, plans
// against every other TP of the run (the other EVs included, as the run spec lists them) and
// publishes control_command with its EV id; its heartbeat names the EV (ev_id) and announces it
// as "shard" K/N (K = the EV's place in the run spec's EVs, N = their number).
//
//   bftsmpc-planner --config deploy/config/planner.yaml [--ev ID] [--transport T] [--domain N]
//                   [--log-level L] [--run-id ID]...

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <map>
#include <set>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/check.hpp"

#include "bftsmpc/planner/config_yaml.hpp"
#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/config.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/stage_main.hpp"
#include "bftsmpc/service/step_assembler.hpp"

using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {

struct PlannerServiceConfig {
  CommonConfig service;
  /// "from_run" (the run spec's size law) | confidence_region | linearized_gaussian.
  std::string size_law = "from_run";
  /// A solve longer than this is counted (deadline_misses) and reported; the command is still sent.
  double deadline_s = 0.2;
  int max_pending_steps = 16;
  /// Real-time runs: a step whose tick, EV state and candidates are all there but the risk of some
  /// TP is not, this long after the step's first sample, is planned with that TP as total
  /// ignorance (belief::ignorance_risk). Optional key; lockstep runs always wait for the risk.
  double input_timeout_s = 0.05;
  /// Solver settings under the run's problem (planner.solver: every key of a planner settings
  /// file is allowed except the problem's, which come from the run spec; {} = the library's).
  planner::PlannerConfig solver;
  /// The EV this process plans (optional key `ev`; --ev overrides it).
  std::string ev = scenario::kDefaultEvId;
};

/// An EV id as a scenario names its EVs. Error: names the value.
Status check_ev_id(const std::string& id) {
  const bool ok = !id.empty() && std::all_of(id.begin(), id.end(), [](unsigned char ch) {
    return std::isalnum(ch) || ch == '_' || ch == '-';
  });
  if (ok) return Ok{};
  return make_error("EV id '" + id + "' is not an EV id (letters, digits, '_' and '-', e.g. ev0)");
}

Result<PlannerServiceConfig> load_config(const std::string& path) {
  auto doc = load_yaml_file(path);
  if (!doc) return make_error(doc.error().message);
  ConfigReader r(path, doc.value());
  PlannerServiceConfig c;
  c.service = read_common_config(r);
  r.push("planner");
  c.size_law = r.string("size_law", {"from_run", "confidence_region", "linearized_gaussian"});
  c.deadline_s = r.number("deadline_s", 0.001, 60.0);
  c.max_pending_steps = static_cast<int>(r.integer("max_pending_steps", 1, 1000));
  if (auto t = r.optional_number("input_timeout_s", 0.001, 60.0)) c.input_timeout_s = *t;
  if (auto ev = r.optional_string("ev")) {
    if (auto st = check_ev_id(*ev); !st) r.error("ev", st.error().message);
    c.ev = *ev;
  }
  if (auto solver = planner::read_planner_config(r, "solver")) {
    c.solver = solver.value();
    for (const auto& key : scenario::problem_fields_differing(c.solver, planner::PlannerConfig{}))
      r.error("solver", key + " is part of the run's problem (it comes with the run spec), not a planner "
                         "service setting");
  }
  r.pop();
  if (auto st = r.finish(); !st) return make_error(st.error().message);
  return c;
}

/// What step k needs: the tick, the EV state, and the candidates and risk of every TP of the tick.
struct PlannerStep {
  std::optional<msg::ScenarioStep> tick;
  std::optional<std::pair<scenario::EgoState, msg::EgoState>> ego;
  std::map<int, scenario::TpObservation> candidates;
  std::map<int, std::vector<belief::CandidateRisk>> risk;
  /// Set by the input timeout (real time): a missing risk is taken as total ignorance.
  bool risk_timed_out = false;
};

/// Everything but (possibly) the risk is there.
bool complete_but_risk(const PlannerStep& p) {
  if (!p.tick || !p.ego) return false;
  for (int32_t t : p.tick->tp_ids)
    if (!p.candidates.count(t)) return false;
  return true;
}

bool complete(const PlannerStep& p) {
  if (!complete_but_risk(p)) return false;
  if (p.risk_timed_out) return true;
  for (int32_t t : p.tick->tp_ids)
    if (!p.risk.count(t)) return false;
  return true;
}

class PlannerService {
 public:
  PlannerService(const PlannerServiceConfig& cfg, HealthReporter& health,
                 std::unique_ptr<transport::Publisher<msg::ControlCommand>> pub, RunGate& gate)
      : cfg_(cfg), health_(health), pub_(std::move(pub)), gate_(gate), ev_(cfg.ev) {
    health_.set_ev_id(ev_);
  }

  /// --ev: the EV this process plans (checked by check_ev_id before).
  void set_ev(const std::string& ev) {
    ev_ = ev;
    health_.set_ev_id(ev_);
  }
  static Status check_ev(const std::string& ev) { return check_ev_id(ev); }

  /// The configured solver settings; the run spec adds the problem (and, in lockstep, the
  /// lockstep limits; in real time the configured per-solve and per-step limits stay).
  planner::PlannerConfig solver_settings() const { return cfg_.solver; }

  Status configure(const scenario::RunSpec& run) {
    // This EV's view of the run: its own TP left out, its planning problem.
    auto ev = scenario::find_run_ev(run, ev_);
    if (!ev) return make_error("planner --ev " + ev_ + ": " + ev.error().message);
    run_tps_ = run.tps.size();
    local_tp_ = scenario::ev_view_tps(run, ev.value());
    scenario::RunSpec spec = scenario::ev_view(run, ev.value());
    health_.set_counter(kShardIndexCounter, static_cast<int64_t>(ev.value()) + 1);
    health_.set_counter(kShardCountCounter, static_cast<int64_t>(std::max<std::size_t>(1, run.evs.size())));
    spec_ = spec;
    plan_uncertainty_.reset();
    if (!run.evs.empty()) plan_uncertainty_ = run.evs[ev.value()].plan_uncertainty;
    if (cfg_.size_law != "from_run") {
      spec_.planner.size_law = cfg_.size_law == "confidence_region" ? planner::SizeLaw::confidence_region
                                                                    : planner::SizeLaw::linearized_gaussian;
    }
    auto stage = scenario::PlanningStage::create(spec_);
    if (!stage) return make_error(stage.error().message);
    stage_ = std::make_unique<scenario::PlanningStage>(std::move(stage.value()));
    first_seen_.clear();
    ignorant_.clear();
    steps_ = std::make_unique<StepAssembler<PlannerStep>>(
        ServeRule::newest_only, static_cast<std::size_t>(cfg_.max_pending_steps), complete);
    const auto& c = spec_.planner;
    spdlog::info("run {}: size law {}, linear solver {}, N = {}, limits per solve {} s / per step {} s, deadline {} s",
                 spec.run_id, planner::to_string(c.size_law), planner::to_string(stage_->linear_solver()),
                 c.horizon_steps, c.max_cpu_time_s, c.step_time_budget_s, cfg_.deadline_s);
    return Ok{};
  }

  void unload() {
    retire_outputs(pub_, health_);
    health_.set_counter(kShardIndexCounter, 1);
    health_.set_counter(kShardCountCounter, 1);
    local_tp_.clear();
    stage_.reset();
    steps_.reset();
    first_seen_.clear();
    ignorant_.clear();
  }

  /// Called every 10 ms (stage_main.hpp): in real time, plans the newest pending step with total
  /// ignorance for the TPs whose risk is still missing input_timeout_s after its first sample.
  void poll() {
    if (!steps_ || spec_.mode != scenario::RunMode::realtime) return;
    first_seen_.erase(first_seen_.begin(), first_seen_.upper_bound(steps_->last_served()));
    if (first_seen_.empty()) return;
    const auto [k, since] = *first_seen_.rbegin();
    if (std::chrono::steady_clock::now() - since < std::chrono::duration<double>(cfg_.input_timeout_s)) return;
    PlannerStep* p = steps_->slot(k);
    if (!p || !complete_but_risk(*p)) return;
    p->risk_timed_out = true;
    try_plan();
  }

  void on_step(const msg::ScenarioStep& s) {
    if (!gate_.admits(s.run_id)) return;
    msg::ScenarioStep mine = s;  // the TPs of this EV's view
    mine.tp_ids.clear();
    for (int32_t t : s.tp_ids) {
      if (t < 0 || static_cast<std::size_t>(t) >= run_tps_)
        return malformed("scenario_step " + std::to_string(s.step) + ": unknown tp_id " + std::to_string(t), s.step);
      if (local_tp_[t] >= 0) mine.tp_ids.push_back(local_tp_[t]);
    }
    if (auto* p = slot(s.step)) p->tick = std::move(mine);
    try_plan();
  }

  void on_ego(const msg::EgoState& e) {
    if (!gate_.admits(e.run_id)) return;
    if (e.ev_id != ev_) {  // another EV's planner serves it
      health_.add_counter("other_ev_samples");
      return;
    }
    auto d = decode_ego(e);
    if (!d) return malformed(d.error().message, e.step);
    if (auto* p = slot(e.step)) p->ego = std::make_pair(d.value(), e);
    try_plan();
  }

  void on_candidates(const msg::CandidateTrajectories& c) {
    if (!gate_.admits(c.run_id)) return;
    auto local = localised(c);
    if (!local) return;
    auto d = decode_candidates(*local, spec_);
    if (!d) return malformed(d.error().message, c.step);
    if (auto* p = slot(c.step)) p->candidates[local->tp_id] = std::move(d.value());
    try_plan();
  }

  void on_risk(const msg::RiskAssessment& r) {
    if (!gate_.admits(r.run_id)) return;
    auto local = localised(r);
    if (!local) return;
    auto d = decode_risk(*local, &spec_);
    if (!d) return malformed(d.error().message, r.step);
    if (auto* p = slot(r.step)) p->risk[local->tp_id] = std::move(d.value());
    try_plan();
  }

 private:
  /// A sample about a TP of the run with the tp_id of this EV's view; nullopt for this EV's own TP.
  /// An unknown tp_id is left as is (it is out of the view's range too): the decoder reports it.
  template <typename M>
  std::optional<M> localised(const M& m) const {
    M out = m;
    if (m.tp_id >= 0 && static_cast<std::size_t>(m.tp_id) < local_tp_.size()) {
      if (local_tp_[m.tp_id] < 0) return std::nullopt;
      out.tp_id = local_tp_[m.tp_id];
    }
    return out;
  }

  void malformed(const std::string& what, int64_t step) {
    health_.add_counter("malformed_samples");
    health_.report_error(what, step);
  }

  PlannerStep* slot(int64_t step) {
    PlannerStep* p = steps_->slot(step);
    if (p) first_seen_.try_emplace(step, std::chrono::steady_clock::now());
    (void)steps_->take_overflowed();  // newest_only: a backlog is expected in real time; counted
    const auto& n = steps_->counts();
    health_.set_counter("stale_samples", n.stale);
    health_.set_counter("overflow_dropped_steps", n.overflow_dropped);
    return p;
  }

  void try_plan() {
    auto next = steps_->next();
    if (!next) return;
    health_.set_counter("skipped_steps", steps_->counts().skipped);
    health_.set_counter("dropped_incomplete_steps", steps_->counts().dropped_incomplete);
    const int64_t k = next->first;
    PlannerStep& p = next->second;
    scenario::Observation obs;
    obs.step = static_cast<int>(k);
    obs.time_s = p.tick->time_s;
    obs.ego = p.ego->first;
    obs.last_applied = {p.ego->second.ax_mps2, p.ego->second.ay_mps2};  // finite: checked by decode_ego
    std::vector<std::vector<belief::CandidateRisk>> risk;
    std::string ignorance;
    for (int32_t t : p.tick->tp_ids) {
      obs.tps.push_back(p.candidates.at(t));
      risk.push_back(risk_of(p, t, k, ignorance));
    }
    planner::PlanResult pr = stage_->plan(obs, risk);
    if (!ignorance.empty())
      pr.reason += std::string(pr.reason.empty() ? "" : "; ") +
                   fmt::format("total ignorance for TP {} (no risk within input_timeout_s={} s)", ignorance,
                               cfg_.input_timeout_s);
    msg::ControlCommand c = encode_command(pr, spec_.run_id, k, p.ego->second.step, p.ego->second.source_timestamp_ns,
                                           spec_.step_s, ev_);
    c.plan_uncertainty = plan_uncertainty_ ? scenario::stated_plan_uncertainty(pr.status, *plan_uncertainty_) : 1.0;
    c.source_timestamp_ns = wall_now_ns();
    if (auto st = pub_.write(c); !st) health_.report_error("command write: " + st.error().message, k);
    health_.add_counter("commands_out");
    if (pr.status != planner::PlanStatus::optimal)
      health_.add_counter(std::string("status_") + planner::to_string(pr.status));
    if (pr.deadline_hit) health_.add_counter("deadline_hits");  // stopped inside Ipopt at step_time_budget_s
    if (pr.solve_ms > cfg_.deadline_s * 1e3) {
      health_.add_counter("deadline_misses");
      spdlog::warn("step {}: solve took {:.1f} ms > deadline {:.1f} ms", k, pr.solve_ms, cfg_.deadline_s * 1e3);
    }
    spdlog::debug("step {}: {} in {:.2f} ms, u = ({:.3f}, {:.3f})", k, planner::to_string(pr.status), pr.solve_ms,
                  pr.u0(0), pr.u0(1));
    health_.set_state("running", k);
  }

  /// The risk of TP `t` for step k: received, or (input timeout) total ignorance, counted and
  /// logged on each change; `ignorance` collects the TPs that took it ("0, 2").
  std::vector<belief::CandidateRisk> risk_of(const PlannerStep& p, int32_t t, int64_t k, std::string& ignorance) {
    if (auto it = p.risk.find(t); it != p.risk.end()) {
      if (ignorant_.erase(t)) {
        spdlog::info("step {}: TP {} risk received again; planning with it", k, t);
        health_.set_counter("ignorance_tps", static_cast<int64_t>(ignorant_.size()));
      }
      return it->second;
    }
    const auto& tp = spec_.tps.at(static_cast<std::size_t>(t));
    auto r = belief::ignorance_risk(static_cast<int>(tp.candidates.size()), spec_.method, spec_.risk);
    BFTSMPC_CHECK(r.ok(), "ignorance_risk of a validated run spec: " << r.error().message);
    if (ignorant_.insert(t).second) {  // logged (as a warning) by report_error
      health_.report_error("step " + std::to_string(k) + ": no risk for TP " + std::to_string(t) +
                               " within input_timeout_s: planned as total ignorance",
                           k);
    }
    health_.add_counter("ignorance_tp_steps");
    health_.set_counter("ignorance_tps", static_cast<int64_t>(ignorant_.size()));
    ignorance += (ignorance.empty() ? "" : ", ") + std::to_string(t);
    return r.value();
  }

  const PlannerServiceConfig& cfg_;
  HealthReporter& health_;
  RunPublisher<msg::ControlCommand> pub_;
  RunGate& gate_;
  scenario::RunSpec spec_;
  std::unique_ptr<scenario::PlanningStage> stage_;
  std::unique_ptr<StepAssembler<PlannerStep>> steps_;
  std::map<int64_t, std::chrono::steady_clock::time_point> first_seen_;  ///< pending step -> first sample
  std::set<int32_t> ignorant_;  ///< TPs planned as total ignorance at the last step
  std::string ev_;                ///< the EV this process plans
  std::size_t run_tps_ = 0;       ///< TPs of the run (this EV's included)
  std::vector<int> local_tp_;     ///< run tp_id -> tp_id of this EV's view (-1: this EV)
  std::optional<double> plan_uncertainty_;  ///< several EVs: μ stated with a plan meeting every constraint
};

}  // namespace

int main(int argc, char** argv) {
  return run_stage_service<PlannerService>(
      argc, argv, StageSpec{"bftsmpc-planner", "planner", "SMPC planner on Ipopt (DDS service)"}, load_config,
      topics::control_command, [](auto& in) {
        in(topics::scenario_step, &PlannerService::on_step);
        in(topics::ego_state, &PlannerService::on_ego);
        in(topics::candidate_trajectories, &PlannerService::on_candidates);
        in(topics::risk_assessment, &PlannerService::on_risk);
      });
}
