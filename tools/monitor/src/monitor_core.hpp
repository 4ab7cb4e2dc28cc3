#pragma once
// The DDS-free core of bftsmpc-monitor: per-topic statistics, the service table built from
// heartbeats, and the two renderings of one report (a text table and one JSON object).
//
// The DDS side (monitor.cpp) feeds samples in from middleware callbacks; the main thread takes a
// report every period. Times are wall clock (UNIX epoch, ns), the clock of source_timestamp_ns.
//
// Thread-safety: TopicStats and ServiceTable are thread-safe; the free functions are pure.

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/stats.hpp"
#include "bftsmpc/msg/messages.hpp"
#include "graph.hpp"

namespace bftsmpc::monitor {

// ---------------------------------------------------------------------------------------------
// Per-sample facts computed from the message struct (generic over msg types via visit_fields)

namespace detail {
/// Accumulates the XCDR1 serialized size: primitives aligned to their size (at most 8),
/// strings and sequences as a 4-byte length plus contents (strings with their NUL).
struct CdrSizer {
  size_t offset = 0;
  void align(size_t a) { offset = (offset + a - 1) / a * a; }
  template <typename F>
  void operator()(std::string_view, const F& f) {
    add(f);
  }
  template <typename N>
  requires std::is_arithmetic_v<N>
  void add(const N&) {
    align(sizeof(N) < 8 ? sizeof(N) : 8);
    offset += sizeof(N);
  }
  void add(const std::string& s) {
    align(4);
    offset += 4 + s.size() + 1;
  }
  template <typename T, size_t N>
  void add(const std::array<T, N>& a) {
    for (const auto& x : a) add(x);
  }
  template <typename T>
  void add(const std::vector<T>& v) {
    align(4);
    offset += 4;
    for (const auto& x : v) add(x);
  }
  template <typename S>
  requires(!std::is_arithmetic_v<S>) void add(const S& s) { msg::visit_fields(s, *this); }
};
}  // namespace detail

/// Serialized size of a sample in XCDR1 (4-byte encapsulation header included; RTPS/UDP headers
/// not): what the sample costs on the wire, computed without serialising it.
template <typename T>
size_t cdr_size(const T& sample) {
  detail::CdrSizer s;
  msg::visit_fields(sample, s);
  return 4 + s.offset;
}

/// The key of a sample as text, "tp_id=3,source_id=1" (empty for unkeyed types).
template <typename T>
std::string key_text(const T& sample) {
  std::string out;
  msg::visit_fields(sample, [&](std::string_view name, const auto& f) {
    using F = std::decay_t<decltype(f)>;
    for (auto k : msg::TypeTraits<T>::key_fields) {
      if (k != name) continue;
      if (!out.empty()) out += ",";
      out += std::string(name) + "=";
      if constexpr (std::is_same_v<F, std::string>)
        out += f;
      else if constexpr (std::is_arithmetic_v<F>)
        out += std::to_string(f);
    }
  });
  return out;
}

// ---------------------------------------------------------------------------------------------
// Topic statistics

/// What the monitor keeps of one received sample.
struct SampleRecord {
  int64_t source_timestamp_ns = 0;  ///< the sample's own field (0 = not set by the writer)
  int64_t step = -1;
  int64_t reception_ns = 0;  ///< wall clock at take()
  size_t bytes = 0;          ///< cdr_size()
  std::string key;           ///< key_text()
};

/// Time between consecutive live samples of a topic (reception clock), since the monitor started.
struct InterArrival {
  uint64_t count = 0;  ///< number of intervals (live samples - 1)
  double min_s = 0, mean_s = 0, max_s = 0, std_s = 0;
};

/// Welford's running mean and variance of the inter-arrival times.
class InterArrivalStats {
 public:
  void add_arrival(int64_t reception_ns);
  InterArrival summary() const;

