#pragma once
// The whole main() of a stage service (perception_fusion, belief, planner), so the three share
// one start-up, run-configuration and shutdown sequence:
//   1. block SIGINT/SIGTERM (before DDS starts threads), parse --config/--transport/--domain/
//      --log-level/--run-id, load and validate the config (exit kExitConfig with every error);
//   2. logging, the DDS connection, the heartbeat, the output publisher (exit kExitTransport);
//   3. the service object, constructed as Service(config, health, publisher, gate);
//   4. one subscriber per input. The handlers never run concurrently (one lock, the core stays
//      single-threaded) and no exception reaches a DDS thread (the transport catches and counts
//      it). Where they run is the StageSpec's `dispatch`: `queued` (the DDS callback only
//      enqueues, the main thread runs the handler, Autoware style) or `direct` (the DDS callback
//      runs the handler itself: no thread hand-off per sample; for handlers that take
//      microseconds, see StageDispatch);
//   5. runs: a RunSpec (admitted by the RunGate) is decoded with the service's solver settings
//      and handed to Service::configure; RunControl "stop" calls Service::unload; "shutdown" and
//      SIGINT/SIGTERM stop the subscribers, publish a final "stopped" heartbeat, exit kExitOk.
//
// A Service provides:
//   planner::PlannerConfig solver_settings() const;   // planner settings under the run's problem
//   Status configure(const scenario::RunSpec& spec);  // set up run spec.run_id (errors: reported)
//   void unload();                                    // drop the run
//   void (Service::*)(const T&) handlers, registered by the `wire` callback;
//   optionally void set_shard(const Shard&): the stage can be sharded (--shard K/N, shard.hpp;
//   the shard goes out in every heartbeat):
//   return run_stage_service<BeliefService>(argc, argv, spec, load_config, topics::risk_assessment,
//       [](auto& in) { in(topics::opinion, &BeliefService::on_opinion); });

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <functional>
#include <optional>
#include <vector>
#include <type_traits>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/run_gate.hpp"
#include "bftsmpc/service/run_publisher.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/shard.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

/// Where a stage service's handlers run (see the header comment, step 4).
enum class StageDispatch {
  /// The DDS callback enqueues the sample; the main thread runs the handler. Costs one thread
  /// hand-off (a wake-up of the main thread) per sample; the DDS thread is never blocked.
  queued,
  /// The DDS callback runs the handler on the middleware's thread, under the service's lock. No
  /// hand-off: on the lockstep pipeline this took ~0.1 ms off every step per service (fusion,
  /// belief: docs/BENCHMARKS.md, "DDS overhead per step"). The handler blocks that DDS thread
  /// while it runs, so use it only for handlers that take microseconds (not a solve).
  direct,
};

struct StageSpec {
  /// Executable name, for messages: "bftsmpc-belief".
  const char* executable;
  /// Service name on the heartbeat topic, in logs and as the DDS participant name: "belief".
  const char* service_name;
  /// One line for --help.
  const char* description;
  StageDispatch dispatch = StageDispatch::queued;
};

/// Unregisters the output instances of the runs since the last call (run_publisher.hpp), for a
/// Service::unload(); counted in "instances_retired", a refusal reported.
template <typename T>
void retire_outputs(RunPublisher<T>& pub, HealthReporter& health) {
  auto n = pub.retire();
  if (!n) return health.report_error("retiring the run's output instances: " + n.error().message);
  health.add_counter("instances_retired", static_cast<int64_t>(n.value()));
}

/// Reports that run `run_id` could not be set up and sets the service state to "failed".
inline void fail_run(HealthReporter& health, uint32_t run_id, const std::string& message) {
  health.report_error("run " + std::to_string(run_id) + ": " + message);
  health.set_state("failed");
}

/// Starts or stops the runs of a stage service (RunSpec / RunControl through the RunGate).
template <typename Service>
class StageRuns {
 public:
  StageRuns(Service& svc, RunGate& gate, HealthReporter& health, ShutdownWatcher& shutdown)
      : svc_(svc), gate_(gate), health_(health), shutdown_(shutdown) {}

