// bftsmpc-monitor: live view of the system's DDS topics and services (docs/monitor.md).
//
// Exit codes: 0 after --duration or SIGINT/SIGTERM; 1 when DDS could not be set up; 2 for a bad
// command line (unknown transport, topic, QoS mode, out-of-range value).

#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "bftsmpc/transport/transport.hpp"
#include "monitor.hpp"

namespace {

using namespace bftsmpc;
using namespace bftsmpc::monitor;

constexpr int kExitUsage = 2;
constexpr int kExitRuntime = 1;

void print_line(const std::string& s) {
  std::fwrite(s.data(), 1, s.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);  // one line per report/sample, also through a pipe
}

int usage_error(const std::string& message) {
  spdlog::error("{}", message);
  return kExitUsage;
}

/// Waits for SIGINT/SIGTERM (blocked in every thread) on its own thread.
class SignalThread {
 public:
  SignalThread(std::atomic<bool>& stop, Waker& waker)
      : thread_([this, &stop, &waker] {
          sigset_t set;
          sigemptyset(&set);
          sigaddset(&set, SIGINT);
          sigaddset(&set, SIGTERM);
          const timespec poll{0, 100'000'000};
          while (!done_.load()) {
            const int sig = sigtimedwait(&set, nullptr, &poll);
            if (sig == SIGINT || sig == SIGTERM) {
              spdlog::info("signal {}: shutting down", sig);
              stop.store(true);
              waker.notify();
              return;
            }
          }
        }) {}
  ~SignalThread() {
    done_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  // Block the signals before any thread exists, so only SignalThread receives them.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);

  auto logger = spdlog::stderr_color_mt("monitor");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%H:%M:%S.%e] [monitor] [%l] %v");

  CLI::App app{"bftsmpc-monitor: live view of the bftsmpc DDS topics and of the services' heartbeats"};
  std::string transport_name;
  int domain_id = 0;
  double duration_s = 0.0;
  double period_s = 1.0;
  double stale_after_s = 3.0;
  bool json = false;
  std::string echo;
  std::vector<std::string> topic_list;
  std::string qos_name = "canonical";
  std::string log_level = "info";
  app.add_option("--transport", transport_name,
                 "DDS backend: fastdds | cyclonedds (default: $BFTSMPC_TRANSPORT, else fastdds)");
  app.add_option("--domain", domain_id, "DDS domain id (0..101)");
  app.add_option("--duration", duration_s, "exit after S seconds; 0 = until SIGINT/SIGTERM");
  app.add_option("--period", period_s, "report period in seconds");
  app.add_flag("--json", json, "one JSON object per period instead of the table");
  auto* echo_opt =
      app.add_option("--echo", echo, "print every sample of TOPIC as one JSON line (no reports)");
  app.add_option("--topics", topic_list, "report only these topics (comma-separated)")
      ->delimiter(',')
      ->excludes(echo_opt);
  app.add_option("--qos", qos_name,
                 "reader QoS: canonical (default; each topic's own profile, reliable, gets the "
                 "transient-local history) | monitor (best effort, volatile: least impact, "
                 "loses samples sent right after discovery)");
  app.add_option("--stale-after", stale_after_s,
                 "flag a service whose last heartbeat is older than S seconds");
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error | off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  const auto level = spdlog::level::from_str(log_level);
  if (level == spdlog::level::off && log_level != "off")
    return usage_error("unknown --log-level '" + log_level +
                       "' (available: trace, debug, info, warn, error, off)");
  spdlog::set_level(level);

  MonitorOptions options;
  auto backend = transport::resolve_backend(
      transport_name.empty() ? std::nullopt : std::optional<std::string>(transport_name));
  if (!backend) return usage_error(backend.error().message);
  options.backend = *backend;
  if (domain_id < transport::kMinDomainId || domain_id > transport::kMaxDomainId)
    return usage_error("bad --domain " + std::to_string(domain_id) + ": DDS domain ids are " +
                       std::to_string(transport::kMinDomainId) + ".." +
                       std::to_string(transport::kMaxDomainId));
  options.domain_id = domain_id;
  if (!(period_s > 0.0)) return usage_error("bad --period " + std::to_string(period_s) + ": must be > 0 s");
  if (!(duration_s >= 0.0))
    return usage_error("bad --duration " + std::to_string(duration_s) + ": must be >= 0 s");
  if (!(stale_after_s > 0.0))
    return usage_error("bad --stale-after " + std::to_string(stale_after_s) + ": must be > 0 s");
  options.stale_after_s = stale_after_s;
  auto qos = parse_qos_mode(qos_name);
  if (!qos) return usage_error(qos.error().message);
  options.qos = *qos;
  const auto canonical = canonical_topic_names();
  for (const auto& t : topic_list) {
    auto name = resolve_topic_name(t, canonical);
    if (!name) return usage_error("--topics: " + name.error().message);
    options.topics.push_back(*name);
  }
  if (!echo.empty()) {
    auto name = resolve_topic_name(echo, canonical);
    if (!name) return usage_error("--echo: " + name.error().message);
    options.echo_topic = *name;
  }

  std::atomic<bool> stop{false};
  Waker waker;
  SignalThread signals(stop, waker);
  auto monitor = Monitor::create(options, waker);
  if (!monitor) {
    spdlog::error("{}", monitor.error().message);
    return kExitRuntime;
  }

  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period_s));
  const auto deadline =
      duration_s > 0.0
          ? start + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(duration_s))
          : clock::time_point::max();
  auto next_report = start + period;
  const bool echo_mode = options.echo_topic.has_value();
  auto print_report = [&](bool final) {
    const Report r = (*monitor)->take_report(final);
    if (echo_mode) return;
    if (json)
      print_line(to_json(r).dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace));
    else
      print_line(render_table(r));
  };
  uint64_t dropped_logged = 0;
  for (;;) {
    waker.wait_until(std::min(next_report, deadline));
    for (const auto& line : (*monitor)->take_echo_lines()) print_line(line);
    if (const auto d = (*monitor)->echo_dropped(); d > dropped_logged) {
      spdlog::warn("--echo: {} sample(s) dropped so far (stdout not keeping up)", d);
      dropped_logged = d;
    }
    const auto now = clock::now();
    if (stop.load() || now >= deadline) break;
    if (now >= next_report) {
      print_report(false);
      next_report += period;
      if (next_report <= now) next_report = now + period;  // fell behind: skip, do not burst
    }
  }
  for (const auto& line : (*monitor)->take_echo_lines()) print_line(line);
  print_report(true);
  monitor->reset();
  spdlog::info("monitor stopped");
  return 0;
}
