// bftsmpc-planner: the SMPC planner service. For step k it waits for the tick
// (bftsmpc/scenario_step), the EV state (bftsmpc/ego_state), the candidates of every TP
// (bftsmpc/candidate_trajectories) and their risk parameters (bftsmpc/risk_assessment), plans with
// scenario::PlanningStage (libs/planner, Ipopt) and publishes bftsmpc/control_command.
// Inputs, outputs, QoS and failure modes: docs/services.md.
//
//   bftsmpc-planner --config deploy/config/planner.yaml [--transport T] [--domain N] [--log-level L]

#include <spdlog/spdlog.h>

#include <map>

#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/stage_main.hpp"

using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {

struct PlannerServiceConfig {
  CommonConfig service;
  /// "scenario" (the scenario file's planner.size_law) | confidence_region | linearized_gaussian.
  std::string size_law = "scenario";
  /// A solve longer than this is counted (deadline_misses) and reported; the command is still sent.
  double deadline_s = 0.2;
  int max_pending_steps = 16;
};

Result<PlannerServiceConfig> load_config(const std::string& path) {
  auto doc = load_yaml_file(path);
  if (!doc) return make_error(doc.error().message);
  ConfigReader r(path, doc.value());
  PlannerServiceConfig c;
  c.service = read_common_config(r);
  r.push("planner");
  c.size_law = r.string("size_law", {"scenario", "confidence_region", "linearized_gaussian"});
  c.deadline_s = r.number("deadline_s", 0.001, 60.0);
  c.max_pending_steps = static_cast<int>(r.integer("max_pending_steps", 1, 1000));
  r.pop();
  if (auto st = r.finish(); !st) return make_error(st.error().message);
  return c;
}

struct PendingStep {
  std::optional<msg::ScenarioStep> tick;
  std::optional<std::pair<scenario::EgoState, msg::EgoState>> ego;
  std::map<int, scenario::TpObservation> candidates;
  std::map<int, std::vector<belief::CandidateRisk>> risk;
};

class PlannerService {
 public:
  PlannerService(const PlannerServiceConfig& cfg, HealthReporter& health,
                 std::unique_ptr<transport::Publisher<msg::ControlCommand>> pub, ShutdownWatcher& shutdown)
      : cfg_(cfg), health_(health), pub_(std::move(pub)), shutdown_(shutdown) {}

  void on_run_control(const msg::RunControl& rc) {
    auto sc = begin_run(rc, stage_ != nullptr, run_id_, health_, shutdown_, [this] { stage_.reset(); });
    if (!sc) return;
    scenario_ = std::make_unique<scenario::Scenario>(std::move(*sc));
    scenario::SizeLaw law = scenario_->planner.size_law;
    if (cfg_.size_law != "scenario") law = scenario::parse_size_law(cfg_.size_law).value();
    auto stage = scenario::PlanningStage::create(*scenario_, law);
    if (!stage) return fail_run(health_, rc.run_id, stage.error().message);
    stage_ = std::make_unique<scenario::PlanningStage>(std::move(stage.value()));
    run_id_ = rc.run_id;
    pending_.clear();
    last_done_ = -1;
    health_.set_counter("run_id", rc.run_id);
    spdlog::info("run {}: scenario '{}', size law {}, linear solver {}, deadline {} s", rc.run_id, scenario_->name,
                 scenario::to_string(law), planner::to_string(stage_->linear_solver()), cfg_.deadline_s);
    health_.set_state("ready");
  }

  void on_step(const msg::ScenarioStep& s) {
    if (!stage_ || s.run_id != run_id_) {
      health_.add_counter("ignored_samples");
      return;
    }
    for (int32_t t : s.tp_ids)
      if (t < 0 || static_cast<std::size_t>(t) >= scenario_->tps.size()) {
        health_.add_counter("malformed_samples");
        health_.report_error(
            "scenario_step " + std::to_string(s.step) + ": unknown tp_id " + std::to_string(t), s.step);
        return;
      }
    if (auto* p = slot(s.step)) p->tick = s;
    try_plan();
  }

  void on_ego(const msg::EgoState& e) {
    if (!stage_) return;
    auto d = decode_ego(e);
    if (!d) return malformed(d.error().message, e.step);
    if (auto* p = slot(e.step)) p->ego = std::make_pair(d.value(), e);
    try_plan();
  }

  void on_candidates(const msg::CandidateTrajectories& c) {
    if (!stage_) return;
    auto d = decode_candidates(c, *scenario_);
    if (!d) return malformed(d.error().message, c.step);
    if (auto* p = slot(c.step)) p->candidates[c.tp_id] = std::move(d.value());
    try_plan();
  }

  void on_risk(const msg::RiskAssessment& r) {
    if (!stage_) return;
    if (r.tp_id < 0 || static_cast<std::size_t>(r.tp_id) >= scenario_->tps.size())
      return malformed(
          "risk_assessment step " + std::to_string(r.step) + ": unknown tp_id " + std::to_string(r.tp_id),
          r.step);
    auto d = decode_risk(r, static_cast<int>(scenario_->tps[r.tp_id].candidates.size()));
    if (!d) return malformed(d.error().message, r.step);
    if (auto* p = slot(r.step)) p->risk[r.tp_id] = std::move(d.value());
    try_plan();
  }

 private:
  void malformed(const std::string& what, int64_t step) {
    health_.add_counter("malformed_samples");
    health_.report_error(what, step);
  }

  PendingStep* slot(int64_t step) {
    if (step <= last_done_) {
      health_.add_counter("stale_samples");
      return nullptr;
    }
    pending_[step];
    while (static_cast<int>(pending_.size()) > cfg_.max_pending_steps) pending_.erase(pending_.begin());
    auto it = pending_.find(step);
    return it == pending_.end() ? nullptr : &it->second;
  }

  static bool complete(const PendingStep& p) {
    if (!p.tick || !p.ego) return false;
    for (int32_t t : p.tick->tp_ids)
      if (!p.candidates.count(t) || !p.risk.count(t)) return false;
    return true;
  }

  void try_plan() {
    // The newest complete step wins (real-time mode); in lockstep there is never more than one.
    auto newest = pending_.end();
    for (auto it = pending_.begin(); it != pending_.end(); ++it)
      if (complete(it->second)) newest = it;
    if (newest == pending_.end()) return;
    const int64_t k = newest->first;
    PendingStep p = std::move(newest->second);
    int skipped = 0;
    for (auto it = pending_.begin(); it != newest; ++it)
      if (complete(it->second)) ++skipped;
    if (skipped) health_.add_counter("skipped_steps", skipped);
    pending_.erase(pending_.begin(), std::next(newest));
    last_done_ = k;

    scenario::Observation obs;
    obs.step = static_cast<int>(k);
    obs.time_s = p.tick->time_s;
    obs.ego = p.ego->first;
    obs.last_applied = {p.ego->second.ax_mps2, p.ego->second.ay_mps2};  // finite: checked by decode_ego
    std::vector<std::vector<belief::CandidateRisk>> risk;
    for (int32_t t : p.tick->tp_ids) {
      obs.tps.push_back(p.candidates.at(t));
      risk.push_back(p.risk.at(t));
    }
    planner::PlanResult pr = stage_->plan(obs, risk);
    msg::ControlCommand c = encode_command(pr, k, p.ego->second.step, p.ego->second.source_timestamp_ns,
                                           scenario_->simulation.step_s);
    c.source_timestamp_ns = wall_now_ns();
    if (auto st = pub_->write(c); !st) health_.report_error("command write: " + st.error().message, k);
    health_.add_counter("commands_out");
    if (pr.status != planner::PlanStatus::optimal)
      health_.add_counter(std::string("status_") + planner::to_string(pr.status));
    if (pr.solve_ms > cfg_.deadline_s * 1e3) {
      health_.add_counter("deadline_misses");
      spdlog::warn("step {}: solve took {:.1f} ms > deadline {:.1f} ms", k, pr.solve_ms,
                   cfg_.deadline_s * 1e3);
    }
    spdlog::debug("step {}: {} in {:.2f} ms, u = ({:.3f}, {:.3f})", k, planner::to_string(pr.status),
                  pr.solve_ms, pr.u0(0), pr.u0(1));
    health_.set_state("running", k);
  }

  const PlannerServiceConfig& cfg_;
  HealthReporter& health_;
  std::unique_ptr<transport::Publisher<msg::ControlCommand>> pub_;
  ShutdownWatcher& shutdown_;
  std::unique_ptr<scenario::Scenario> scenario_;
  std::unique_ptr<scenario::PlanningStage> stage_;
  uint32_t run_id_ = 0;
  std::map<int64_t, PendingStep> pending_;
  int64_t last_done_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  return run_stage_service<PlannerService>(
      argc, argv, StageSpec{"bftsmpc-planner", "planner", "SMPC planner on Ipopt (DDS service)"}, load_config,
      topics::control_command, [](auto& in) {
        in(topics::run_control, &PlannerService::on_run_control);
        in(topics::scenario_step, &PlannerService::on_step);
        in(topics::ego_state, &PlannerService::on_ego);
        in(topics::candidate_trajectories, &PlannerService::on_candidates);
        in(topics::risk_assessment, &PlannerService::on_risk);
      });
}
