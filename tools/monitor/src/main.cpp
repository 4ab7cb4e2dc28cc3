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

#include <unistd.h>

#include "bftsmpc/transport/transport.hpp"
#include "domain_probe.hpp"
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

/// Domains probed at once (the launcher's `bftsmpc domains` batch) and the observation window.
constexpr std::size_t kProbeBatch = 34;
constexpr std::chrono::milliseconds kProbeWindow{1000};

/// Every domain 0..101 with its live bftsmpc services (launcher/domain_probe.hpp).
Result<std::vector<launcher::DomainUse>> scan_domains(transport::Backend backend) {
  std::vector<launcher::DomainUse> busy;
  for (int lo = transport::kMinDomainId; lo <= transport::kMaxDomainId; lo += static_cast<int>(kProbeBatch)) {
    std::vector<int> batch;
    for (int d = lo; d <= transport::kMaxDomainId && d < lo + static_cast<int>(kProbeBatch); ++d) batch.push_back(d);
    auto r = launcher::probe_domains(backend, batch, kProbeWindow);
    if (!r) return r.error();
    for (auto& use : *r)
      if (use.busy()) busy.push_back(std::move(use));
  }
  return busy;
}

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
  std::optional<int> domain_opt;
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
  app.add_option("--domain", domain_opt,
                 "DDS domain id (0..101); default: the domain of the one live bftsmpc run, else 0");
  bool list_domains = false;
  app.add_flag("--list-domains", list_domains, "list the domains 0..101 that carry live bftsmpc services, and exit");
  bool once = false;
  int64_t count = 0;
  std::string field;
  app.add_flag("--once", once, "print one report (or with --echo one sample) and exit");
  app.add_option("-n,--count", count, "with --echo: exit after N samples");
  app.add_option("--field", field,
                 "with --echo: print only this field of each sample (step, data.belief, belief.0, /data/step)");
  bool no_refresh = false;
  app.add_flag("--no-refresh", no_refresh, "on a terminal, print the tables one below the other instead of in place");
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
  std::string secure_dir;
  app.add_option("--secure", secure_dir,
                 "DIR: join a DDS Security run with the read-only identity monitor_cert.pem of DIR "
                 "(scripts/make_security.sh); give --domain too");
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
  if (list_domains) {
    auto busy = scan_domains(*backend);
    if (!busy) {
      spdlog::error("{}", busy.error().message);
      return kExitRuntime;
    }
    for (const auto& use : *busy) print_line("domain " + std::to_string(use.domain) + ": " + launcher::describe_use(use));
    print_line(std::to_string(busy->size()) + " of " + std::to_string(transport::kMaxDomainId + 1) +
               " domains carry live bftsmpc services (" + std::string(transport::to_string(*backend)) + ")");
    return 0;
  }
  if (!domain_opt) {
    auto busy = scan_domains(*backend);
    if (!busy) {
      spdlog::error("{}", busy.error().message);
      return kExitRuntime;
    }
    if (busy->size() == 1) {
      domain_opt = busy->front().domain;
      spdlog::info("--domain {}: the one domain with a live bftsmpc run ({})", *domain_opt,
                   launcher::describe_use(busy->front()));
    } else {
      domain_opt = 0;
      std::string list;
      for (const auto& u : *busy) list += (list.empty() ? "" : ", ") + std::to_string(u.domain);
      spdlog::info("--domain 0: {} domains carry live bftsmpc services{}{}; give --domain", busy->size(),
                   busy->empty() ? "" : ": ", list);
    }
  }
  const int domain_id = *domain_opt;
  if (domain_id < transport::kMinDomainId || domain_id > transport::kMaxDomainId)
    return usage_error("bad --domain " + std::to_string(domain_id) + ": DDS domain ids are " +
                       std::to_string(transport::kMinDomainId) + ".." +
                       std::to_string(transport::kMaxDomainId));
  options.domain_id = domain_id;
  if (!secure_dir.empty()) {
    auto files = transport::security_files_in(secure_dir, "monitor");
    if (auto st = transport::check_security_files(files); !st) return usage_error("--secure: " + st.error().message);
    options.security = files;
  }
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
  if (count < 0) return usage_error("bad -n " + std::to_string(count) + ": must be >= 0 (0 = no limit)");
  if ((count > 0 || !field.empty()) && echo.empty()) return usage_error("-n and --field need --echo TOPIC");
  if (once && count == 0) count = 1;
  if (!field.empty()) {
    auto ptr = parse_field_path(field);
    if (!ptr) return usage_error(ptr.error().message);
    options.echo_field = *ptr;
  }
  // On a terminal the table is redrawn in place; through a pipe it stays plain text.
  const bool refresh = !json && !no_refresh && ::isatty(STDOUT_FILENO) == 1;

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
    else if (refresh)
      print_line("\x1b[H\x1b[2J" + render_table(r));  // cursor home, clear screen
    else
      print_line(render_table(r));
  };
  int64_t echoed = 0;
  // Prints queued echo lines up to the -n limit; true when the limit is reached.
  auto print_echo = [&] {
    for (const auto& line : (*monitor)->take_echo_lines()) {
      if (count > 0 && echoed >= count) break;
      print_line(line);
      ++echoed;
    }
    return count > 0 && echoed >= count;
  };
  uint64_t dropped_logged = 0;
  for (;;) {
    waker.wait_until(std::min(next_report, deadline));
    if (print_echo()) break;
    if (const auto d = (*monitor)->echo_dropped(); d > dropped_logged) {
      spdlog::warn("--echo: {} sample(s) dropped so far (stdout not keeping up)", d);
      dropped_logged = d;
    }
    const auto now = clock::now();
    if (stop.load() || now >= deadline) break;
    if (now >= next_report) {
      if (once && !echo_mode) break;  // the final report below is the one report
      print_report(false);
      next_report += period;
      if (next_report <= now) next_report = now + period;  // fell behind: skip, do not burst
    }
  }
  print_echo();
  print_report(true);
  monitor->reset();
  spdlog::info("monitor stopped");
  return 0;
}
