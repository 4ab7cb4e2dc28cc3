#pragma once
// The whole main() of a stage service (perception_fusion, belief, planner), so the three share
// one start-up and shutdown sequence:
//   1. block SIGINT/SIGTERM (before DDS starts threads), parse --config/--transport/--domain/
//      --log-level, load and validate the config (exit kExitConfig with every error);
//   2. logging, the DDS connection, the heartbeat, the output publisher (exit kExitTransport);
//   3. the service object, constructed as Service(config, health, publisher, shutdown);
//   4. one subscriber per input; every DDS callback only enqueues, the handler runs on the main
//      thread (so no exception can reach a DDS thread, and the core is single-threaded);
//   5. on a signal: stop the subscribers, publish a final "stopped" heartbeat, exit kExitOk.
//
// Usage:
//   return run_stage_service<BeliefService>(argc, argv, spec, load_config, topics::risk_assessment,
//       [](auto& in) { in(topics::run_control, &BeliefService::on_run_control);
//                      in(topics::opinion, &BeliefService::on_opinion); });

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <functional>
#include <optional>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

struct StageSpec {
  /// Executable name, for messages: "bftsmpc-belief".
  const char* executable;
  /// Service name on the heartbeat topic, in logs and as the DDS participant name: "belief".
  const char* service_name;
  /// One line for --help.
  const char* description;
};

/// Reports that run `run_id` could not be set up and sets the service state to "failed".
inline void fail_run(HealthReporter& health, uint32_t run_id, const std::string& message) {
  health.report_error("run " + std::to_string(run_id) + ": " + message);
  health.set_state("failed");
}

/// The part of on_run_control every stage service shares: "shutdown" requests the shutdown;
/// "stop" of the loaded run sets the state "ready"; an unknown command is reported on the
/// heartbeat; a "start" of the run already loaded (`loaded` and the same run id: transient-local
/// history re-delivers it) is ignored. A "start" of another run calls `unload` (the previous run
/// is dropped), then loads the run's scenario file: returns it for the caller to build its stage,
/// or reports the failure (fail_run) and returns nullopt. nullopt in every handled case.
inline std::optional<scenario::Scenario> begin_run(const msg::RunControl& rc, bool loaded, uint32_t loaded_run_id,
                                                   HealthReporter& health, ShutdownWatcher& shutdown,
                                                   const std::function<void()>& unload) {
  if (rc.command == "shutdown") {
    spdlog::info("shutdown requested by run_control (run {})", rc.run_id);
    shutdown.request();
    return std::nullopt;
  }
  if (rc.command == "stop") {
    if (loaded && rc.run_id == loaded_run_id) {
      spdlog::info("run {} stopped", rc.run_id);
      health.set_state("ready");
    }
    return std::nullopt;
  }
  if (rc.command != "start") {
    health.report_error("run_control: unknown command '" + rc.command + "'", rc.step);
    return std::nullopt;
  }
  if (loaded && rc.run_id == loaded_run_id) return std::nullopt;
  unload();
  auto sc = scenario::load_scenario(rc.scenario);
  if (!sc) {
    fail_run(health, rc.run_id, "cannot load scenario: " + sc.error().message);
    return std::nullopt;
  }
  return std::move(sc.value());
}

/// Registers the inputs of a stage service; handed to the `wire` callback of run_stage_service.
template <typename Service>
class StageInputs {
 public:
  StageInputs(transport::Participant& part, EventQueue& queue, Service& svc)
      : part_(part), queue_(queue), svc_(svc) {}

  /// Subscribes to `topic`; every sample is queued and handed to (svc.*handler)(sample) on the
  /// main thread. A failure is remembered and reported by error().
  template <typename T>
  void operator()(const transport::Topic<T>& topic, void (Service::*handler)(const T&)) {
    Service* svc = &svc_;
    EventQueue* queue = &queue_;
    auto sub =
        part_.create_subscriber(topic, [svc, queue, handler](const T& m, const transport::SampleInfo&) {
          queue->push([svc, handler, m] { (svc->*handler)(m); });
        });
    if (!sub) {
      if (error_.empty()) error_ = "subscriber of " + std::string(topic.name) + ": " + sub.error().message;
      return;
    }
    subscribers_.push_back(std::shared_ptr<void>(std::move(sub.value())));
  }

  const std::string& error() const { return error_; }
  /// Destroys every subscriber (waits for running callbacks; none is called afterwards).
  void close() { subscribers_.clear(); }

 private:
  transport::Participant& part_;
  EventQueue& queue_;
  Service& svc_;
  std::vector<std::shared_ptr<void>> subscribers_;
  std::string error_;
};

/// Runs a stage service to completion and returns its exit code (see the header comment).
/// `load(path)` -> Result<Config>, Config has a `service` member (CommonConfig); `wire(inputs)`
/// calls inputs(topic, &Service::handler) once per input topic.
template <typename Service, typename Load, typename Out, typename Wire>
int run_stage_service(int argc, char** argv, const StageSpec& spec, Load load,
                      const transport::Topic<Out>& output, Wire wire) {
  ShutdownWatcher shutdown;  // first: blocks SIGINT/SIGTERM before DDS starts its threads
  CLI::App app{std::string(spec.executable) + ": " + spec.description};
  ServiceArgs args;
  add_service_options(app, args);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  auto cfg = load(args.config_path);
  if (!cfg) {
    std::fprintf(stderr, "%s: invalid config:\n%s\n", spec.executable, cfg.error().message.c_str());
    return kExitConfig;
  }
  if (auto st = setup_logging(spec.service_name, args.log_level.value_or(cfg->service.log_level)); !st) {
    std::fprintf(stderr, "%s: %s\n", spec.executable, st.error().message.c_str());
    return kExitConfig;
  }
  auto conn = connect(cfg->service, args.transport, args.domain, spec.service_name);
  if (!conn) {
    spdlog::error("{}", conn.error().message);
    return kExitTransport;
  }
  auto& part = *conn->participant;
  auto health =
      HealthReporter::create(part, spec.service_name, std::string(transport::to_string(conn->backend)),
                             cfg->service.heartbeat_period_s);
  auto pub = part.create_publisher(output);
  if (!health || !pub) {
    spdlog::error("{}", !health ? health.error().message : pub.error().message);
    return kExitTransport;
  }
  Service svc(cfg.value(), *health.value(), std::move(pub.value()), shutdown);
  EventQueue queue;
  shutdown.on_signal([&](int sig) {
    spdlog::info("signal {}: shutting down", sig);
    queue.wake();
  });
  StageInputs<Service> inputs(part, queue, svc);
  wire(inputs);
  if (!inputs.error().empty()) {
    spdlog::error("{}", inputs.error());
    return kExitTransport;
  }
  spdlog::info("up on {} domain {}; waiting for run_control", transport::to_string(conn->backend),
               conn->domain_id);
  health.value()->set_state("idle");
  while (!shutdown.requested()) queue.run_pending(std::chrono::milliseconds(200));
  health.value()->set_state("stopping");
  inputs.close();
  health.value()->stop("stopped");
  spdlog::info("stopped");
  return kExitOk;
}

}  // namespace bftsmpc::service
