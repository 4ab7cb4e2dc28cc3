#include "monitor_core.hpp"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <cmath>

namespace bftsmpc::monitor {

TopicStats::TopicStats(std::string topic, std::string type_name, std::string profile,
                       int64_t monitor_start_ns, bool track_step_gaps)
    : topic_(std::move(topic)),
      type_name_(std::move(type_name)),
      profile_(std::move(profile)),
      monitor_start_ns_(monitor_start_ns),
      track_step_gaps_(track_step_gaps),
      period_start_ns_(monitor_start_ns) {}

void InterArrivalStats::add_arrival(int64_t reception_ns) {
  if (last_ns_) {
    const double dt = static_cast<double>(reception_ns - *last_ns_) * 1e-9;
    ++n_;
    if (n_ == 1) {
      min_ = max_ = dt;
    } else {
      min_ = std::min(min_, dt);
      max_ = std::max(max_, dt);
    }
    const double d = dt - mean_;
    mean_ += d / static_cast<double>(n_);
    m2_ += d * (dt - mean_);
  }
  last_ns_ = reception_ns;
}

InterArrival InterArrivalStats::summary() const {
  InterArrival a;
  a.count = n_;
  if (n_ == 0) return a;
  a.min_s = min_;
  a.max_s = max_;
  a.mean_s = mean_;
  a.std_s = n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1)) : 0.0;
  return a;
}

void TopicStats::record(const SampleRecord& r) {
  std::lock_guard<std::mutex> lk(mutex_);
  ++samples_;
  last_step_ = r.step;
  if (!first_step_) first_step_ = r.step;
  last_reception_ns_ = r.reception_ns;
  auto [it, first_of_key] = last_step_per_key_.try_emplace(r.key, r.step);
  if (!first_of_key) {
    // A new run restarts at step 0 (new < old): a new baseline, not a gap.
    if (track_step_gaps_ && it->second >= 0 && r.step > it->second + 1)
      step_gaps_ += static_cast<uint64_t>(r.step - it->second - 1);
    it->second = r.step;
  }
  // A sample stamped before the monitor started was written before we subscribed: transient-local
  // history handed to a late joiner. Its "latency" is its age, and it says nothing about the rate.
  if (r.source_timestamp_ns != 0 && r.source_timestamp_ns < monitor_start_ns_) {
    ++history_;
    return;
  }
  ++samples_period_;
  bytes_period_ += r.bytes;
  interarrival_.add_arrival(r.reception_ns);
  if (r.source_timestamp_ns != 0 && latencies_s_.size() < kMaxLatenciesPerPeriod)
    latencies_s_.push_back(static_cast<double>(r.reception_ns - r.source_timestamp_ns) * 1e-9);
}

TopicReport TopicStats::take_report(int64_t now_ns, int32_t matched_writers, uint64_t lost,
                                    uint64_t callback_errors) {
  std::lock_guard<std::mutex> lk(mutex_);
  TopicReport t;
  t.topic = topic_;
  t.type_name = type_name_;
  t.profile = profile_;
  t.samples = samples_;
  t.history_samples = history_;
  t.samples_period = samples_period_;
  t.period_s = static_cast<double>(now_ns - period_start_ns_) * 1e-9;
  if (t.period_s > 0) {
    t.rate_hz = static_cast<double>(samples_period_) / t.period_s;
    t.bytes_per_s = static_cast<double>(bytes_period_) / t.period_s;
  }
  t.latency_s = summarize(latencies_s_);
  t.last_step = last_step_;
  t.first_step = first_step_;
  t.instances = last_step_per_key_.size();
  t.step_gaps = step_gaps_;
  t.matched_writers = matched_writers;
  t.lost = lost;
  t.callback_errors = callback_errors;
  if (last_reception_ns_) t.last_sample_age_s = static_cast<double>(now_ns - *last_reception_ns_) * 1e-9;
  t.interarrival = interarrival_.summary();
  period_start_ns_ = now_ns;
  samples_period_ = 0;
  bytes_period_ = 0;
  latencies_s_.clear();
  return t;
}

void ServiceTable::update(const msg::Heartbeat& hb, int64_t reception_ns) {
  std::lock_guard<std::mutex> lk(mutex_);
  auto& e = services_[hb.service_name];
  e.hb = hb;
  e.reception_ns = reception_ns;
  ++e.count;
}

std::vector<ServiceReport> ServiceTable::report(int64_t now_ns, double stale_after_s) const {
  std::lock_guard<std::mutex> lk(mutex_);
  std::vector<ServiceReport> out;
  for (const auto& [name, e] : services_) {
    ServiceReport r;
    r.heartbeat = e.hb;
    r.age_s = static_cast<double>(now_ns - e.reception_ns) * 1e-9;
    // A service that announced "stopped" is expected to be silent: old, not stale.
    r.stale = r.age_s > stale_after_s && e.hb.state != "stopped";
    r.heartbeats = e.count;
    out.push_back(std::move(r));
  }
  return out;
}

