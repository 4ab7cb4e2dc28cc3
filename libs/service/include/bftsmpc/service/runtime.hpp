#pragma once
// Service plumbing shared by the four services and the launcher: SIGINT/SIGTERM handling,
// spdlog set-up, the run-time transport/domain choice, and the heartbeat/diagnostics publisher.
//
// Thread-safety: ShutdownWatcher and HealthReporter are thread-safe; setup_logging is called once
// at start-up from main.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/service/config.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

/// Blocks SIGINT and SIGTERM in the calling thread (and so in every thread created after it —
/// construct it first in main, before any DDS participant) and waits for them on a dedicated
/// thread. After a signal, requested() is true and every waiter wakes up. A second signal while
/// shutting down is ignored (the process exits through its normal path).
class ShutdownWatcher {
 public:
  ShutdownWatcher();
  ~ShutdownWatcher();
  ShutdownWatcher(const ShutdownWatcher&) = delete;
  ShutdownWatcher& operator=(const ShutdownWatcher&) = delete;

  bool requested() const { return requested_.load(); }
  /// The signal received (SIGINT / SIGTERM), 0 if none.
  int signal_number() const { return signal_.load(); }
  /// Requests shutdown from inside the process (e.g. a "shutdown" RunControl).
  void request();
  /// Waits until shutdown is requested or the timeout passes; true if requested.
  bool wait_for(std::chrono::milliseconds timeout);
  /// Clears the signal callback when it goes out of scope, after a call in progress has
  /// returned: declare it after everything the callback uses, so that it goes first (the watcher
  /// thread must not call into a destroyed object while main unwinds; TSan, 2026-12-17).
  class CallbackScope {
   public:
    explicit CallbackScope(ShutdownWatcher& w) : w_(&w) {}
    CallbackScope(CallbackScope&& o) noexcept : w_(o.w_) { o.w_ = nullptr; }
    CallbackScope(const CallbackScope&) = delete;
    CallbackScope& operator=(const CallbackScope&) = delete;
    CallbackScope& operator=(CallbackScope&&) = delete;
    ~CallbackScope() {
      if (w_) w_->set_callback({});
    }

   private:
    ShutdownWatcher* w_;
  };
  /// Called (on the watcher thread) when a signal arrives, after requested() became true, until
  /// the returned scope ends.
  [[nodiscard]] CallbackScope on_signal(std::function<void(int)> callback);

 private:
  std::atomic<bool> requested_{false};
  std::atomic<int> signal_{0};
  /// Replaces the callback; waits for a call in progress (callback_mutex_ is held during calls).
  void set_callback(std::function<void(int)> callback);

  std::mutex mutex_;
  std::condition_variable cv_;
  std::mutex callback_mutex_;
  std::function<void(int)> callback_;
  std::thread thread_;
};

/// Configures the default spdlog logger: stderr, pattern "[time] [name] [level] message".
/// Error: unknown level name (lists the valid ones).
Status setup_logging(const std::string& name, const std::string& level);

/// Everything a service needs to talk: backend and domain resolved (option > env > config), and a
/// participant. Errors: unknown backend, bad domain id, participant creation failure.
struct Connection {
  transport::Backend backend = transport::Backend::fastdds;
  int domain_id = 0;
  std::unique_ptr<transport::Participant> participant;
};
Result<Connection> connect(const CommonConfig& config, const std::optional<std::string>& cli_transport,
                           const std::optional<int>& cli_domain, const std::string& participant_name);

/// Rate limit of a service's warnings, so a flood of bad samples (a foreign writer, 10 000
/// samples/s) neither floods the log nor the heartbeat topic. A fixed one-second window: at most
/// `per_second` warnings are admitted per window; the rest are suppressed and counted, and the
/// first admitted warning of a later window carries how many were suppressed since. The clock is
/// the caller's (steady_clock in the service, any time point in a test).
///
/// Thread-safety: not thread-safe (HealthReporter calls it under its lock).
class WarningLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  /// Precondition: per_second >= 1.
  explicit WarningLimiter(int per_second);
  /// True if a warning at `now` may be logged; false if it is suppressed (counted).
  bool admit(Clock::time_point now);
  /// Warnings suppressed since the last call (reset to 0): for the "N suppressed" line.
  int64_t take_suppressed_since_last();
  /// Every warning suppressed so far.
  int64_t suppressed_total() const { return suppressed_total_; }

 private:
  int per_second_;
  Clock::time_point window_start_{};
  bool started_ = false;
  int admitted_in_window_ = 0;
  int64_t suppressed_pending_ = 0;
  int64_t suppressed_total_ = 0;
};

