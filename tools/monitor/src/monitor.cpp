#include "monitor.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <type_traits>

#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/monitor/canonical_topics.hpp"
#include "bftsmpc/monitor/msg_json.hpp"
#include "bftsmpc/transport/topics.hpp"

namespace bftsmpc::monitor {

void Waker::notify() {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    pending_ = true;
  }
  cv_.notify_all();
}

void Waker::wait_until(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lk(mutex_);
  cv_.wait_until(lk, deadline, [&] { return pending_; });
  pending_ = false;
}

std::string_view to_string(QosMode mode) { return mode == QosMode::monitor ? "monitor" : "canonical"; }

Result<QosMode> parse_qos_mode(std::string_view name) {
  if (name == "monitor") return QosMode::monitor;
  if (name == "canonical") return QosMode::canonical;
  return make_error("unknown --qos '" + std::string(name) + "' (available: monitor, canonical)");
}

std::vector<std::string> canonical_topic_names() {
  std::vector<std::string> names;
  for_each_canonical_topic([&](const auto& topic) { names.emplace_back(topic.name); });
  return names;
}

/// One subscribed topic: its statistics and a status getter over the typed subscriber.
struct Monitor::Slot {
  std::shared_ptr<TopicStats> stats;
  bool reported = true;
  std::function<transport::EndpointStatus()> status;
  std::shared_ptr<void> subscriber;  // the Subscriber<T>; destroyed with the slot
};

namespace {
constexpr size_t kMaxQueuedEchoLines = 100000;
constexpr int32_t kMonitorHistoryDepth = 64;
}  // namespace

Monitor::Monitor(const MonitorOptions& options, Waker& waker) : options_(options), waker_(waker) {}

Monitor::~Monitor() {
  slots_.clear();  // stop the callbacks before the members they use go
  participant_.reset();
}