namespace {

nlohmann::ordered_json opt_json(const std::optional<int64_t>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}
nlohmann::ordered_json opt_json(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

std::string counters_text(const msg::Heartbeat& hb) {
  std::string out;
  for (const auto& c : hb.counters) {
    if (!out.empty()) out += " ";
    out += c.name + "=" + std::to_string(c.value);
  }
  return out.empty() ? "-" : out;
}

std::string one_line(std::string s, size_t max_len) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > max_len) s = s.substr(0, max_len - 3) + "...";
  return s;
}

}  // namespace

std::string short_type_name(std::string_view dds_type_name) {
  auto pos = dds_type_name.rfind("::");
  return std::string(pos == std::string_view::npos ? dds_type_name : dds_type_name.substr(pos + 2));
}

nlohmann::ordered_json to_json(const Report& report) {
  nlohmann::ordered_json j;
  j["monitor"] = {{"transport", report.transport},
                  {"domain_id", report.domain_id},
                  {"qos", report.qos},
                  {"unix_time_ns", report.unix_time_ns},
                  {"elapsed_s", report.elapsed_s},
                  {"period_s", report.period_s},
                  {"final", report.final},
                  {"stale_after_s", report.stale_after_s}};
  auto topics = nlohmann::ordered_json::array();
  for (const auto& t : report.topics) {
    nlohmann::ordered_json o;
    o["topic"] = t.topic;
    o["type"] = t.type_name;
    o["profile"] = t.profile;
    o["samples"] = t.samples;
    o["history_samples"] = t.history_samples;
    o["samples_period"] = t.samples_period;
    o["rate_hz"] = t.rate_hz;
    o["bytes_per_s"] = t.bytes_per_s;
    if (t.latency_s.count > 0)
      o["latency_s"] = {{"median", t.latency_s.median},
                        {"p99", t.latency_s.p99},
                        {"max", t.latency_s.max},
                        {"count", t.latency_s.count}};
    else
      o["latency_s"] = nullptr;
    o["first_step"] = opt_json(t.first_step);
    o["last_step"] = opt_json(t.last_step);
    o["instances"] = t.instances;
    o["step_gaps"] = t.step_gaps;
    o["matched_writers"] = t.matched_writers;
    o["lost"] = t.lost;
    o["callback_errors"] = t.callback_errors;
    o["last_sample_age_s"] = opt_json(t.last_sample_age_s);
    if (t.interarrival.count > 0)
      o["interarrival_s"] = {{"min", t.interarrival.min_s},
                             {"mean", t.interarrival.mean_s},
                             {"max", t.interarrival.max_s},
                             {"std", t.interarrival.std_s},
                             {"count", t.interarrival.count}};
    else
      o["interarrival_s"] = nullptr;
    topics.push_back(std::move(o));
  }
  j["topics"] = std::move(topics);
  auto services = nlohmann::ordered_json::array();
  for (const auto& s : report.services) {
    const auto& hb = s.heartbeat;
    nlohmann::ordered_json o;
    o["service_name"] = hb.service_name;
    o["state"] = hb.state;
    o["transport"] = hb.transport;
    o["pid"] = hb.pid;
    o["uptime_s"] = hb.uptime_s;
    o["step"] = hb.step;
    auto counters = nlohmann::ordered_json::object();
    for (const auto& c : hb.counters) counters[c.name] = c.value;
    o["counters"] = std::move(counters);
    o["last_error"] = hb.last_error;
    o["last_error_step"] = hb.last_error_step;
    o["age_s"] = s.age_s;
    o["stale"] = s.stale;
    o["heartbeats"] = s.heartbeats;
    services.push_back(std::move(o));
  }
  j["services"] = std::move(services);
  j["participants"] = participants_to_json(report.participants);
  j["qos_mismatches"] = mismatches_to_json(report.qos_mismatches);
  j["beliefs"] = beliefs_to_json(report.beliefs);
  return j;
}