 private:
  std::optional<int64_t> last_ns_;
  uint64_t n_ = 0;
  double mean_ = 0, m2_ = 0, min_ = 0, max_ = 0;
};

/// One topic's line of a report.
struct TopicReport {
  std::string topic;
  std::string type_name;         ///< DDS type name, e.g. "bftsmpc::wire::EgoState"
  std::string profile;           ///< the topic's QoS profile (topics.hpp)
  uint64_t samples = 0;          ///< since start, history included
  uint64_t history_samples = 0;  ///< since start, written before the monitor started (late-join history)
  uint64_t samples_period = 0;   ///< live samples in this period
  double period_s = 0;
  double rate_hz = 0;      ///< live samples_period / period_s
  double bytes_per_s = 0;  ///< live XCDR1 bytes in this period / period_s
  Summary latency_s;       ///< reception - source_timestamp_ns of this period's live samples
  std::optional<int64_t> last_step;
  std::optional<int64_t> first_step;  ///< step of the first sample received (shows a late match)
  size_t instances = 0;  ///< distinct key values seen (keyed types), 1 if any sample of an unkeyed type
  /// Steps skipped between consecutive samples of one key (both steps >= 0, new > old + 1): lost,
  /// overwritten in a keep-last history, or never published. Not tracked on the heartbeat topic.
  uint64_t step_gaps = 0;
  int32_t matched_writers = 0;
  uint64_t lost = 0;  ///< samples lost as reported by DDS
  uint64_t callback_errors = 0;
  std::optional<double> last_sample_age_s;
  InterArrival interarrival;  ///< live samples since start
};

/// Counters of one topic. record() is called from middleware threads, take_report() from the
/// reporting thread.
class TopicStats {
 public:
  /// monitor_start_ns: samples whose source_timestamp_ns is older are late-join history and are
  /// kept out of rate, bandwidth and latency. track_step_gaps: the topic has one sample per key
  /// and step (every topic but the heartbeat).
  TopicStats(std::string topic, std::string type_name, std::string profile, int64_t monitor_start_ns,
             bool track_step_gaps = true);

  void record(const SampleRecord& r);
  /// The report of the period since the previous call (or construction) ending at now_ns; resets
  /// the period counters. matched/lost/callback_errors come from the endpoint status.
  TopicReport take_report(int64_t now_ns, int32_t matched_writers, uint64_t lost, uint64_t callback_errors);

  /// At most this many latencies are kept per period (the rest still count as samples).
  static constexpr size_t kMaxLatenciesPerPeriod = 100000;

 private:
  mutable std::mutex mutex_;
  std::string topic_, type_name_, profile_;
  int64_t monitor_start_ns_;
  bool track_step_gaps_;
  int64_t period_start_ns_;
  uint64_t step_gaps_ = 0;
  uint64_t samples_ = 0, history_ = 0, samples_period_ = 0, bytes_period_ = 0;
  std::vector<double> latencies_s_;
  std::optional<int64_t> last_step_, first_step_;
  std::optional<int64_t> last_reception_ns_;
  std::map<std::string, int64_t> last_step_per_key_;
  InterArrivalStats interarrival_;
};

// ---------------------------------------------------------------------------------------------
// Services (from bftsmpc/heartbeat)

struct ServiceReport {
  msg::Heartbeat heartbeat;  ///< the newest heartbeat of the service
  double age_s = 0;          ///< now - reception of that heartbeat
  bool stale = false;        ///< age_s > stale_after_s, and the service did not say "stopped"
  uint64_t heartbeats = 0;   ///< heartbeats received from it since start
};

/// The newest heartbeat per service name.
class ServiceTable {
 public:
  void update(const msg::Heartbeat& hb, int64_t reception_ns);
  /// Services sorted by name.
  std::vector<ServiceReport> report(int64_t now_ns, double stale_after_s) const;

 private:
  struct Entry {
    msg::Heartbeat hb;
    int64_t reception_ns = 0;
    uint64_t count = 0;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Entry> services_;
};

// ---------------------------------------------------------------------------------------------
// One report and its renderings

struct Report {
  std::string transport;
  int domain_id = 0;
  std::string qos;  ///< "monitor" or "canonical" (see docs/monitor.md)
  int64_t unix_time_ns = 0;
  double elapsed_s = 0;  ///< since the monitor started
  double period_s = 0;   ///< length of this period
  bool final = false;    ///< the last report, printed at exit
  double stale_after_s = 0;
  std::vector<TopicReport> topics;
  std::vector<ServiceReport> services;
  /// The discovery graph (other participants), its mismatches, the beliefs view.
  std::vector<transport::DiscoveredParticipant> participants;
  std::vector<QosMismatch> qos_mismatches;
  std::vector<BeliefRow> beliefs;
};

/// The JSON object of a report (schema in docs/monitor.md). Absent values are null.
nlohmann::ordered_json to_json(const Report& report);
/// The text table of a report (topics, services, beliefs, discovery graph), ending with a newline.
std::string render_table(const Report& report);

/// "Heartbeat" from "bftsmpc::wire::Heartbeat".
std::string short_type_name(std::string_view dds_type_name);

/// The --field argument as a JSON pointer into an echo line: "step" or "data.step" -> /data/step,
/// "data.belief.0" -> /data/belief/0, "reception_timestamp_ns" -> /reception_timestamp_ns, and
/// "/data/step" as it is. Error: empty, or an empty component ("data..x").
Result<nlohmann::json::json_pointer> parse_field_path(std::string_view text);

/// Resolves a user-given topic name against the canonical names: the full name
/// ("bftsmpc/ego_state") or the name without the "bftsmpc/" prefix ("ego_state").
/// Error: no such topic; the message names the value and lists the canonical topics.
Result<std::string> resolve_topic_name(std::string_view given, const std::vector<std::string>& canonical);

}  // namespace bftsmpc::monitor
