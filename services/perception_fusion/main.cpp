// bftsmpc-fusion: the perception_fusion service. Per-source evidence of step k
// (bftsmpc/evidence) -> one fused opinion per TP (bftsmpc/opinion), with scenario::FusionStage,
// the same call the in-process pipeline makes (docs/maths.md §2). The run — TPs, sources and
// their models — comes from bftsmpc/run_spec; the service opens no scenario file. Inputs,
// outputs, QoS and failure modes: docs/services.md.
//
//   bftsmpc-fusion --config deploy/config/fusion.yaml [--transport T] [--domain N] [--log-level L]
//                  [--run-id ID]... [--shard K/N]
//
// With --shard K/N the process serves only the TPs of shard K (docs/services.md, "Shards"):
// it waits for, fuses and publishes those TPs' evidence and opinions only; the other shards'
// evidence is counted (evidence_other_shards) and dropped.

#include <spdlog/spdlog.h>

#include <algorithm>

#include <map>

#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/config.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/shard.hpp"
#include "bftsmpc/service/stage_main.hpp"
#include "bftsmpc/service/step_assembler.hpp"

using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {

struct FusionConfig {
  CommonConfig service;
  int max_pending_steps = 16;
};

Result<FusionConfig> load_config(const std::string& path) {
  auto doc = load_yaml_file(path);
  if (!doc) return make_error(doc.error().message);
  ConfigReader r(path, doc.value());
  FusionConfig c;
  c.service = read_common_config(r);
  r.push("fusion");
  c.max_pending_steps = static_cast<int>(r.integer("max_pending_steps", 1, 1000));
  r.pop();
  if (auto st = r.finish(); !st) return make_error(st.error().message);
  return c;
}

/// What step k needs: its tick and one sample per (source, TP) pair of the run.
struct FusionStep {
  bool tick = false;
  std::map<std::pair<std::size_t, std::size_t>, scenario::EvidenceSample> evidence;
};

class FusionService {
 public:
  FusionService(const FusionConfig& cfg, HealthReporter& health,
                std::unique_ptr<transport::Publisher<msg::Opinion>> pub, RunGate& gate)
      : cfg_(cfg), health_(health), pub_(std::move(pub)), gate_(gate) {}

  planner::PlannerConfig solver_settings() const { return {}; }
  void set_shard(const Shard& shard) { shard_ = shard; }

  Status configure(const scenario::RunSpec& spec) {
    std::vector<bool> served(spec.tps.size());
    for (std::size_t t = 0; t < served.size(); ++t) served[t] = serves(shard_, static_cast<int>(t));
    auto stage = scenario::FusionStage::create(spec, served);
    if (!stage) return make_error(stage.error().message);
    spec_ = spec;
    stage_ = std::make_unique<scenario::FusionStage>(std::move(stage.value()));
    // One sample per (source, TP) pair; validate(spec) rules out a TP listed twice by a source,
    // and decode_evidence only admits pairs of the spec, so a step is complete at n samples.
    std::size_t n = 0;
    for (const auto& src : spec.sources)
      for (std::size_t t : src.tps) n += served[t] ? 1 : 0;
    steps_ = std::make_unique<StepAssembler<FusionStep>>(
        ServeRule::oldest_first, static_cast<std::size_t>(cfg_.max_pending_steps),
        [n](const FusionStep& p) { return p.tick && p.evidence.size() == n; });
    health_.set_counter("steps_fused", 0);
    newest_evidence_step_ = -1;
    spdlog::info("run {}: {} evidence streams per step, {} of {} TPs (shard {})", spec.run_id, n,
                 stage_->served_tps().size(), spec.tps.size(), to_string(shard_));
    return Ok{};
  }

  void unload() {
    stage_.reset();
    steps_.reset();
    newest_tick_ = -1;
    retire_outputs(pub_, health_);
  }

  void on_step(const msg::ScenarioStep& s) {
    if (!gate_.admits(s.run_id)) return;
    if (s.step < 0 || s.step >= spec_.total_steps) {
      health_.add_counter("malformed_samples");
      health_.report_error("scenario_step step " + std::to_string(s.step) + " outside the run's steps 0.." +
                               std::to_string(spec_.total_steps - 1),
                           s.step);
      return;
    }
    newest_tick_ = std::max(newest_tick_, s.step);
    if (auto* p = slot(s.step)) p->tick = true;
    drop_unfillable();
    try_fuse();
  }

  void on_evidence(const msg::Evidence& e) {
    health_.add_counter("evidence_in");
    if (!gate_.admits(e.run_id)) return;
    // Another shard's TP: dropped undecoded (a negative id goes on to be reported as malformed).
    if (e.tp_id >= 0 && !serves(shard_, e.tp_id)) return health_.add_counter("evidence_other_shards");
    auto d = decode_evidence(e, spec_);
    if (!d) {
      health_.add_counter("malformed_samples");
      health_.report_error(d.error().message, e.step);
      return;
    }
    if (from_the_future(e.step)) {
      health_.add_counter("future_samples");
      health_.report_error("evidence step " + std::to_string(e.step) + " tp_id " + std::to_string(e.tp_id) +
                               " source_id " + std::to_string(e.source_id) + " is more than max_pending_steps=" +
                               std::to_string(cfg_.max_pending_steps) + " steps ahead of the newest scenario step " +
                               std::to_string(newest_tick_) + ": ignored",
                           e.step);
      return;
    }
    if (auto* p = slot(e.step)) {
      p->evidence[{d->source, d->tp}] = std::move(d.value());
      newest_evidence_step_ = std::max(newest_evidence_step_, e.step);
    }
    drop_unfillable();
    try_fuse();
  }

 private:
  /// A tick older than step k that has no evidence at all once evidence of step k has arrived can
  /// never be fused: the player writes a step's evidence before the next step's on the same
  /// writers, so it either arrived first or was replaced (keyed_latest) before this service joined
  /// — a service restarted mid-run. Such steps are dropped so that the oldest-first order does not
  /// stall on them.
  void drop_unfillable() {
    const int64_t step = newest_evidence_step_;
    if (step < 0) return;
    const auto dropped = steps_->drop_pending_before(step, [](const FusionStep& p) { return p.evidence.empty(); });
    if (dropped.empty()) return;
    health_.set_counter("steps_dropped_on_rejoin", steps_->counts().dropped_on_rejoin);
    spdlog::warn("steps {}..{}: ticks without evidence (joined mid-run); continuing at step {}", dropped.front(),
                 dropped.back(), step);
  }

  /// True if a tick was seen and `step` is more than max_pending_steps beyond it. The player
  /// writes step k's evidence just before step k's tick, so such a sample is not the player's: it
  /// could only hold a pending slot (and, max_pending_steps of them, push the real steps out of
  /// the assembler). The window is that wide, not one or two steps, because a tick can arrive late
  /// (a lost tick is repaired by the reliable protocol after its heartbeat period) while the
  /// evidence of the next steps is already there. Before the first tick every step of the run is
  /// admitted (a service started mid-run).
  bool from_the_future(int64_t step) const {
    return newest_tick_ >= 0 && step > newest_tick_ + cfg_.max_pending_steps;
  }

  FusionStep* slot(int64_t step) {
    FusionStep* p = steps_->slot(step);
    for (int64_t k : steps_->take_overflowed())
      health_.report_error("dropping incomplete step " + std::to_string(k) + " (more than max_pending_steps=" +
                               std::to_string(cfg_.max_pending_steps) + " pending)",
                           k);
    health_.set_counter("stale_samples", steps_->counts().stale);
    return p;
  }

  void try_fuse() {
    while (auto next = steps_->next()) {
      const int64_t k = next->first;
      std::vector<scenario::EvidenceSample> ev;
      for (auto& [key, d] : next->second.evidence) ev.push_back(std::move(d));
      auto fused = stage_->fuse(std::move(ev));
      if (!fused) {
        health_.report_error("step " + std::to_string(k) + ": " + fused.error().message, k);
        continue;
      }
      const auto& tps = stage_->served_tps();
      for (std::size_t i = 0; i < fused->size(); ++i) {
        msg::Opinion o = encode_opinion((*fused)[i], spec_.run_id, k, static_cast<int>(tps[i]));
        o.source_timestamp_ns = wall_now_ns();
        if (auto st = pub_.write(o); !st) health_.report_error("opinion write: " + st.error().message, k);
      }
      health_.add_counter("steps_fused");
      health_.set_state("running", k);
    }
  }

  const FusionConfig& cfg_;
  HealthReporter& health_;
  RunPublisher<msg::Opinion> pub_;
  RunGate& gate_;
  Shard shard_;
  scenario::RunSpec spec_;
  std::unique_ptr<scenario::FusionStage> stage_;
  std::unique_ptr<StepAssembler<FusionStep>> steps_;
  int64_t newest_evidence_step_ = -1;  ///< the newest step with evidence of this run
  int64_t newest_tick_ = -1;  ///< the newest scenario step (tick) of the run, -1 before the first
};

}  // namespace

int main(int argc, char** argv) {
  return run_stage_service<FusionService>(
      argc, argv,
      StageSpec{"bftsmpc-fusion", "perception_fusion",
                "per-source evidence -> fused opinion per TP (DDS service)",
                // Fusing a step takes microseconds: no hand-off to the main thread per sample.
                StageDispatch::direct},
      load_config, topics::opinion, [](auto& in) {
        in(topics::scenario_step, &FusionService::on_step);
        in(topics::evidence, &FusionService::on_evidence);
      });
}