/// Publishes bftsmpc/heartbeat for one service: periodically (config period) and immediately on
/// every state change or error. Publishing happens on the reporter's own thread, never inside the
/// caller's call (set_state, report_error return without writing), except publish_now() and stop().
/// A new step with the same state is not a state change: it goes out with the next periodic
/// heartbeat. Counters are named int64 values (e.g. "samples_in", "malformed_samples", "run_id").
/// report_error() also logs at warn level, rate-limited (WarningLimiter, kWarningsPerSecond): every
/// error is counted ("errors") and becomes last_error, but only the first ones of each second are
/// logged, the rest are counted as "warnings_suppressed"; and a diagnostic triggers an immediate
/// heartbeat at most once per kMinDiagnosticInterval (later ones go out with that heartbeat).
class HealthReporter {
 public:
  static constexpr int kWarningsPerSecond = 10;
  static constexpr std::chrono::milliseconds kMinDiagnosticInterval{100};
  /// How often the reporter looks at its participant's writers: a change of the readers they
  /// match ("matched_readers:<topic>" counters, reader_match.hpp) is published at once.
  static constexpr std::chrono::milliseconds kMatchPoll{100};

  /// `participant` must outlive the reporter; its writers' matched readers travel in every
  /// heartbeat. Errors: the heartbeat publisher could not be created.
  static Result<std::unique_ptr<HealthReporter>> create(transport::Participant& participant,
                                                        std::string service_name, std::string transport_name,
                                                        double period_s);
  ~HealthReporter();

  /// starting | ready | running | degraded | stopping | stopped | failed.
  void set_state(const std::string& state, int64_t step = -1);
  void set_counter(const std::string& name, int64_t value);
  void add_counter(const std::string& name, int64_t delta = 1);
  int64_t counter(const std::string& name) const;
  /// The EV a planner serves (Heartbeat.ev_id); published at once.
  void set_ev_id(const std::string& ev_id);
  /// Records a diagnostic (last_error, counter "errors" + 1, warn log); published at once (by
  /// the reporter thread).
  void report_error(const std::string& message, int64_t step = -1);
  /// Publishes a heartbeat now.
  void publish_now();
  /// Publishes the final state and stops the periodic thread.
  void stop(const std::string& final_state = "stopped");

 private:
  HealthReporter() = default;
  msg::Heartbeat snapshot_locked() const;
  /// Wakes the reporter thread to publish the current snapshot (mutex_ held).
  void publish_soon_locked();
  void loop();
  /// Reads the participant's writers' matched readers (without mutex_: the transport takes its own
  /// locks, and its callbacks call into this reporter); true when they changed since last time.
  bool refresh_matched();

  transport::Participant* participant_ = nullptr;
  std::unique_ptr<transport::Publisher<msg::Heartbeat>> pub_;
  std::string name_, transport_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::milliseconds period_{1000};
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  bool changed_ = false;  ///< a state change or diagnostic not yet published
  std::string state_ = "starting";
  int64_t step_ = -1;
  std::map<std::string, int64_t> counters_;
  std::map<std::string, int64_t> matched_;  ///< readers matched per topic by the participant's writers
  std::string last_error_;
  int64_t last_error_step_ = -1;
  std::string ev_id_;
  WarningLimiter warnings_{kWarningsPerSecond};
  std::thread thread_;
};

/// Wall-clock now (UNIX epoch, ns): the source_timestamp_ns of every sample.
int64_t wall_now_ns();

}  // namespace bftsmpc::service
