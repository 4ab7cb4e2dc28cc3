#pragma once
// The skeleton every service main shares (DDS callbacks enqueue, the main thread runs the core —
// Autoware style — except where a stage service runs its microsecond handlers in the callback,
// stage_main.hpp StageDispatch):
//   - ServiceArgs: --config FILE, --transport NAME, --domain N, --log-level L;
//   - EventQueue: callbacks push closures, the main thread runs them in arrival order;
//   - the exit codes of the services.
//
// Thread-safety: EventQueue is thread-safe (many producers, one consumer).

#include <CLI/CLI.hpp>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "bftsmpc/msg/messages.hpp"

namespace bftsmpc::service {

struct ServiceArgs {
  std::string config_path;
  std::optional<std::string> transport;
  std::optional<int> domain;
  std::optional<std::string> log_level;
};

/// Adds --config (required), --transport, --domain, --log-level to `app`.
void add_service_options(CLI::App& app, ServiceArgs& args);

class EventQueue {
 public:
  void push(std::function<void()> event) {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      events_.push_back(std::move(event));
    }
    cv_.notify_one();
  }
  /// Wakes run_pending() without an event (e.g. on shutdown).
  void wake() {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      woken_ = true;
    }
    cv_.notify_all();
  }
  /// Waits up to `timeout` for events, then runs every queued event on the calling thread.
  /// Returns the number run.
  std::size_t run_pending(std::chrono::milliseconds timeout) {
    std::deque<std::function<void()>> batch;
    {
      std::unique_lock<std::mutex> lk(mutex_);
      cv_.wait_for(lk, timeout, [&] { return !events_.empty() || woken_; });
      woken_ = false;
      batch.swap(events_);
    }
    for (auto& e : batch) e();
    return batch.size();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> events_;
  bool woken_ = false;
};

/// Exit codes of the services: 0 normal end (incl. SIGINT/SIGTERM for the stage services),
/// 2 bad command line / config, 3 interrupted run (scenario), 4 run failed (scenario),
/// 5 transport failure.
inline constexpr int kExitOk = 0;
inline constexpr int kExitConfig = 2;
inline constexpr int kExitInterrupted = 3;
inline constexpr int kExitRunFailed = 4;
inline constexpr int kExitTransport = 5;

}  // namespace bftsmpc::service