  void on_spec(const msg::RunSpec& m) {
    if (auto admitted = gate_.on_spec(m)) start(*admitted);
  }

  void on_control(const msg::RunControl& rc) {
    switch (gate_.on_control(rc)) {
      case RunGate::Action::shutdown:
        spdlog::info("shutdown requested by run_control (run {})", rc.run_id);
        shutdown_.request();
        return;
      case RunGate::Action::stop:
        spdlog::info("run {} stopped", rc.run_id);
        svc_.unload();
        health_.set_state("idle");
        if (auto next = gate_.take_pending()) start(*next);
        return;
      case RunGate::Action::none: return;
    }
  }

 private:
  void start(const msg::RunSpec& m) {
    auto spec = decode_run_spec(m, svc_.solver_settings());
    if (!spec) {
      gate_.failed(m.run_id);
      return fail_run(health_, m.run_id, spec.error().message);
    }
    if (auto st = svc_.configure(spec.value()); !st) {
      gate_.failed(m.run_id);
      svc_.unload();
      return fail_run(health_, m.run_id, st.error().message);
    }
    gate_.started(m.run_id);
    spdlog::info("run {}: scenario '{}', method {}, {} mode, {} TPs, {} sources", m.run_id, m.scenario, m.method, m.mode,
                 m.tps.size(), m.sources.size());
    health_.set_state("ready");
    // The samples of this run that came before its spec (RunGate::hold_if_early), now in order.
    for (auto& handle : gate_.take_held(m.run_id)) handle();
  }

  Service& svc_;
  RunGate& gate_;
  HealthReporter& health_;
  ShutdownWatcher& shutdown_;
};

/// Registers the inputs of a stage service; handed to the `wire` callback of run_stage_service.
template <typename Service>
class StageInputs {
 public:
  StageInputs(transport::Participant& part, EventQueue& queue, std::mutex& core_mutex, StageDispatch dispatch,
              Service& svc, RunGate& gate)
      : part_(part), queue_(queue), core_mutex_(core_mutex), dispatch_(dispatch), svc_(svc), gate_(gate) {}

  /// Subscribes to `topic`; every sample is handed to (svc.*handler)(sample), on the main thread
  /// or the DDS thread (StageDispatch), under the service's lock. A failure is remembered and
  /// reported by error().
  template <typename T>
  void operator()(const transport::Topic<T>& topic, void (Service::*handler)(const T&)) {
    Service* svc = &svc_;
    subscribe<T>(topic, [svc, handler](const T& m) { (svc->*handler)(m); });
  }

