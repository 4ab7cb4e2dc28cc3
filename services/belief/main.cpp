// bftsmpc-belief: the belief service. Fused opinion per TP (bftsmpc/opinion) -> per-candidate
// risk parameters (bftsmpc/risk_assessment) by the run's method (belief::compute_risk, MATH.md §5).
// Inputs, outputs, QoS and failure modes: docs/services.md.
//
//   bftsmpc-belief --config deploy/config/belief.yaml [--transport T] [--domain N] [--log-level L]

#include <spdlog/spdlog.h>

#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/stage_main.hpp"

using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {

struct BeliefConfig {
  CommonConfig service;
  /// "from_run" (the method of the run_control start) or a method name that overrides it.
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
                std::unique_ptr<transport::Publisher<msg::RiskAssessment>> pub, ShutdownWatcher& shutdown)
      : cfg_(cfg), health_(health), pub_(std::move(pub)), shutdown_(shutdown) {}

  void on_run_control(const msg::RunControl& rc) {
    auto sc = begin_run(rc, active_, run_id_, health_, shutdown_, [this] { active_ = false; });
    if (!sc) return;
    const std::string name = cfg_.method == "from_run" ? rc.method : cfg_.method;
    auto m = belief::parse_risk_method(name);
    if (!m) return fail_run(health_, rc.run_id, m.error().message);
    params_ = scenario::risk_params(*sc);
    if (auto st = params_.validate(); !st) return fail_run(health_, rc.run_id, st.error().message);
    method_ = m.value();
    candidates_.clear();
    for (const auto& tp : sc->tps) candidates_.push_back(static_cast<int>(tp.candidates.size()));
    run_id_ = rc.run_id;
    active_ = true;
    health_.set_counter("run_id", rc.run_id);
    spdlog::info("run {}: method {}, scenario '{}'", rc.run_id, belief::to_string(method_), sc->name);
    health_.set_state("ready");
  }

  void on_opinion(const msg::Opinion& o) {
    health_.add_counter("opinions_in");
    if (!active_) {
      health_.add_counter("ignored_samples");
      return;
    }
    if (o.tp_id < 0 || static_cast<std::size_t>(o.tp_id) >= candidates_.size() ||
        static_cast<int>(o.frame_size) != candidates_[o.tp_id]) {
      health_.add_counter("malformed_samples");
      health_.report_error("opinion step " + std::to_string(o.step) + " tp_id " + std::to_string(o.tp_id) +
                               ": unknown TP or frame_size " + std::to_string(o.frame_size) +
                               " differs from the scenario's candidate count",
                           o.step);
      return;
    }
    auto op = decode_opinion(o);
    if (!op) {
      health_.add_counter("malformed_samples");
      health_.report_error(op.error().message, o.step);
      return;
    }
    auto risk = belief::compute_risk(op.value(), method_, params_);
    if (!risk) {
      health_.add_counter("malformed_samples");
      health_.report_error("opinion step " + std::to_string(o.step) + " tp_id " + std::to_string(o.tp_id) +
                               ": " + risk.error().message,
                           o.step);
      return;
    }
    msg::RiskAssessment r = encode_risk(risk.value(), method_, o.step, o.tp_id);
    r.source_timestamp_ns = wall_now_ns();
    if (auto st = pub_->write(r); !st) health_.report_error("risk write: " + st.error().message, o.step);
    health_.add_counter("risk_out");
    health_.set_state("running", o.step);
  }

 private:
  const BeliefConfig& cfg_;
  HealthReporter& health_;
  std::unique_ptr<transport::Publisher<msg::RiskAssessment>> pub_;
  ShutdownWatcher& shutdown_;
  bool active_ = false;
  uint32_t run_id_ = 0;
  belief::RiskMethod method_ = belief::RiskMethod::inverse_plausibility;
  belief::RiskParams params_;
  std::vector<int> candidates_;
};

}  // namespace

int main(int argc, char** argv) {
  return run_stage_service<BeliefService>(
      argc, argv,
      StageSpec{"bftsmpc-belief", "belief",
                "fused opinion -> per-candidate risk parameters by method (DDS service)"},
      load_config, topics::risk_assessment, [](auto& in) {
        in(topics::run_control, &BeliefService::on_run_control);
        in(topics::opinion, &BeliefService::on_opinion);
      });
}
