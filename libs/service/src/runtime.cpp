#include "bftsmpc/service/runtime.hpp"

#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <ctime>
#include <utility>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/service/reader_match.hpp"

namespace bftsmpc::service {

namespace {
std::atomic<bool> g_watcher_stop{false};
}

ShutdownWatcher::ShutdownWatcher() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  g_watcher_stop = false;
  thread_ = std::thread([this, set] {
    while (!g_watcher_stop.load()) {
      timespec ts{0, 100'000'000};  // re-check the stop flag every 100 ms
      int sig = sigtimedwait(&set, nullptr, &ts);
      if (sig < 0) continue;  // timeout or EINTR
      if (requested_.exchange(true)) continue;
      signal_ = sig;
      {
        // Empty on purpose: a wait_for() that checked requested_ just before the exchange
        // above is now inside cv_.wait, so the notify below cannot be missed.
        std::lock_guard<std::mutex> lk(mutex_);
      }
      cv_.notify_all();
      std::lock_guard<std::mutex> lk(callback_mutex_);  // set_callback() waits for this call
      if (callback_) callback_(sig);
    }
  });
}

ShutdownWatcher::~ShutdownWatcher() {
  g_watcher_stop = true;
  if (thread_.joinable()) thread_.join();
}

void ShutdownWatcher::request() {
  requested_ = true;
  std::lock_guard<std::mutex> lk(mutex_);
  cv_.notify_all();
}

bool ShutdownWatcher::wait_for(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lk(mutex_);
  return cv_.wait_for(lk, timeout, [&] { return requested_.load(); });
}

ShutdownWatcher::CallbackScope ShutdownWatcher::on_signal(std::function<void(int)> callback) {
  set_callback(std::move(callback));
  return CallbackScope(*this);
}

void ShutdownWatcher::set_callback(std::function<void(int)> callback) {
  std::lock_guard<std::mutex> lk(callback_mutex_);
  callback_ = std::move(callback);
}

Status setup_logging(const std::string& name, const std::string& level) {
  auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    return make_error("unknown log level '" + level + "' (valid: trace, debug, info, warn, error, critical, off)");
  auto logger = spdlog::stderr_color_mt(name);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return Ok{};
}

Result<Connection> connect(const CommonConfig& config, const std::optional<std::string>& cli_transport,
                           const std::optional<int>& cli_domain, const std::string& participant_name) {
  Connection c;
  // Precedence option > $BFTSMPC_TRANSPORT > the config file.
  std::optional<std::string> choice = cli_transport;
  const char* env = std::getenv(transport::kBackendEnvVar);
  if (!choice && !(env && *env)) choice = config.transport;
  auto backend = transport::resolve_backend(choice, env);
  if (!backend) return make_error(backend.error().message);
  c.backend = backend.value();
  auto domain = resolve_domain_id(cli_domain, std::getenv(kDomainEnvVar), config.domain_id);
  if (!domain) return make_error(domain.error().message);
  c.domain_id = domain.value();
  transport::ParticipantOptions opt;
  opt.name = participant_name;
  opt.security = config.security;
  // Every service announces itself as often as the observers do: with Fast DDS's 3 s a process
  // that starts after another (a player after its stages, a stage restarted mid-run) learns of it
  // only at its next announcement, and a short lockstep run can start and end before that.
  opt.announce_period = transport::kObserverAnnouncePeriod;
  auto p = transport::make_participant(c.backend, c.domain_id, opt);
  if (!p) return make_error(p.error().message);
  c.participant = std::move(p.value());
  return c;
}

int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

WarningLimiter::WarningLimiter(int per_second) : per_second_(per_second) {
  BFTSMPC_CHECK(per_second_ >= 1, "per_second=" << per_second_);
}

bool WarningLimiter::admit(Clock::time_point now) {
  if (!started_ || now - window_start_ >= std::chrono::seconds(1)) {
    started_ = true;
    window_start_ = now;
    admitted_in_window_ = 0;
  }
  if (admitted_in_window_ < per_second_) {
    ++admitted_in_window_;
    return true;
  }
  ++suppressed_pending_;
  ++suppressed_total_;
  return false;
}

int64_t WarningLimiter::take_suppressed_since_last() { return std::exchange(suppressed_pending_, 0); }

Result<std::unique_ptr<HealthReporter>> HealthReporter::create(transport::Participant& participant,
                                                               std::string service_name, std::string transport_name,
                                                               double period_s) {
  auto pub = participant.create_publisher(topics::heartbeat);
  if (!pub) return make_error("heartbeat publisher: " + pub.error().message);
  std::unique_ptr<HealthReporter> h(new HealthReporter());
  h->participant_ = &participant;
  h->pub_ = std::move(pub.value());
  h->name_ = std::move(service_name);
  h->transport_ = std::move(transport_name);
  h->start_ = std::chrono::steady_clock::now();
  h->period_ = std::chrono::milliseconds(static_cast<int64_t>(period_s * 1000.0));
  h->thread_ = std::thread([p = h.get()] { p->loop(); });
  return h;
}