  /// As above, with any handler.
  template <typename T>
  void subscribe(const transport::Topic<T>& topic, std::function<void(const T&)> handler) {
    if constexpr (!std::is_same_v<T, msg::RunSpec> && !std::is_same_v<T, msg::RunControl>) {
      // A sample that comes before its run's spec is held until the run starts (RunGate).
      RunGate* gate = &gate_;
      handler = [gate, handler](const T& m) {
        // (is_early first: the closure copies the sample, which only a held one needs)
        if (gate->is_early(m.run_id)) {
          gate->hold_if_early(m.run_id, [handler, m] { handler(m); });
          return;
        }
        handler(m);
      };
    }
    EventQueue* queue = &queue_;
    std::mutex* core = &core_mutex_;
    typename transport::Subscriber<T>::Callback cb;
    if (dispatch_ == StageDispatch::direct) {
      // Every topic, control topics included, so samples are handled in arrival order.
      cb = [core, handler](const T& m, const transport::SampleInfo&) {
        std::lock_guard<std::mutex> lk(*core);
        handler(m);
      };
    } else {
      cb = [queue, core, handler](const T& m, const transport::SampleInfo&) {
        queue->push([core, handler, m] {
          std::lock_guard<std::mutex> lk(*core);
          handler(m);
        });
      };
    }
    auto sub = part_.create_subscriber(topic, std::move(cb));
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
  std::mutex& core_mutex_;  ///< held while a handler runs: the core is single-threaded
  StageDispatch dispatch_;
  Service& svc_;
  RunGate& gate_;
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
  std::vector<uint32_t> serve_runs;
  app.add_option("--run-id", serve_runs,
                 "serve only these run ids (repeatable; default: any run, one at a time)")
      ->check(CLI::Range(1u, 0xffffffffu));
  constexpr bool kShardable = requires(Service& s, const Shard& k) { s.set_shard(k); };
  std::string shard_text = "1/1";
  if constexpr (kShardable)
    app.add_option("--shard", shard_text, "K/N: serve only the TPs of shard K of N (tp_id mod N = K - 1)")
        ->capture_default_str();
  // A service that plans one EV of several (the planner): --ev ID (docs/services.md).
  constexpr bool kPerEv = requires(Service& s, const std::string& ev) {
    s.set_ev(ev);
    Service::check_ev(ev);
  };
  std::optional<std::string> ev_arg;
  if constexpr (kPerEv)
    app.add_option("--ev", ev_arg, "the EV to plan (an id of the run's EVs; default: the config's, else ev0)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitConfig;  // --help: 0; every bad command line: 2
  }
  if constexpr (kPerEv) {
    if (ev_arg)
      if (auto st = Service::check_ev(*ev_arg); !st) {
        std::fprintf(stderr, "%s: --ev: %s\n", spec.executable, st.error().message.c_str());
        return kExitConfig;
      }
  }
  auto shard = parse_shard(shard_text);
  if (!shard) {
    std::fprintf(stderr, "%s: %s\n", spec.executable, shard.error().message.c_str());
    return kExitConfig;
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
  RunGate gate(*health.value(), serve_runs);
  Service svc(cfg.value(), *health.value(), std::move(pub.value()), gate);
  if constexpr (kPerEv) {
    if (ev_arg) svc.set_ev(*ev_arg);
  }
  if constexpr (kShardable) {
    svc.set_shard(shard.value());
    health.value()->set_counter(kShardIndexCounter, shard->index);
    health.value()->set_counter(kShardCountCounter, shard->count);
  }
  StageRuns<Service> runs(svc, gate, *health.value(), shutdown);
  EventQueue queue;
  const auto signal_scope = shutdown.on_signal([&](int sig) {
    spdlog::info("signal {}: shutting down", sig);
    queue.wake();
  });
  // Before the subscribers: with direct dispatch a latched run spec can start the run (state
  // "ready") inside the first create_subscriber call.
  spdlog::info("up on {} domain {}{}; waiting for a run_spec", transport::to_string(conn->backend), conn->domain_id,
               shard->count > 1 ? ", shard " + to_string(shard.value()) : std::string());
  health.value()->set_state("idle");
  std::mutex core_mutex;
  StageInputs<Service> inputs(part, queue, core_mutex, spec.dispatch, svc, gate);
  inputs.subscribe(topics::run_spec, std::function<void(const msg::RunSpec&)>(
                                         [&runs](const msg::RunSpec& m) { runs.on_spec(m); }));
  inputs.subscribe(topics::run_control, std::function<void(const msg::RunControl&)>(
                                            [&runs](const msg::RunControl& m) { runs.on_control(m); }));
  wire(inputs);
  if (!inputs.error().empty()) {
    spdlog::error("{}", inputs.error());
    return kExitTransport;
  }
  if constexpr (requires(Service& s) { s.poll(); }) {
    // A service with deadlines of its own (the planner's input timeout): poll() every 10 ms
    // under the service's lock, between the queued handlers.
    while (!shutdown.requested()) {
      if (spec.dispatch == StageDispatch::direct)
        (void)shutdown.wait_for(std::chrono::milliseconds(10));
      else
        queue.run_pending(std::chrono::milliseconds(10));
      std::lock_guard<std::mutex> lk(core_mutex);
      svc.poll();
    }
  } else if (spec.dispatch == StageDispatch::direct) {
    while (!shutdown.wait_for(std::chrono::milliseconds(200))) {
    }
  } else {
    while (!shutdown.requested()) queue.run_pending(std::chrono::milliseconds(200));
  }
  health.value()->set_state("stopping");
  inputs.close();
  health.value()->stop("stopped");
  spdlog::info("stopped");
  return kExitOk;
}

}  // namespace bftsmpc::service