Result<std::unique_ptr<Monitor>> Monitor::create(const MonitorOptions& options, Waker& waker) {
  const auto canonical = canonical_topic_names();
  for (const auto& t : options.topics)
    if (std::find(canonical.begin(), canonical.end(), t) == canonical.end())
      return make_error("unknown topic '" + t + "'");
  if (options.echo_topic &&
      std::find(canonical.begin(), canonical.end(), *options.echo_topic) == canonical.end())
    return make_error("unknown --echo topic '" + *options.echo_topic + "'");

  std::unique_ptr<Monitor> m(new Monitor(options, waker));
  m->start_ns_ = SystemClock().now_ns();
  m->last_report_ns_ = m->start_ns_;
  m->start_steady_ = std::chrono::steady_clock::now();
  auto part = transport::make_participant(options.backend, options.domain_id, {.name = "bftsmpc-monitor", .announce_period = transport::kObserverAnnouncePeriod, .security = options.security});
  if (!part) return part.error();
  m->participant_ = std::move(*part);

  std::optional<Error> failure;
  Monitor* self = m.get();
  for_each_canonical_topic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::value_type;
    if (failure) return;
    const std::string name(topic.name);
    const bool is_heartbeat = name == topics::heartbeat.name;
    // Opinions and risks feed the beliefs view, heartbeats the services table: always subscribed.
    const bool always = is_heartbeat || name == topics::opinion.name || name == topics::risk_assessment.name;
    bool reported = options.topics.empty() ||
                    std::find(options.topics.begin(), options.topics.end(), name) != options.topics.end();
    const bool echo = options.echo_topic && *options.echo_topic == name;
    if (options.echo_topic)
      reported = echo;  // echo mode: that topic only
    else if (!reported && !always)
      return;
    if (options.echo_topic && !echo) return;

    auto slot = std::make_unique<Slot>();
    slot->reported = reported;
    slot->stats =
        std::make_shared<TopicStats>(name, std::string(msg::TypeTraits<T>::type_name),
                                     std::string(transport::to_string(topic.profile)), self->start_ns_,
                                     /*track_step_gaps=*/!is_heartbeat);
    const transport::Qos qos = options.qos == QosMode::canonical
                                   ? transport::qos_of(topic.profile)
                                   : transport::Qos{transport::Reliability::best_effort,
                                                    transport::Durability::volatile_, kMonitorHistoryDepth};
    auto stats = slot->stats;
    // Runs on a middleware thread: update counters, queue the echo line, return. Exceptions are
    // caught by the transport and show up as callback_errors.
    const auto field = options.echo_field;
    auto callback = [self, stats, name, is_heartbeat, echo, field](const T& s, const transport::SampleInfo& info) {
      SampleRecord r;
      r.source_timestamp_ns = s.source_timestamp_ns;
      r.step = s.step;
      r.reception_ns = info.reception_timestamp_ns;
      r.bytes = cdr_size(s);
      r.key = key_text(s);
      stats->record(r);
      if constexpr (std::is_same_v<T, msg::Heartbeat>) {
        if (is_heartbeat) self->services_.update(s, info.reception_timestamp_ns);
      }
      if constexpr (std::is_same_v<T, msg::Opinion> || std::is_same_v<T, msg::RiskAssessment>) self->beliefs_.update(s);
      if (echo) {
        nlohmann::ordered_json j;
        j["topic"] = name;
        j["type"] = msg::TypeTraits<T>::type_name;
        j["reception_timestamp_ns"] = info.reception_timestamp_ns;
        j["dds_source_timestamp_ns"] = info.dds_source_timestamp_ns;
        j["latency_s"] =
            s.source_timestamp_ns != 0
                ? nlohmann::ordered_json(
                      static_cast<double>(info.reception_timestamp_ns - s.source_timestamp_ns) * 1e-9)
                : nlohmann::ordered_json(nullptr);
        j["key"] = key_text(s);
        j["history"] = s.source_timestamp_ns != 0 && s.source_timestamp_ns < self->start_ns_;
        j["writer"] = info.writer_guid;
        j["data"] = s;
        std::string line;
        if (field) {
          // ordered_json has no json_pointer of its own type in this nlohmann version: go through json.
          const nlohmann::json plain = j;
          line = plain.contains(*field) ? plain.at(*field).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
                                        : "null";
        } else {
          line = j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
        }
        {
          std::lock_guard<std::mutex> lk(self->echo_mutex_);
          if (self->echo_lines_.size() < kMaxQueuedEchoLines)
            self->echo_lines_.push_back(std::move(line));
          else
            ++self->echo_dropped_;
        }
        self->waker_.notify();
      }
    };
    auto sub = self->participant_->template create_subscriber<T>(topic.name, qos, callback);
    if (!sub) {
      failure = sub.error();
      return;
    }
    std::shared_ptr<transport::Subscriber<T>> shared(std::move(*sub));
    slot->status = [shared] { return shared->status(); };
    slot->subscriber = shared;
    self->slots_.push_back(std::move(slot));
  });
  if (failure) return *failure;
  spdlog::info("monitoring {} topic(s) on {} domain {} with qos '{}'", m->slots_.size(),
               transport::to_string(options.backend), options.domain_id, to_string(options.qos));
  return m;
}

Report Monitor::take_report(bool final) {
  const int64_t now_ns = SystemClock().now_ns();
  Report r;
  r.transport = std::string(transport::to_string(options_.backend));
  r.domain_id = options_.domain_id;
  r.qos = std::string(to_string(options_.qos));
  r.unix_time_ns = now_ns;
  r.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_steady_).count();
  r.period_s = static_cast<double>(now_ns - last_report_ns_) * 1e-9;
  last_report_ns_ = now_ns;
  r.final = final;
  r.stale_after_s = options_.stale_after_s;
  for (auto& slot : slots_) {
    const auto st = slot->status();
    auto t = slot->stats->take_report(now_ns, st.matched, st.lost_or_failed, st.callback_errors);
    if (slot->reported) r.topics.push_back(std::move(t));
  }
  if (!options_.echo_topic) {
    r.services = services_.report(now_ns, options_.stale_after_s);
    r.beliefs = beliefs_.rows();
    auto graph = participant_->discovered();
    if (graph) {
      r.participants = std::move(*graph);
      r.qos_mismatches = find_qos_mismatches(r.participants);
    } else {
      spdlog::warn("discovery graph: {}", graph.error().message);
    }
  }
  return r;
}

std::vector<std::string> Monitor::take_echo_lines() {
  std::lock_guard<std::mutex> lk(echo_mutex_);
  std::vector<std::string> out(std::make_move_iterator(echo_lines_.begin()),
                               std::make_move_iterator(echo_lines_.end()));
  echo_lines_.clear();
  return out;
}

uint64_t Monitor::echo_dropped() const {
  std::lock_guard<std::mutex> lk(echo_mutex_);
  return echo_dropped_;
}

}  // namespace bftsmpc::monitor
