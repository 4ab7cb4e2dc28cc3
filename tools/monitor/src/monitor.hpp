#pragma once
// The DDS side of bftsmpc-monitor: one participant, one callback subscriber per monitored
// canonical topic, statistics and echo lines collected for the reporting thread.
//
// Thread-safety: the callbacks run on middleware threads and only update TopicStats/ServiceTable
// or queue echo lines; every public method may be called from any thread.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/transport/transport.hpp"
#include "monitor_core.hpp"

namespace bftsmpc::monitor {

/// Wakes the reporting thread early (echo lines ready, shutdown requested).
class Waker {
 public:
  void notify();
  /// Returns at the deadline or as soon as notify() was called since the last return.
  void wait_until(std::chrono::steady_clock::time_point deadline);

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;
};

/// Which QoS the monitor's readers use (docs/monitor.md, "Reader QoS", has the measurements).
enum class QosMode {
  /// Each topic's own profile of topics.hpp (all RELIABLE + TRANSIENT_LOCAL): the default. Receives
  /// every sample, including those a writer sends right after discovery, and on joining the
  /// writers' history (latched commands, newest heartbeat per service), which is counted as
  /// history and kept out of rate and latency. Would not match a BEST_EFFORT writer (none of the
  /// canonical topics has one).
  canonical,
  /// BEST_EFFORT, VOLATILE, KEEP_LAST 64: matches every writer whatever its profile and adds no
  /// acknowledgement traffic, but loses what a writer sends before this reader has discovered it
  /// (measured here: all 5 samples written right after the writer's match lost in 4 of 16 fresh
  /// matches, on every backend route); use it to watch a running system with the least impact.
  monitor,
};

/// "monitor" or "canonical"; parse error names the value and lists both.
std::string_view to_string(QosMode mode);
Result<QosMode> parse_qos_mode(std::string_view name);

struct MonitorOptions {
  transport::Backend backend = transport::Backend::fastdds;
  int domain_id = 0;
  QosMode qos = QosMode::canonical;
  /// Full canonical names of the topics to report; empty = all. The heartbeat topic is always
  /// subscribed (for the services table) but is reported as a topic only if selected.
  std::vector<std::string> topics;
  /// Full canonical name: subscribe to this topic only and queue every sample as a JSON line.
  std::optional<std::string> echo_topic;
  /// With echo_topic: print only this field of each echo line, a JSON pointer into the line
  /// ("/data/step"; see parse_field_path()).
  std::optional<nlohmann::json::json_pointer> echo_field;
  double stale_after_s = 3.0;
  /// DDS Security: the read-only monitor identity (docs/security.md); nullopt = unsecured.
  std::optional<transport::SecurityFiles> security;
};


/// The canonical topic names of topics.hpp, in order.
std::vector<std::string> canonical_topic_names();

class Monitor {
 public:
  /// Errors: a topic name not canonical (names it), the participant or a subscriber could not be
  /// created (the transport's message). `waker` is notified when echo lines are queued.
  static Result<std::unique_ptr<Monitor>> create(const MonitorOptions& options, Waker& waker);
  ~Monitor();

  /// The report of the period since the previous call; `final` marks the last one.
  Report take_report(bool final);
  /// Echo lines queued since the last call (one JSON object each, no newline).
  std::vector<std::string> take_echo_lines();
  /// Echo lines dropped because the queue was full (stdout not keeping up).
  uint64_t echo_dropped() const;

  struct Slot;

 private:
  Monitor(const MonitorOptions& options, Waker& waker);

  MonitorOptions options_;
  Waker& waker_;
  int64_t start_ns_ = 0;
  std::chrono::steady_clock::time_point start_steady_;
  int64_t last_report_ns_ = 0;
  ServiceTable services_;
  BeliefTable beliefs_;
  mutable std::mutex echo_mutex_;
  std::deque<std::string> echo_lines_;
  uint64_t echo_dropped_ = 0;
  std::unique_ptr<transport::Participant> participant_;
  // Last member: the subscribers die first, before anything their callbacks touch.
  std::vector<std::unique_ptr<Slot>> slots_;
};

}  // namespace bftsmpc::monitor