HealthReporter::~HealthReporter() { stop("stopped"); }

msg::Heartbeat HealthReporter::snapshot_locked() const {
  msg::Heartbeat hb;
  hb.source_timestamp_ns = wall_now_ns();
  hb.step = step_;
  hb.service_name = name_;
  hb.state = state_;
  hb.transport = transport_;
  hb.pid = static_cast<uint32_t>(::getpid());
  if (auto it = counters_.find("run_id"); it != counters_.end()) hb.run_id = static_cast<uint32_t>(it->second);
  hb.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  for (const auto& [k, v] : counters_) hb.counters.push_back({k, v});
  for (const auto& [topic, n] : matched_) hb.counters.push_back({std::string(kMatchedReadersPrefix) + topic, n});
  hb.last_error = last_error_;
  hb.last_error_step = last_error_step_;
  hb.ev_id = ev_id_;
  return hb;
}

bool HealthReporter::refresh_matched() {
  auto matched = matched_readers_by_topic(participant_->endpoints());
  std::lock_guard<std::mutex> lk(mutex_);
  if (matched == matched_) return false;
  matched_ = std::move(matched);
  return true;
}

void HealthReporter::publish_now() {
  refresh_matched();
  msg::Heartbeat hb;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    hb = snapshot_locked();
  }
  if (pub_) {
    auto st = pub_->write(hb);
    if (!st) spdlog::warn("heartbeat write failed: {}", st.error().message);
  }
}

void HealthReporter::loop() {
  refresh_matched();
  std::unique_lock<std::mutex> lk(mutex_);
  auto next_periodic = std::chrono::steady_clock::now();
  while (!stop_) {
    // A change (state, diagnostic, or the readers the writers match) is published at once,
    // otherwise one heartbeat per period.
    cv_.wait_until(lk, std::min(next_periodic, std::chrono::steady_clock::now() + kMatchPoll),
                   [&] { return stop_ || changed_; });
    if (stop_) break;
    lk.unlock();
    const bool match_changed = refresh_matched();
    lk.lock();
    const bool triggered = changed_ || match_changed;
    if (!triggered && std::chrono::steady_clock::now() < next_periodic) continue;
    changed_ = false;
    next_periodic = std::chrono::steady_clock::now() + period_;
    msg::Heartbeat hb = snapshot_locked();
    lk.unlock();
    if (auto st = pub_->write(hb); !st) spdlog::warn("heartbeat write failed: {}", st.error().message);
    lk.lock();
    // After an immediate heartbeat, the next one waits at least kMinDiagnosticInterval: a flood
    // of diagnostics gives ten heartbeats a second, not one per bad sample.
    if (triggered) cv_.wait_for(lk, kMinDiagnosticInterval, [&] { return stop_; });
  }
}

void HealthReporter::publish_soon_locked() {
  changed_ = true;
  cv_.notify_all();
}

void HealthReporter::set_state(const std::string& state, int64_t step) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    if (state_ == state && step_ == step) return;
    step_ = step;
    // The step alone (every step of a run) travels with the next periodic heartbeat: publishing
    // it at once cost every service a heartbeat write per step, and the player a wake-up per
    // service, on the two cores the step's critical path runs on.
    if (state_ == state) return;
    state_ = state;
    publish_soon_locked();
  }
  spdlog::debug("state {}", state);
}

void HealthReporter::set_counter(const std::string& name, int64_t value) {
  std::lock_guard<std::mutex> lk(mutex_);
  counters_[name] = value;
}

void HealthReporter::add_counter(const std::string& name, int64_t delta) {
  std::lock_guard<std::mutex> lk(mutex_);
  counters_[name] += delta;
}

void HealthReporter::set_ev_id(const std::string& ev_id) {
  std::lock_guard<std::mutex> lk(mutex_);
  if (ev_id_ == ev_id) return;
  ev_id_ = ev_id;
  publish_soon_locked();
}

int64_t HealthReporter::counter(const std::string& name) const {
  std::lock_guard<std::mutex> lk(mutex_);
  auto it = counters_.find(name);
  return it == counters_.end() ? 0 : it->second;
}

void HealthReporter::report_error(const std::string& message, int64_t step) {
  int64_t suppressed = 0;
  bool log = false;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    last_error_ = message;
    last_error_step_ = step;
    counters_["errors"] += 1;
    log = warnings_.admit(std::chrono::steady_clock::now());
    if (log) suppressed = warnings_.take_suppressed_since_last();
    counters_["warnings_suppressed"] = warnings_.suppressed_total();
    publish_soon_locked();
  }
  if (!log) return;
  if (suppressed > 0)
    spdlog::warn("{} further warnings suppressed (more than {} a second; all counted in 'errors')", suppressed,
                 kWarningsPerSecond);
  spdlog::warn("{}", message);
}

void HealthReporter::stop(const std::string& final_state) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    if (stop_) return;
    stop_ = true;
    state_ = final_state;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  publish_now();
}

}  // namespace bftsmpc::service
