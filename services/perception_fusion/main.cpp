// bftsmpc-fusion: the perception_fusion service. Per-source evidence of step k
// (bftsmpc/evidence) -> one fused opinion per TP (bftsmpc/opinion), with the belief-function core
// (MATH.md §2). Inputs, outputs, QoS and failure modes: docs/services.md.
//
//   bftsmpc-fusion --config deploy/config/fusion.yaml [--transport T] [--domain N] [--log-level L]

#include <spdlog/spdlog.h>

#include <map>
#include <set>

#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/stage_main.hpp"
#include "fusion_core.hpp"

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

class FusionService {
 public:
  FusionService(const FusionConfig& cfg, HealthReporter& health,
                std::unique_ptr<transport::Publisher<msg::Opinion>> pub, ShutdownWatcher& shutdown)
      : cfg_(cfg), health_(health), pub_(std::move(pub)), shutdown_(shutdown) {}

  void on_run_control(const msg::RunControl& rc) {
    auto sc = begin_run(rc, run_ != nullptr, run_id_, health_, shutdown_, [this] { run_.reset(); });
    if (!sc) return;
    scenario_ = std::make_unique<scenario::Scenario>(std::move(*sc));
    auto core = fusion_service::FusionCore::create(*scenario_);
    if (!core) return fail_run(health_, rc.run_id, core.error().message);
    run_ = std::make_unique<fusion_service::FusionCore>(std::move(core.value()));
    run_id_ = rc.run_id;
    pending_.clear();
    announced_.clear();
    last_done_ = -1;
    health_.set_counter("run_id", rc.run_id);
    health_.set_counter("steps_fused", 0);
    spdlog::info("run {}: scenario '{}' ({}), {} evidence streams per step", rc.run_id, scenario_->name,
                 rc.scenario, run_->expected_pairs().size());
    health_.set_state("ready");
  }

  void on_step(const msg::ScenarioStep& s) {
    if (!run_ || s.run_id != run_id_) {
      health_.add_counter("ignored_samples");
      return;
    }
    announced_.insert(s.step);
    try_fuse();
  }

  void on_evidence(const msg::Evidence& e) {
    health_.add_counter("evidence_in");
    if (!run_) {
      health_.add_counter("ignored_samples");
      return;
    }
    auto d = decode_evidence(e, *scenario_);
    if (!d) {
      health_.add_counter("malformed_samples");
      health_.report_error(d.error().message, e.step);
      return;
    }
    if (e.step <= last_done_) {
      health_.add_counter("stale_samples");
      return;
    }
    pending_[e.step][{d->source, d->tp}] = std::move(d.value());
    while (static_cast<int>(pending_.size()) > cfg_.max_pending_steps) {
      health_.report_error("dropping incomplete step " + std::to_string(pending_.begin()->first) +
                               " (more than max_pending_steps=" + std::to_string(cfg_.max_pending_steps) +
                               " pending)",
                           pending_.begin()->first);
      pending_.erase(pending_.begin());
    }
    try_fuse();
  }

 private:
  void try_fuse() {
    while (!announced_.empty()) {
      const int64_t k = *announced_.begin();
      if (k <= last_done_) {
        announced_.erase(announced_.begin());
        continue;
      }
      auto it = pending_.find(k);
      if (it == pending_.end() || it->second.size() < run_->expected_pairs().size()) return;
      for (const auto& p : run_->expected_pairs())
        if (!it->second.count(p)) return;
      std::vector<DecodedEvidence> ev;
      for (auto& [key, d] : it->second) ev.push_back(std::move(d));
      pending_.erase(pending_.begin(), std::next(it));
      announced_.erase(announced_.begin());
      last_done_ = k;
      auto fused = run_->fuse(std::move(ev));
      if (!fused) {
        health_.report_error("step " + std::to_string(k) + ": " + fused.error().message, k);
        continue;
      }
      for (std::size_t t = 0; t < fused->size(); ++t) {
        const auto& f = (*fused)[t];
        msg::Opinion o = encode_opinion(f.opinion, k, static_cast<int>(t), f.conflict, f.num_sources);
        o.source_timestamp_ns = wall_now_ns();
        if (auto st = pub_->write(o); !st) health_.report_error("opinion write: " + st.error().message, k);
      }
      health_.add_counter("steps_fused");
      health_.set_state("running", k);
    }
  }

  const FusionConfig& cfg_;
  HealthReporter& health_;
  std::unique_ptr<transport::Publisher<msg::Opinion>> pub_;
  ShutdownWatcher& shutdown_;
  std::unique_ptr<scenario::Scenario> scenario_;
  std::unique_ptr<fusion_service::FusionCore> run_;
  uint32_t run_id_ = 0;
  std::map<int64_t, std::map<std::pair<std::size_t, std::size_t>, DecodedEvidence>> pending_;
  std::set<int64_t> announced_;
  int64_t last_done_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  return run_stage_service<FusionService>(
      argc, argv,
      StageSpec{"bftsmpc-fusion", "perception_fusion",
                "per-source evidence -> fused opinion per TP (DDS service)"},
      load_config, topics::opinion, [](auto& in) {
        in(topics::run_control, &FusionService::on_run_control);
        in(topics::scenario_step, &FusionService::on_step);
        in(topics::evidence, &FusionService::on_evidence);
      });
}