std::string render_table(const Report& report) {
  std::string out;
  out += fmt::format("bftsmpc-monitor  {} domain {}  qos {}  t={:.1f} s  period {:.2f} s{}\n",
                     report.transport, report.domain_id, report.qos, report.elapsed_s, report.period_s,
                     report.final ? "  (final)" : "");
  out += fmt::format("{:<32} {:<21} {:>8} {:>8} {:>9} {:>8} {:>8} {:>9} {:>5} {:>7} {:>5} {:>5}  {}\n", "topic",
                     "type", "samples", "rate_Hz", "kB/s", "lat_med", "lat_p99", "last_step", "keys",
                     "writers", "lost", "gaps", "gap_ms min/mean/max/std");
  for (const auto& t : report.topics) {
    std::string lat_med = "-", lat_p99 = "-";
    if (t.latency_s.count > 0) {
      lat_med = fmt::format("{:.2f}ms", t.latency_s.median * 1e3);
      lat_p99 = fmt::format("{:.2f}ms", t.latency_s.p99 * 1e3);
    }
    std::string samples = std::to_string(t.samples);
    if (t.history_samples > 0) samples += "h";  // part of them late-join history, see JSON
    const auto& ia = t.interarrival;
    const std::string gaps_ms = ia.count == 0 ? "-"
                                              : fmt::format("{:.1f}/{:.1f}/{:.1f}/{:.1f}", ia.min_s * 1e3,
                                                            ia.mean_s * 1e3, ia.max_s * 1e3, ia.std_s * 1e3);
    out += fmt::format("{:<32} {:<21} {:>8} {:>8.2f} {:>9.2f} {:>8} {:>8} {:>9} {:>5} {:>7} {:>5} {:>5}  {}\n",
                       t.topic, short_type_name(t.type_name), samples, t.rate_hz, t.bytes_per_s / 1e3,
                       lat_med, lat_p99, t.last_step ? std::to_string(*t.last_step) : "-", t.instances,
                       t.matched_writers, t.lost, t.step_gaps, gaps_ms);
  }
  out += fmt::format("services (bftsmpc/heartbeat, stale after {:.1f} s): {}\n", report.stale_after_s,
                     report.services.empty() ? "none seen" : std::to_string(report.services.size()));
  if (!report.services.empty()) {
    out += fmt::format("{:<18} {:<9} {:<10} {:>7} {:>9} {:>6} {:>11}  {:<40} {}\n", "service", "state",
                       "transport", "pid", "uptime_s", "step", "age_s", "counters", "last_error");
    for (const auto& s : report.services) {
      const auto& hb = s.heartbeat;
      std::string err = hb.last_error.empty()
                            ? "-"
                            : (hb.last_error_step >= 0 ? fmt::format("[step {}] ", hb.last_error_step) : "") +
                                  one_line(hb.last_error, 80);
      out += fmt::format("{:<18} {:<9} {:<10} {:>7} {:>9.1f} {:>6} {:>11}  {:<40} {}\n", hb.service_name,
                         hb.state, hb.transport, hb.pid, hb.uptime_s, hb.step,
                         fmt::format("{:.1f}{}", s.age_s, s.stale ? " STALE" : ""),
                         one_line(counters_text(hb), 60), err);
    }
  }
  out += render_beliefs(report.beliefs);
  out += render_graph(report.participants, report.qos_mismatches);
  return out;
}

Result<nlohmann::json::json_pointer> parse_field_path(std::string_view text) {
  if (text.empty()) return make_error("empty --field (e.g. --field step, --field data.belief)");
  std::string pointer;
  if (text.front() == '/') {
    pointer = std::string(text);
  } else {
    static const std::vector<std::string> kTopLevel = {"topic", "type", "reception_timestamp_ns",
                                                       "dds_source_timestamp_ns", "latency_s", "key",
                                                       "history", "writer", "data"};
    std::vector<std::string> parts;
    std::string_view rest = text;
    while (true) {
      const auto dot = rest.find('.');
      parts.emplace_back(rest.substr(0, dot));
      if (parts.back().empty()) return make_error("bad --field '" + std::string(text) + "': empty component");
      if (dot == std::string_view::npos) break;
      rest = rest.substr(dot + 1);
    }
    if (std::find(kTopLevel.begin(), kTopLevel.end(), parts.front()) == kTopLevel.end()) parts.insert(parts.begin(), "data");
    for (const auto& p : parts) pointer += "/" + p;
  }
  try {
    return nlohmann::json::json_pointer(pointer);
  } catch (const nlohmann::json::exception& e) {
    return make_error("bad --field '" + std::string(text) + "': " + e.what());
  }
}

Result<std::string> resolve_topic_name(std::string_view given, const std::vector<std::string>& canonical) {
  for (const auto& name : canonical) {
    if (name == given) return name;
    if (name.size() > 8 && name.rfind("bftsmpc/", 0) == 0 && std::string_view(name).substr(8) == given)
      return name;
  }
  std::string list;
  for (const auto& name : canonical) list += (list.empty() ? "" : ", ") + name;
  return make_error("unknown topic '" + std::string(given) + "' (canonical topics: " + list + ")");
}

}  // namespace bftsmpc::monitor
