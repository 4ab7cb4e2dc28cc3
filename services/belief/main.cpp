// bftsmpc-belief: the belief service. Fused opinion per TP (bftsmpc/opinion) -> per-candidate
// risk parameters (bftsmpc/risk_assessment) by the run's method (belief::compute_risk, docs/maths.md §5).
// The method, its parameters and the TPs come from bftsmpc/run_spec; the service opens no
// scenario file. Inputs, outputs, QoS and failure modes: docs/services.md.
//
//   bftsmpc-belief --config deploy/config/belief.yaml [--transport T] [--domain N] [--log-level L]
//                  [--run-id ID]... [--shard K/N]
//
// With --shard K/N the process assesses only the TPs of shard K (docs/services.md, "Shards"); the
// other shards' opinions are counted (opinions_other_shards) and dropped.

#include <spdlog/spdlog.h>

#include <vector>

#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/config.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/shard.hpp"
#include "bftsmpc/service/stage_main.hpp"

using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {

struct BeliefConfig {
  CommonConfig service;
  /// "from_run" (the method of the run spec) or a method name that overrides it.
  std::string method = "from_run";
};

Result<BeliefConfig> load_config(const std::string& path) {
  auto doc = load_yaml_file(path);
  if (!doc) return make_error(doc.error().message);
  ConfigReader r(path, doc.value());
  BeliefConfig c;
  c.service = read_common_config(r);
  r.push("belief");
  std::vector<std::string> methods{"from_run"};
  for (auto m : belief::all_risk_methods()) methods.emplace_back(belief::to_string(m));
  c.method = r.string("method", methods);
  r.pop();
  if (auto st = r.finish(); !st) return make_error(st.error().message);
  return c;
}

class BeliefService {
 public:
  BeliefService(const BeliefConfig& cfg, HealthReporter& health,
                std::unique_ptr<transport::Publisher<msg::RiskAssessment>> pub, RunGate& gate)
      : cfg_(cfg), health_(health), pub_(std::move(pub)), gate_(gate) {}

  planner::PlannerConfig solver_settings() const { return {}; }
  void set_shard(const Shard& shard) { shard_ = shard; }

  Status configure(const scenario::RunSpec& spec) {
    method_ = spec.method;
    if (cfg_.method != "from_run") {
      auto m = belief::parse_risk_method(cfg_.method);
      if (!m) return make_error(m.error().message);
      method_ = m.value();
    }
    spec_ = spec;
    newest_step_.assign(spec.tps.size(), -1);
    spdlog::info("run {}: method {}, shard {}", spec.run_id, belief::to_string(method_), to_string(shard_));
    return Ok{};
  }

  void unload() { retire_outputs(pub_, health_); }

  void on_opinion(const msg::Opinion& o) {
    health_.add_counter("opinions_in");
    if (!gate_.admits(o.run_id)) return;
    // Another shard's TP: dropped undecoded (a negative id goes on to be reported as malformed).
    if (o.tp_id >= 0 && !serves(shard_, o.tp_id)) return health_.add_counter("opinions_other_shards");
    auto op = decode_opinion(o, &spec_);
    if (!op) {
      health_.add_counter("malformed_samples");
      health_.report_error(op.error().message, o.step);
      return;
    }
    // Fusion publishes each TP's opinions in step order: an older step than the newest answered
    // for that TP is time going backwards (a replay or a foreign writer), counted, not answered.
    int64_t& newest = newest_step_[static_cast<std::size_t>(o.tp_id)];
    if (o.step < newest) {
      health_.add_counter("stale_samples");
      health_.report_error("opinion step " + std::to_string(o.step) + " tp_id " + std::to_string(o.tp_id) +
                               " is older than step " + std::to_string(newest) + " already answered: ignored",
                           o.step);
      return;
    }
    newest = o.step;
    auto risk = belief::compute_risk(op.value(), method_, spec_.risk);
    if (!risk) {
      health_.add_counter("malformed_samples");
      health_.report_error("opinion step " + std::to_string(o.step) + " tp_id " + std::to_string(o.tp_id) +
                               ": " + risk.error().message,
                           o.step);
      return;
    }
    msg::RiskAssessment r = encode_risk(risk.value(), method_, spec_.run_id, o.step, o.tp_id);
    r.source_timestamp_ns = wall_now_ns();
    if (auto st = pub_.write(r); !st) health_.report_error("risk write: " + st.error().message, o.step);
    health_.add_counter("risk_out");
    health_.set_state("running", o.step);
  }

 private:
  const BeliefConfig& cfg_;
  HealthReporter& health_;
  RunPublisher<msg::RiskAssessment> pub_;
  RunGate& gate_;
  Shard shard_;
  belief::RiskMethod method_ = belief::RiskMethod::inverse_plausibility;
  scenario::RunSpec spec_;
  std::vector<int64_t> newest_step_;  ///< per TP of the run: the newest step answered, -1 before the first
};

}  // namespace

int main(int argc, char** argv) {
  return run_stage_service<BeliefService>(
      argc, argv,
      StageSpec{"bftsmpc-belief", "belief",
                "fused opinion -> per-candidate risk parameters by method (DDS service)",
                // The risk mapping takes microseconds: no hand-off to the main thread per sample.
                StageDispatch::direct},
      load_config, topics::risk_assessment, [](auto& in) {
        in(topics::opinion, &BeliefService::on_opinion);
      });
}
