// bftsmpc: the launcher. Validates everything, checks that the DDS domain is not used by another
// run, starts the four service processes on it, runs a scenario (lockstep by default), shuts the
// services down, prints a summary and writes DIR/summary.json.
//
//   bftsmpc run SCENARIO [--method M] [--transport fastdds|cyclonedds] [--transport-of SVC=T]...
//                        [--seed N] [--out DIR] [--realtime] [--domain N | --domain-range LO..HI]
//                        [--no-plots] [--log-level L] [--step-timeout S] [--restart-on-failure]
//                        [--fusion-shards N] [--belief-shards N]   N processes of the stage, each
//                        serving the TPs of its shard (--shard K/N; docs/services.md "Shards")
//   bftsmpc compare SCENARIO [same options but --method]
//   bftsmpc domains [--range LO..HI] [--transport T]      which domains carry a live bftsmpc run
//   bftsmpc campaign SCENARIO... --seeds N [--first-seed S] [--methods M,...] [--size-law L|both]
//                    [--vary FILE]... [--jobs J] [--out DIR]
//                    every (scenario, size law, seed, method) run in-process in J worker processes
//                    (bftsmpc-sim worker), no DDS; resumable; statistics in DIR/campaign.json
//                    (docs/campaign.md; exit codes 0 done, 1 a run failed, 2 refused, 130 interrupted)
//   bftsmpc campaign ... --backend slurm [--partition P] [--tasks T] [--wait]
//                    the same runs as a Slurm job array; bftsmpc campaign merge DIR,
//                    bftsmpc campaign resubmit DIR [--tasks K,...] [--wait] (docs/campaign.md)
//
// SCENARIO is a built-in name (highway, intersection) or a path. SVC is scenario, fusion, belief
// or planner. Exit codes (docs/services.md, "Bad input"): 0 every run completed; 1 a run failed
// or an internal error; 2 a bad command line or file, an unusable --out, or a busy domain —
// refused before any service process started; 130 interrupted (SIGINT/SIGTERM).

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <random>
#include <thread>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/scenario/campaign.hpp"
#include "bftsmpc/scenario/campaign_slurm.hpp"
#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/paths.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/shard.hpp"
#include "bftsmpc/transport/transport.hpp"
#include "domain_probe.hpp"
#include "output_dir.hpp"
#include "commands.hpp"

namespace fs = std::filesystem;
using namespace bftsmpc;
using nlohmann::json;

namespace {

// The launcher's exit codes.
constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;  // a run failed, or an internal error
constexpr int kExitUsage = 2;   // refused before anything started: command line, file, --out, busy domain
constexpr int kExitSignalled = 130;   // interrupted: 128 + SIGINT, the shell's convention for Ctrl-C

/// How long a domain is observed for heartbeats: two periods of the services' heartbeat (0.5 s,
/// written into their configs below), so that a live service is seen even if discovery is slow.
constexpr double kHeartbeatPeriodS = 0.5;
constexpr std::chrono::milliseconds kProbeWindow{static_cast<int>(2 * kHeartbeatPeriodS * 1000)};
/// Domains probed at once when the launcher picks one (`run`) and when it lists them (`domains`).
constexpr std::size_t kPickBatch = 4;
constexpr std::size_t kListBatch = 34;
/// After SIGTERM, how long the scenario player may take to write its partial outputs.
constexpr std::chrono::milliseconds kPlayerGrace{20000};
constexpr std::chrono::milliseconds kServiceGrace{5000};
/// --restart-on-failure: how often one stage service is started again before the run fails.
constexpr int kMaxRestarts = 3;

const std::vector<std::string> kStageServices = {"fusion", "belief", "planner"};
const std::vector<std::string> kLogLevels = {"trace", "debug", "info", "warn", "error", "critical", "off"};

/// The command line as typed (strings, validated by validate()).
struct Options {
  std::string scenario;
  std::string method = "inverse_plausibility";
  std::string transport;  // empty: $BFTSMPC_TRANSPORT, then fastdds
  std::vector<std::string> transport_of;
  std::string seed;    // empty: the scenario's
  std::string out;     // empty: out/SCENARIO-METHOD
  bool realtime = false;
  std::string domain;  // empty: a free one from domain_range
  std::string domain_range = "1..101";
  bool no_plots = false;
  std::string log_level = "info";
  std::string step_timeout = "10";
  std::string fusion_shards = "1";
  std::string belief_shards = "1";
  bool restart_on_failure = false;
  std::string secure;  // empty: no DDS Security; else the directory of scripts/make_security.sh
  std::string secure_rejoin_after;  // empty: the player's default (10 s)
};

/// Everything validated: what the run will do.
struct Plan {
  std::string exe_dir;
  std::string scenario_path;
  std::string scenario_name;
  std::vector<std::string> methods;
  bool compare = false;
  std::optional<uint64_t> seed;
  double step_timeout_s = 10.0;
  double startup_timeout_s = 30.0;
  std::string log_level = "info";
  bool realtime = false;
  bool no_plots = false;
  bool restart_on_failure = false;  // a stage service that dies is started again (kMaxRestarts)
  std::optional<int> fixed_domain;
  int domain_lo = 1, domain_hi = 101;
  int domain = 0;  // the one chosen
  std::map<std::string, std::string> transport;  // service -> backend
  std::string out;
  std::map<std::string, int> shards = {{"fusion", 1}, {"belief", 1}};  // processes of a shardable stage
  std::string secure_dir;  // absolute; empty: no DDS Security
  std::optional<double> secure_rejoin_after_s;  // the player's secure_rejoin_after_s; nullopt: its default
  std::vector<std::string> evs;  // the scenario's EVs: one planner process each (--ev) when several
};

/// The DDS Security identity (NAME_cert.pem in --secure DIR) of each service.
std::string security_identity(const std::string& service) { return service; }

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string range_text() {
  return std::to_string(transport::kMinDomainId) + ".." + std::to_string(transport::kMaxDomainId);
}

/// A whole decimal integer in [lo, hi]; nullopt otherwise (sign, spaces, junk, overflow).
std::optional<int64_t> parse_integer(const std::string& s, int64_t lo, int64_t hi) {
  if (s.empty() || s.size() > 20) return std::nullopt;
  std::size_t i = (s[0] == '-') ? 1 : 0;
  if (i == s.size()) return std::nullopt;
  for (std::size_t j = i; j < s.size(); ++j)
    if (s[j] < '0' || s[j] > '9') return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno == ERANGE || *end != '\0' || v < lo || v > hi) return std::nullopt;
  return v;
}

/// A finite decimal number of seconds in [lo, hi]; nullopt otherwise (empty, junk, overflow).
std::optional<double> parse_seconds(const std::string& s, double lo, double hi) {
  if (s.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || errno == ERANGE || !std::isfinite(v) || v < lo || v > hi) return std::nullopt;
  return v;
}

std::optional<std::pair<int, int>> parse_range(const std::string& s) {
  const auto dots = s.find("..");
  if (dots == std::string::npos) return std::nullopt;
  auto lo = parse_integer(s.substr(0, dots), transport::kMinDomainId, transport::kMaxDomainId);
  auto hi = parse_integer(s.substr(dots + 2), transport::kMinDomainId, transport::kMaxDomainId);
  if (!lo || !hi || *lo > *hi) return std::nullopt;
  return std::make_pair(static_cast<int>(*lo), static_cast<int>(*hi));
}

/// Every flag and the scenario file, all problems at once (one message per line). Nothing is
/// created or started here.
Result<Plan> validate(const Options& o, const std::vector<std::string>& methods, bool compare) {
  std::vector<std::string> errors;
  Plan p;
  p.compare = compare;
  p.methods = methods;
  p.realtime = o.realtime;
  p.no_plots = o.no_plots;
  p.restart_on_failure = o.restart_on_failure;

  for (const auto& m : methods)
    if (auto r = belief::parse_risk_method(m); !r) errors.push_back("--method: " + r.error().message);

  std::optional<std::string> cli;
  if (!o.transport.empty()) cli = o.transport;
  if (auto b = transport::resolve_backend(cli); !b) {
    errors.push_back(b.error().message);
  } else {
    for (const auto& s : {"scenario", "fusion", "belief", "planner"}) p.transport[s] = std::string(transport::to_string(*b));
  }
  for (const auto& spec : o.transport_of) {
    const auto eq = spec.find('=');
    std::string svc = spec.substr(0, eq);
    if (svc == "perception_fusion") svc = "fusion";
    if (eq == std::string::npos || !(svc == "scenario" || std::find(kStageServices.begin(), kStageServices.end(),
                                                                      svc) != kStageServices.end())) {
      errors.push_back("--transport-of " + quoted(spec) +
                       ": expected SERVICE=BACKEND with SERVICE one of scenario, fusion, belief, planner");
      continue;
    }
    auto bb = transport::parse_backend(spec.substr(eq + 1));
    if (!bb) {
      errors.push_back("--transport-of " + quoted(spec) + ": " + bb.error().message);
      continue;
    }
    if (!p.transport.empty()) p.transport[svc] = std::string(transport::to_string(*bb));
  }

  if (!o.seed.empty()) {
    if (auto v = parse_integer(o.seed, 0, std::numeric_limits<int64_t>::max()))
      p.seed = static_cast<uint64_t>(*v);
    else
      errors.push_back("--seed " + quoted(o.seed) + ": expected an integer in 0.." +
                       std::to_string(std::numeric_limits<int64_t>::max()) + " (omit it for the scenario's seed)");
  }
  if (auto v = parse_seconds(o.step_timeout, 0.01, 3600.0))
    p.step_timeout_s = *v;
  else
    errors.push_back("--step-timeout " + quoted(o.step_timeout) + ": expected seconds in 0.01..3600");
  if (std::find(kLogLevels.begin(), kLogLevels.end(), o.log_level) == kLogLevels.end())
    errors.push_back("--log-level " + quoted(o.log_level) +
                     ": unknown log level (valid: trace, debug, info, warn, error, critical, off)");
  else
    p.log_level = o.log_level;

  for (const auto& [svc, text] : {std::pair{"fusion", o.fusion_shards}, std::pair{"belief", o.belief_shards}}) {
    if (auto n = parse_integer(text, 1, service::kMaxShards))
      p.shards[svc] = static_cast<int>(*n);
    else
      errors.push_back("--" + std::string(svc) + "-shards " + quoted(text) + ": expected a number of processes in 1.." +
                       std::to_string(service::kMaxShards));
  }
  if (!o.domain.empty()) {
    if (auto d = parse_integer(o.domain, transport::kMinDomainId, transport::kMaxDomainId))
      p.fixed_domain = static_cast<int>(*d);
    else
      errors.push_back("--domain " + quoted(o.domain) + ": expected a DDS domain id in " + range_text());
  }
  if (auto r = parse_range(o.domain_range)) {
    p.domain_lo = r->first;
    p.domain_hi = r->second;
  } else {
    errors.push_back("--domain-range " + quoted(o.domain_range) + ": expected LO..HI with " + range_text() +
                     " and LO <= HI");
  }

  if (o.secure.empty() && !o.secure_rejoin_after.empty())
    errors.push_back("--secure-rejoin-after " + quoted(o.secure_rejoin_after) + ": only with --secure DIR");
  if (!o.secure.empty()) {
    std::error_code ec;
    const std::string dir = fs::absolute(o.secure, ec).lexically_normal().string();
    if (ec || !fs::is_directory(dir, ec)) {
      errors.push_back("--secure " + quoted(o.secure) + ": not a directory (make one with scripts/make_security.sh DIR)");
    } else {
      for (const auto& s : {"scenario", "fusion", "belief", "planner"})
        if (auto st = transport::check_security_files(transport::security_files_in(dir, security_identity(s))); !st)
          errors.push_back("--secure " + quoted(o.secure) + ": " + s + ": " + st.error().message +
                           " (make the directory with scripts/make_security.sh DIR)");
      p.secure_dir = dir;
    }
    bool mixed = false;
    for (const auto& [svc, t] : p.transport) mixed = mixed || t != p.transport.begin()->second;
    if (!o.secure_rejoin_after.empty()) {
      if (auto v = parse_seconds(o.secure_rejoin_after, 0.0, 3600.0))
        p.secure_rejoin_after_s = *v;
      else
        errors.push_back("--secure-rejoin-after " + quoted(o.secure_rejoin_after) +
                         ": expected seconds in 0..3600 (0: never rejoin)");
    }
    if (mixed)
      errors.push_back("--secure with --transport-of: a secured run needs one backend for every service (secured "
                       "Fast DDS <-> Cyclone DDS traffic does not get through on these packages; docs/security.md)");
  }

  if (auto sp = service::resolve_scenario(o.scenario); !sp) {
    errors.push_back(sp.error().message);
  } else {
    p.scenario_path = sp.value();
    p.scenario_name = fs::path(p.scenario_path).stem().string();
    // The player's own strict loader: every problem as FILE:LINE: key.path: message.
    if (auto sc = scenario::load_scenario(p.scenario_path); !sc) {
      std::string indented;
      std::istringstream lines(sc.error().message);
      for (std::string l; std::getline(lines, l);) indented += "\n  " + l;
      errors.push_back("invalid scenario " + p.scenario_path + ":" + indented);
    } else {
      const std::size_t evs = scenario::ev_count(sc.value());
      for (std::size_t i = 0; i < evs && evs > 1; ++i) p.evs.push_back(scenario::ev_id(sc.value(), i));
      if (evs > 1 && p.realtime)
        errors.push_back("scenario " + p.scenario_path + " declares " + std::to_string(evs) +
                         " EVs: several EVs run in lockstep only (drop --realtime)");
    }
  }

  if (!errors.empty()) {
    std::string all;
    for (const auto& e : errors) all += (all.empty() ? "" : "\n") + e;
    return make_error(all);
  }
  p.out = !o.out.empty() ? o.out : "out/" + p.scenario_name + "-" + (compare ? std::string("compare") : methods.front());
  return p;
}

/// The service executables beside this one. Error: one is missing (an installation problem).
Status find_executables(Plan& p) {
  p.exe_dir = service::executable_dir();
  for (const auto& s : {"scenario", "fusion", "belief", "planner"}) {
    std::error_code ec;
    const fs::path exe = fs::path(p.exe_dir) / ("bftsmpc-" + std::string(s));
    if (!fs::exists(exe, ec)) return make_error("service executable " + exe.string() + " not found (build all targets)");
  }
  return Ok{};
}

void print_error_lines(const std::string& message) {
  std::istringstream lines(message);
  std::string l;
  bool first = true;
  while (std::getline(lines, l)) {
    // Continuation lines (indented scenario errors) are not prefixed again.
    std::cerr << (first || l.rfind("  ", 0) != 0 ? "bftsmpc: " : "") << l << "\n";
    first = false;
  }
}

/// The candidates of the automatic choice: every id of the range once, starting at a place that
/// depends on the pid so that launchers started at the same moment try different ids first.
std::vector<int> candidate_domains(int lo, int hi) {
  std::vector<int> out;
  const int n = hi - lo + 1;
  const int start = static_cast<int>(::getpid() % n);
  for (int i = 0; i < n; ++i) out.push_back(lo + (start + i) % n);
  return out;
}

struct DomainChoice {
  int domain = -1;
  int exit_code = kExitOk;  // set when domain < 0
};

/// The fixed --domain if free, else the first free candidate. Prints why on refusal.
DomainChoice choose_domain(const Plan& p) {
  const auto backend = transport::parse_backend(p.transport.at("scenario")).value();
  if (p.fixed_domain) {
    auto r = launcher::probe_domains(backend, {*p.fixed_domain}, kProbeWindow);
    if (!r) {
      std::cerr << "bftsmpc: " << r.error().message << "\n";
      return {-1, kExitFailed};
    }
    const auto& use = r->front();
    if (use.busy()) {
      std::cerr << "bftsmpc: --domain " << use.domain << ": DDS domain " << use.domain
                << " is in use by another bftsmpc run: " << launcher::describe_use(use)
                << "; choose another --domain (`bftsmpc domains` lists the free ones), or omit --domain\n";
      return {-1, kExitUsage};
    }
    return {use.domain, kExitOk};
  }
  const auto candidates = candidate_domains(p.domain_lo, p.domain_hi);
  for (std::size_t i = 0; i < candidates.size(); i += kPickBatch) {
    std::vector<int> batch(candidates.begin() + static_cast<std::ptrdiff_t>(i),
                           candidates.begin() + static_cast<std::ptrdiff_t>(std::min(candidates.size(), i + kPickBatch)));
    auto r = launcher::probe_domains(backend, batch, kProbeWindow);
    if (!r) {
      std::cerr << "bftsmpc: " << r.error().message << "\n";
      return {-1, kExitFailed};
    }
    for (const auto& use : r.value()) {
      if (!use.busy()) {
        std::cerr << "bftsmpc: DDS domain " << use.domain << " (free; chosen from " << p.domain_lo << ".."
                  << p.domain_hi << ", give --domain N to fix it)\n";
        return {use.domain, kExitOk};
      }
      std::cerr << "bftsmpc: DDS domain " << use.domain << " is in use (" << launcher::describe_use(use)
                << "), trying the next one\n";
    }
  }
  std::cerr << "bftsmpc: --domain-range " << p.domain_lo << ".." << p.domain_hi
            << ": no free DDS domain (every one carries a live bftsmpc run); give another --domain-range\n";
  return {-1, kExitUsage};
}

// ---------------------------------------------------------------------------------------------
// Child processes

struct Child {
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
  double cpu_s = 0.0;  ///< user + system CPU seconds, known once it exited (wait4)
  std::vector<std::string> argv;  // to start it again (--restart-on-failure)
  int restarts = 0;
};

double cpu_seconds(const rusage& ru) {
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

/// The running scenario player, shared with the signal callback (watcher thread): the callback
/// sends it SIGTERM first and gives it kPlayerGrace to write its partial summary; the stage
/// services are stopped by the main thread once the player has exited.
struct PlayerSlot {
  std::mutex mutex;
  std::condition_variable exited_cv;
  pid_t pid = -1;
  bool exited = true;
  bool terminated = false;  // we sent it SIGTERM because of a signal
  std::string conflict;     // non-empty: another run showed up on our domain (DomainGuard)
};
PlayerSlot g_player;

/// DomainGuard's callback (a DDS thread: must not block): remember the other run, stop our player.
void on_domain_conflict(const launcher::DomainUse& use) {
  std::lock_guard<std::mutex> lk(g_player.mutex);
  if (!g_player.conflict.empty()) return;
  g_player.conflict = "another bftsmpc run is on DDS domain " + std::to_string(use.domain) + " too: " +
                      launcher::describe_use(use) + "; this run was stopped (one bftsmpc run per domain: use another --domain)";
  std::cerr << "\nbftsmpc: " << g_player.conflict << "\n";
  if (g_player.pid > 0 && !g_player.exited) ::kill(g_player.pid, SIGTERM);
}

void on_shutdown_signal() {
  std::unique_lock<std::mutex> lk(g_player.mutex);
  if (g_player.pid <= 0 || g_player.exited || g_player.terminated) return;
  ::kill(g_player.pid, SIGTERM);
  g_player.terminated = true;
  if (!g_player.exited_cv.wait_for(lk, kPlayerGrace, [] { return g_player.exited; })) ::kill(g_player.pid, SIGKILL);
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

/// In a forked child: its own process group (a terminal's Ctrl-C reaches the launcher only, which
/// then stops the children in order), dies with the launcher, takes SIGINT/SIGTERM again, reads
/// /dev/null, sends stderr (and stdout when `log_stdout`) to `log_path`, and execs argv.
[[noreturn]] void exec_child(const std::vector<std::string>& argv, const std::string& log_path, bool log_stdout) {
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // the services end with the launcher, even if it is killed
  sigset_t all;
  sigemptyset(&all);
  sigaddset(&all, SIGINT);
  sigaddset(&all, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &all, nullptr);
  if (int in = ::open("/dev/null", O_RDONLY); in >= 0) {
    ::dup2(in, STDIN_FILENO);
    ::close(in);
  }
  int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ::dup2(fd, STDERR_FILENO);
    if (log_stdout) ::dup2(fd, STDOUT_FILENO);
    ::close(fd);
  }
  // Nothing else of ours survives the exec: the launcher's DDS sockets (its domain watcher's
  // unicast and multicast ports) would otherwise stay open in every service.
  ::close_range(3, ~0U, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  ::execv(args[0], args.data());
  std::fprintf(stderr, "exec %s failed: %s\n", args[0], std::strerror(errno));
  _exit(127);
}

/// A stage service: its stdout and stderr go to its log file.
Result<pid_t> spawn(const std::vector<std::string>& argv, const std::string& log_path) {
  pid_t pid = fork();
  if (pid < 0) return make_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) exec_child(argv, log_path, true);
  ::setpgid(pid, pid);  // also here, so that it holds before the child runs
  return pid;
}

/// The scenario child's stdout goes to our stderr (progress), its stderr to its log file.
Result<pid_t> spawn_scenario(const std::vector<std::string>& argv, const std::string& log_path) {
  int saved = ::dup(STDOUT_FILENO);
  ::dup2(STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = fork();
  if (pid == 0) {
    ::close(saved);
    exec_child(argv, log_path, false);
  }
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  if (pid < 0) return make_error(std::string("fork failed: ") + std::strerror(errno));
  ::setpgid(pid, pid);
  return pid;
}

/// Waits for `target` to exit; returns false if another child exited first (then `other` names it).
bool wait_for(Child& target, std::vector<Child*>& all, Child** other) {
  while (!target.exited) {
    int status = 0;
    rusage ru{};
    pid_t p = ::wait4(-1, &status, 0, &ru);
    if (p < 0) {
      if (errno == EINTR) continue;
      return target.exited;
    }
    for (Child* c : all)
      if (c->pid == p) {
        c->exited = true;
        c->status = status;
        c->cpu_s = cpu_seconds(ru);
        if (c != &target && other) {
          *other = c;
          return false;
        }
      }
  }
  return true;
}

/// SIGTERM (unless `signal_first` is false: already sent), then wait `grace`, then SIGKILL.
void stop_child(Child& c, std::chrono::milliseconds grace, bool signal_first = true) {
  if (c.exited || c.pid <= 0) return;
  if (signal_first) ::kill(c.pid, SIGTERM);
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  int status = 0;
  rusage usage{};
  std::thread reaper([&] {
    int st = 0;
    rusage ru{};
    while (::wait4(c.pid, &st, 0, &ru) < 0 && errno == EINTR) {
    }
    std::lock_guard<std::mutex> lk(m);
    status = st;
    usage = ru;
    done = true;
    cv.notify_all();
  });
  {
    std::unique_lock<std::mutex> lk(m);
    if (!cv.wait_for(lk, grace, [&] { return done; })) ::kill(c.pid, SIGKILL);
  }
  reaper.join();
  c.exited = true;
  c.status = status;
  c.cpu_s = cpu_seconds(usage);
}

std::string tail_of(const std::string& path, int lines) {
  std::ifstream in(path);
  std::vector<std::string> all;
  std::string l;
  while (std::getline(in, l)) all.push_back(l);
  std::string s;
  for (std::size_t i = all.size() > static_cast<std::size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i)
    s += "    " + all[i] + "\n";
  return s;
}

Status write_config(const std::string& path, const std::string& service_block, const std::string& body) {
  std::ofstream out(path);
  out << "# written by bftsmpc (the launcher) for this run\n" << service_block << body;
  out.close();
  if (!out) return make_error("cannot write " + path);
  return Ok{};
}

std::string transports_text(const Plan& p) {
  const std::string secured = p.secure_dir.empty() ? "" : " with DDS Security";
  bool same = true;
  for (const auto& [s, t] : p.transport) same = same && t == p.transport.at("scenario");
  if (same) return p.transport.at("scenario") + " (all services)" + secured;
  std::string s;
  for (const auto& [svc, t] : p.transport) s += (s.empty() ? "" : ", ") + svc + "=" + t;
  return "mixed: " + s + secured;
}

class Session {
 public:
  Session(const Plan& p, service::ShutdownWatcher& shutdown, launcher::DomainGuard& guard)
      : p_(p), dir_(p.out), shutdown_(shutdown), guard_(guard) {}

  std::string service_block(const std::string& svc) const {
    std::ostringstream os;
    os << "service:\n  domain_id: " << p_.domain << "\n  transport: " << p_.transport.at(svc)
       << "\n  log_level: " << p_.log_level << "\n  heartbeat_period_s: " << kHeartbeatPeriodS << "\n";
    if (!p_.secure_dir.empty()) {
      const auto f = transport::security_files_in(p_.secure_dir, security_identity(svc));
      os << "  security:\n    identity_ca: " << f.identity_ca << "\n    identity_certificate: " << f.identity_certificate
         << "\n    private_key: " << f.private_key << "\n    permissions_ca: " << f.permissions_ca
         << "\n    governance: " << f.governance << "\n    permissions: " << f.permissions << "\n";
    }
    return os.str();
  }

  /// The run ids of this session, one per run, chosen before the services start: each stage
  /// serves only these (--run-id), so another launcher's run on the same domain is never taken.
  void set_run_ids(std::vector<uint32_t> ids) { run_ids_ = std::move(ids); }

  Status start_services() {
    for (const char* sub : {"/config", "/logs"}) {
      std::error_code ec;
      fs::create_directories(dir_ + sub, ec);
      if (ec) return make_error("cannot create " + dir_ + sub + ": " + ec.message());
    }
    for (const auto& st : {write_config(dir_ + "/config/fusion.yaml", service_block("fusion"),
                                        "fusion:\n  max_pending_steps: 16\n"),
                           write_config(dir_ + "/config/belief.yaml", service_block("belief"),
                                        "belief:\n  method: from_run\n"),
                           write_config(dir_ + "/config/planner.yaml", service_block("planner"),
                                        "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n  solver: {}\n")})
      if (!st) return st;
    for (const auto& s : kStageServices) {
      if (s == "planner" && !p_.evs.empty()) {  // several EVs: one planner per EV
        for (const auto& ev : p_.evs)
          if (auto st = start_stage(s, {1, 1}, ev); !st) return st;
        continue;
      }
      const int n = p_.shards.count(s) ? p_.shards.at(s) : 1;
      for (int k = 1; k <= n; ++k)
        if (auto st = start_stage(s, {k, n}); !st) return st;
    }
    return Ok{};
  }

  /// One stage process: shard `shard` of service `s` (1/1: unsharded), named "fusion" or
  /// "fusion-2of3"; with `ev` the planner of that EV, "planner-ev1" (its log: logs/NAME.log).
  Status start_stage(const std::string& s, const service::Shard& shard, const std::string& ev = "") {
    auto c = std::make_unique<Child>();
    c->name = shard.count == 1 ? s : s + "-" + std::to_string(shard.index) + "of" + std::to_string(shard.count);
    if (!ev.empty()) c->name = s + "-" + ev;
    std::vector<std::string> argv = {p_.exe_dir + "/bftsmpc-" + s, "--config", dir_ + "/config/" + s + ".yaml",
                                     "--domain", std::to_string(p_.domain), "--transport", p_.transport.at(s)};
    if (shard.count > 1) argv.insert(argv.end(), {"--shard", service::to_string(shard)});
    if (!ev.empty()) argv.insert(argv.end(), {"--ev", ev});
    for (uint32_t id : run_ids_) {
      argv.push_back("--run-id");
      argv.push_back(std::to_string(id));
    }
    auto pid = spawn(argv, dir_ + "/logs/" + c->name + ".log");
    if (!pid) return make_error(pid.error().message);
    c->pid = pid.value();
    c->argv = argv;
    guard_.allow_pid(static_cast<uint32_t>(c->pid));
    children_.push_back(std::move(c));
    return Ok{};
  }

  /// One scenario run into `run_dir`; returns its summary (completed, failed or interrupted:
  /// "status" says which).
  json run_one(const std::string& method, const std::string& run_dir, uint32_t run_id) {
    json failure = {{"scenario", p_.scenario_name}, {"method", method}, {"completed", false}, {"status", "failed"}};
    std::error_code ec;
    fs::create_directories(run_dir, ec);
    if (ec) {
      failure["reason"] = "cannot create " + run_dir + ": " + ec.message();
      return failure;
    }
    if (auto st = write_config(
            dir_ + "/config/scenario.yaml", service_block("scenario"),
            "scenario:\n  scenario: " + p_.scenario_path + "\n  method: " + method + "\n  seed: " +
                (p_.seed ? std::to_string(*p_.seed) : std::string("-1")) + "\n  mode: " +
                (p_.realtime ? "realtime" : "lockstep") + "\n  step_timeout_s: " + std::to_string(p_.step_timeout_s) +
                "\n  startup_timeout_s: " + std::to_string(p_.startup_timeout_s) +
                (p_.secure_rejoin_after_s
                     ? "\n  secure_rejoin_after_s: " + std::to_string(*p_.secure_rejoin_after_s)
                     : std::string()) +
                "\n  record: true\n  plots: " + (p_.no_plots ? "false" : "true") + "\n");
        !st) {
      failure["reason"] = st.error().message;
      return failure;
    }
    std::vector<std::string> argv = {p_.exe_dir + "/bftsmpc-scenario", "--config", dir_ + "/config/scenario.yaml",
                                     "--out", run_dir, "--domain", std::to_string(p_.domain), "--transport",
                                     p_.transport.at("scenario"), "--progress", "--run-id", std::to_string(run_id)};
    const std::string log = run_dir == dir_ ? dir_ + "/logs/scenario.log" : dir_ + "/logs/scenario-" + method + ".log";
    Child sc;
    sc.name = "scenario";
    {
      // Checked and registered under the lock the signal callback takes: a signal either finds
      // the player registered (and stops it) or is seen here (and the player is not started).
      std::lock_guard<std::mutex> lk(g_player.mutex);
      if (!g_player.conflict.empty()) {
        failure["reason"] = g_player.conflict;
        return failure;
      }
      if (shutdown_.requested()) return interrupted_before_start(method);
      auto pid = spawn_scenario(argv, log);
      if (!pid) {
        failure["reason"] = pid.error().message;
        return failure;
      }
      sc.pid = pid.value();
      guard_.allow_pid(static_cast<uint32_t>(sc.pid));
      g_player.pid = sc.pid;
      g_player.exited = false;
      g_player.terminated = false;
    }
    std::vector<Child*> all;
    for (auto& c : children_) all.push_back(c.get());
    all.push_back(&sc);
    Child* other = nullptr;
    const auto t_run = std::chrono::steady_clock::now();
    json restarts = json::array();
    bool player_first = wait_for(sc, all, &other);
    while (!player_first && restart(*other, t_run, restarts)) player_first = wait_for(sc, all, &other);
    if (!player_first) {
      std::cerr << "\nbftsmpc: service " << other->name << " ended early (" << describe_status(other->status)
                << "); its log " << dir_ << "/logs/" << other->name << ".log ends with:\n"
                << tail_of(dir_ + "/logs/" + other->name + ".log", 8);
      stop_child(sc, kServiceGrace);
    }
    bool terminated = false;
    std::string conflict;
    {
      std::lock_guard<std::mutex> lk(g_player.mutex);
      g_player.exited = true;
      terminated = g_player.terminated;
      conflict = g_player.conflict;
      g_player.pid = -1;
      g_player.exited_cv.notify_all();
    }
    if (!player_first) {
      failure["reason"] = "service " + other->name + " ended early (" + describe_status(other->status) + ")" +
                          (p_.restart_on_failure ? " after " + std::to_string(other->restarts) + " restarts" : "");
      failure["restarts"] = restarts;
      return failure;
    }
    json s;
    std::ifstream in(run_dir + "/summary.json");
    if (in) {
      try {
        in >> s;
      } catch (const std::exception& e) {
        s = failure;
        s["reason"] = std::string("unreadable summary.json: ") + e.what();
      }
    } else {
      s = failure;
      s["reason"] = "the scenario service wrote no summary (" + describe_status(sc.status) + ")";
    }
    if (!s.is_object()) s = failure;
    if (!conflict.empty()) {
      s["completed"] = false;
      s["status"] = "failed";
      s["reason"] = conflict;
      s["scenario_exit"] = describe_status(sc.status);
      return s;
    }
    const bool completed = s.value("completed", false);
    const bool interrupted = !completed && (terminated || s.value("status", "") == "interrupted" ||
                                            (WIFEXITED(sc.status) && WEXITSTATUS(sc.status) == service::kExitInterrupted));
    s["status"] = completed ? "completed" : interrupted ? "interrupted" : "failed";
    if (!completed && !interrupted)
      std::cerr << "\nbftsmpc: the run failed (" << describe_status(sc.status) << "): " << s.value("reason", "")
                << "\n  scenario log " << log << " ends with:\n"
                << tail_of(log, 8);
    s["scenario_exit"] = describe_status(sc.status);
    s["scenario_cpu_s"] = sc.cpu_s;
    s["restarts"] = restarts;
    return s;
  }

  /// CPU seconds (user + system) of every stage process that exited, by name.
  json cpu_seconds_of_services() const {
    json cpu = json::object();
    for (const auto& c : children_)
      if (c->exited) cpu[c->name] = c->cpu_s;
    return cpu;
  }

  /// --restart-on-failure: starts the ended stage service `c` again (same command line, a new log
  /// DIR/logs/NAME-restartN.log) and records it in `restarts`; false when restarting is off or
  /// `c` has used up kMaxRestarts. The new process receives the run spec (keyed_latest,
  /// transient-local) and the newest inputs of the current step and rejoins the run.
  bool restart(Child& c, std::chrono::steady_clock::time_point t_run, json& restarts) {
    if (!p_.restart_on_failure || c.restarts >= kMaxRestarts) return false;
    ++c.restarts;
    const std::string log = dir_ + "/logs/" + c.name + "-restart" + std::to_string(c.restarts) + ".log";
    auto pid = spawn(c.argv, log);
    if (!pid) {
      std::cerr << "\nbftsmpc: cannot restart service " << c.name << ": " << pid.error().message << "\n";
      return false;
    }
    const std::string ended = describe_status(c.status);
    std::cerr << "\nbftsmpc: service " << c.name << " (pid " << c.pid << ") ended (" << ended << "); restarted it as pid "
              << pid.value() << " (restart " << c.restarts << " of " << kMaxRestarts << ", log " << log << ")\n";
    restarts.push_back({{"service", c.name},
                        {"ended", ended},
                        {"pid", c.pid},
                        {"new_pid", pid.value()},
                        {"at_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_run).count()},
                        {"log", log}});
    c.pid = pid.value();
    c.exited = false;
    c.status = 0;
    guard_.allow_pid(static_cast<uint32_t>(c.pid));
    return true;
  }

  /// SIGTERM to every stage service, then wait (5 s grace, then SIGKILL). Returns their exit states.
  json stop_services() {
    json st = json::object();
    // Signal all first so that their DDS teardowns overlap, then reap each.
    for (auto& c : children_)
      if (!c->exited && c->pid > 0) ::kill(c->pid, SIGTERM);
    for (auto& c : children_) {
      stop_child(*c, kServiceGrace, false);
      st[c->name] = describe_status(c->status);
    }
    return st;
  }

 private:
  json interrupted_before_start(const std::string& method) const {
    return {{"scenario", p_.scenario_name}, {"method", method},  {"completed", false},
            {"status", "interrupted"},      {"steps", 0},
            {"reason", "interrupted before the " + method + " run started"}};
  }

  const Plan& p_;
  std::string dir_;
  service::ShutdownWatcher& shutdown_;
  launcher::DomainGuard& guard_;
  std::vector<std::unique_ptr<Child>> children_;
  std::vector<uint32_t> run_ids_;
};

std::string num(const json& j, const char* key, int prec) {
  if (!j.contains(key) || j[key].is_null()) return "-";
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(prec);
  os << j[key].get<double>();
  return os.str();
}
std::string sub(const json& j, const char* key, const char* k2, int prec) {
  if (!j.contains(key) || !j[key].contains(k2) || j[key][k2].is_null()) return "-";
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(prec);
  os << j[key][k2].get<double>();
  return os.str();
}

void print_summary(const json& s, const Plan& p) {
  const std::string& dir = p.out;
  std::cout << "\nbftsmpc run: " << s.value("scenario", p.scenario_name) << ", method " << s.value("method", "")
            << ", seed " << s.value("seed", 0) << ", " << transports_text(p) << ", " << (p.realtime ? "real-time" : "lockstep")
            << ", DDS domain " << p.domain << "\n";
  if (s.value("status", "") == "interrupted") {
    std::cout << "  INTERRUPTED after " << s.value("steps", 0) << " steps; partial outputs in " << dir << "\n";
    return;
  }
  if (!s.value("completed", false)) {
    std::cout << "  FAILED: " << s.value("reason", "") << "\n";
    return;
  }
  if (s.contains("evs") && s["evs"].is_array()) {  // several EVs: the in-process multi-EV summary
    std::cout << "  result             " << (s.value("total_collisions", 0) == 0 ? "no collision" : "COLLISION") << ", "
              << s["evs"].size() << " EVs, one planner process each; " << s["evs"].front().value("steps", 0)
              << " steps in " << num(s, "wall_s", 2) << " s wall (services ready after " << num(s, "startup_wait_s", 2)
              << " s)\n";
    for (const auto& e : s["evs"])
      std::cout << "  EV " << e.value("id", "") << "  J_sim " << num(e, "j_sim", 1) << ", collisions "
                << e.value("collisions", 0) << ", safety violations " << e.value("safety_violations", 0)
                << ", min distance " << num(e, "min_distance_m", 2) << " m, mean speed " << num(e, "mean_speed_mps", 2)
                << " m/s, degraded steps " << e.value("degraded_steps", 0) << ", solve median "
                << sub(e, "solve_ms", "median", 2) << " ms\n";
    for (const auto& pr : s.value("ev_pairs", json::array())) {
      std::cout << "  EVs " << pr["evs"][0].get<std::string>() << "-" << pr["evs"][1].get<std::string>()
                << "  collisions " << pr.value("collisions", 0) << ", min distance " << num(pr, "min_distance_m", 2)
                << " m, ";
      if (pr["overtaker"].is_null()) std::cout << "no overtake\n";
      else std::cout << pr["overtaker"].get<std::string>() << " ahead from t = " << num(pr, "overtake_time_s", 1) << " s\n";
    }
    std::cout << "  step latency       median " << sub(s, "step_latency_ms", "median", 2) << " ms, p99 "
              << sub(s, "step_latency_ms", "p99", 2) << " ms   (all EVs' commands)\n"
              << "  output             " << dir << "/summary.json, record.jsonl; logs in " << dir << "/logs/\n";
    return;
  }
  std::cout << "  result             " << (s.value("collisions", 0) == 0 ? "no collision" : "COLLISION")
            << (s.value("safety_violations", 0) == 0 ? ", safety distance kept" : ", safety distance violated") << "\n"
            << "  steps              " << s.value("steps", 0) << " in " << num(s, "wall_s", 2)
            << " s wall (services ready after " << num(s, "startup_wait_s", 2) << " s)\n"
            << "  J_sim              " << num(s, "j_sim", 1) << "   (closed-loop cost, eq. 11; lower is better)\n"
            << "  collisions         " << s.value("collisions", 0) << "\n"
            << "  safety violations  " << s.value("safety_violations", 0) << " steps   (min safety value "
            << num(s, "min_safety_value", 3) << ", < 1 = inside the nominal safety ellipse)\n"
            << "  min distance       " << num(s, "min_distance_m", 2) << " m\n"
            << "  mean speed         " << num(s, "mean_speed_mps", 2) << " m/s   (progress " << num(s, "progress_m", 1)
            << " m)\n"
            << "  degraded steps     " << s.value("degraded_steps", 0)
            << "   (plans that could not meet every constraint)\n"
            << "  solve time         median " << sub(s, "solve_ms", "median", 2) << " ms, p99 "
            << sub(s, "solve_ms", "p99", 2) << " ms, max " << sub(s, "solve_ms", "max", 2) << " ms\n"
            << "  step latency       median " << sub(s, "step_latency_ms", "median", 2) << " ms, p99 "
            << sub(s, "step_latency_ms", "p99", 2) << " ms   (DDS overhead median "
            << sub(s, "dds_overhead_ms", "median", 2) << " ms)\n";
  if (auto r = scenario::summary_from_json(s); r.ok() && r->goal)
    std::cout << "  goal               " << scenario::describe_goal(*r->goal) << "\n";
  if (p.realtime)
    std::cout << "  reused commands    " << s.value("reused_commands", 0) << "   (planner late)\n"
              << "  emergency braking  " << s.value("emergency_commands", 0) << " steps   (no command for "
              << "emergency_after_s)\n";
  if (s.contains("restarts") && !s["restarts"].empty()) {
    std::cout << "  restarts          ";
    for (const auto& r : s["restarts"]) std::cout << " " << r.value("service", "") << " (" << r.value("ended", "") << ")";
    std::cout << "\n";
  }
  std::cout << "  output             " << dir << "/summary.json, record.jsonl"
            << (p.no_plots ? "" : ", *.png") << "; logs in " << dir << "/logs/\n";
}


bool write_json(const std::string& path, const json& j) {
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  out.close();
  if (!out) std::cerr << "bftsmpc: cannot write " << path << "\n";
  return static_cast<bool>(out);
}

/// "interrupted at step k" from the player's interrupted summary.
std::string interrupted_text(const json& s) {
  if (s.contains("interrupted_at_step") && s["interrupted_at_step"].is_number_integer())
    return "interrupted at step " + std::to_string(s["interrupted_at_step"].get<int64_t>());
  if (s.value("reason", "").rfind("interrupted before", 0) == 0) return s.value("reason", "");
  return "interrupted (the scenario player's summary names no step)";
}

int do_run(const Options& o, const std::vector<std::string>& methods, bool compare,
           service::ShutdownWatcher& shutdown) {
  const auto t0 = std::chrono::steady_clock::now();
  // 1. Every flag and the scenario file.
  auto validated = validate(o, methods, compare);
  if (!validated) {
    print_error_lines(validated.error().message);
    return kExitUsage;
  }
  Plan plan = validated.value();
  if (auto st = find_executables(plan); !st) {
    std::cerr << "bftsmpc: " << st.error().message << "\n";
    return kExitFailed;
  }
  // 2. The output directory: created, writable, nothing foreign in it (removal comes after the
  //    domain check, so that a refused run leaves an earlier run's outputs alone).
  std::vector<std::string> all_methods;
  for (auto m : belief::all_risk_methods()) all_methods.emplace_back(belief::to_string(m));
  auto out = launcher::prepare_output_dir(plan.out, all_methods);
  if (!out) {
    std::cerr << "bftsmpc: " << out.error().message << "\n";
    return kExitUsage;
  }
  // 3. The DDS domain: free of other runs.
  const auto tp = std::chrono::steady_clock::now();
  const DomainChoice choice = choose_domain(plan);
  if (choice.domain < 0) return choice.exit_code;
  plan.domain = choice.domain;
  const double probe_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tp).count();
  if (shutdown.requested()) {
    std::cerr << "bftsmpc: interrupted before the run started\n";
    return kExitSignalled;
  }
  if (!out->stale.empty()) {
    if (auto st = launcher::remove_stale_outputs(out.value()); !st) {
      std::cerr << "bftsmpc: " << st.error().message << "\n";
      return kExitFailed;
    }
    std::string list;
    for (const auto& e : out->stale) list += (list.empty() ? "" : ", ") + e;
    std::cerr << "bftsmpc: removed an earlier run's outputs from " << plan.out << ": " << list << "\n";
  }

  // Keeps watching the domain during the run (what the probe window may have missed).
  auto guard = launcher::DomainGuard::start(transport::parse_backend(plan.transport.at("scenario")).value(),
                                            plan.domain, on_domain_conflict);
  if (!guard) {
    std::cerr << "bftsmpc: " << guard.error().message << "\n";
    return kExitFailed;
  }
  std::cerr << "bftsmpc: " << plan.scenario_name << " on DDS domain " << plan.domain << ", " << transports_text(plan)
            << "; starting the services\n";
  Session session(plan, shutdown, *guard.value());
  // Random run ids (never 0): two launchers on one domain must not pick the same ones.
  std::vector<uint32_t> run_ids;
  {
    std::random_device rd;
    while (run_ids.size() < methods.size()) {
      const uint32_t id = rd();
      if (id != 0 && std::find(run_ids.begin(), run_ids.end(), id) == run_ids.end()) run_ids.push_back(id);
    }
  }
  session.set_run_ids(run_ids);
  if (auto st = session.start_services(); !st) {
    std::cerr << "bftsmpc: " << st.error().message << "\n";
    session.stop_services();
    return kExitFailed;
  }
  std::vector<json> runs;
  std::vector<std::string> run_dirs;
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const std::string& m = methods[i];
    const std::string run_dir = compare ? plan.out + "/" + m : plan.out;
    if (!shutdown.requested()) std::cerr << "bftsmpc: running " << plan.scenario_name << " / " << m << "\n";
    const auto tr = std::chrono::steady_clock::now();
    json s = session.run_one(m, run_dir, run_ids[i]);
    s["run_wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count();
    runs.push_back(s);
    run_dirs.push_back(run_dir);
    if (s["status"] != "completed") break;
  }
  // The player has exited (or never started): now the stage services.
  json exits = session.stop_services();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool interrupted = !runs.empty() && runs.back()["status"] == "interrupted";
  bool all_ok = runs.size() == methods.size();
  for (auto& s : runs) all_ok = all_ok && s["status"] == "completed";
  if (interrupted) std::cerr << "\nbftsmpc: " << interrupted_text(runs.back()) << "\n";
  const int code = all_ok ? kExitOk : interrupted ? kExitSignalled : kExitFailed;
  if (!compare) {
    json s = runs.front();
    s["wall_s"] = wall;  // the whole run: start-up, run, shutdown
    s["domain_check_s"] = probe_s;
    s["transports"] = plan.transport;
    s["shards"] = plan.shards;
    s["dds_security"] = !plan.secure_dir.empty();
    s["service_exits"] = exits;
    s["service_cpu_s"] = session.cpu_seconds_of_services();
    if (!write_json(plan.out + "/summary.json", s)) return kExitFailed;
    print_summary(s, plan);
    return code;
  }
  json all = {{"scenario", plan.scenario_name},
              {"status", all_ok ? "completed" : interrupted ? "interrupted" : "failed"},
              {"runs", runs},
              {"transports", plan.transport},
              {"shards", plan.shards},
              {"dds_security", !plan.secure_dir.empty()},
              {"wall_s", wall},
              {"domain_check_s", probe_s},
              {"service_exits", exits}};
  if (!write_json(plan.out + "/comparison.json", all)) return kExitFailed;
  if (!plan.no_plots && all_ok) {
    if (auto st = service::make_plots(run_dirs, plan.out); !st) std::cerr << "bftsmpc: " << st.error().message << "\n";
  }
  char line[512];
  std::cout << "\nbftsmpc compare: " << plan.scenario_name << ", seed "
            << (runs.empty() ? 0 : runs.front().value("seed", 0)) << ", " << transports_text(plan) << "\n";
  std::snprintf(line, sizeof line, "%-22s %10s %5s %5s %8s %8s %8s %5s %9s %9s\n", "method", "J_sim", "coll", "viol",
                "min_h", "min_d_m", "v_mean", "degr", "solve_md", "latency");
  std::cout << line;
  for (const auto& s : runs) {
    if (s["status"] != "completed") {
      std::cout << s.value("method", "") << ": "
                << (s["status"] == "interrupted" ? interrupted_text(s) : "FAILED: " + s.value("reason", "")) << "\n";
      continue;
    }
    if (s.contains("evs") && s["evs"].is_array()) {  // several EVs: one row per EV, then the EV pairs
      for (const auto& e : s["evs"]) {
        std::snprintf(line, sizeof line, "%-22s %10s %5d %5d %8s %8s %8s %5d %9s %9s\n",
                      (s.value("method", "") + " " + e.value("id", "")).c_str(), num(e, "j_sim", 1).c_str(),
                      e.value("collisions", 0), e.value("safety_violations", 0), "-", num(e, "min_distance_m", 2).c_str(),
                      num(e, "mean_speed_mps", 2).c_str(), e.value("degraded_steps", 0),
                      sub(e, "solve_ms", "median", 2).c_str(), sub(s, "step_latency_ms", "median", 2).c_str());
        std::cout << line;
      }
      for (const auto& pr : s.value("ev_pairs", json::array()))
        std::cout << "  EVs " << pr["evs"][0].get<std::string>() << "-" << pr["evs"][1].get<std::string>()
                  << ": collisions " << pr.value("collisions", 0) << ", min distance " << num(pr, "min_distance_m", 2)
                  << " m\n";
      continue;
    }
    std::snprintf(line, sizeof line, "%-22s %10s %5d %5d %8s %8s %8s %5d %9s %9s\n", s.value("method", "").c_str(),
                  num(s, "j_sim", 1).c_str(), s.value("collisions", 0), s.value("safety_violations", 0),
                  num(s, "min_safety_value", 3).c_str(), num(s, "min_distance_m", 2).c_str(),
                  num(s, "mean_speed_mps", 2).c_str(), s.value("degraded_steps", 0),
                  sub(s, "solve_ms", "median", 2).c_str(), sub(s, "step_latency_ms", "median", 2).c_str());
    std::cout << line;
    if (auto r = scenario::summary_from_json(s); r.ok() && r->goal)
      std::cout << "  goal: " << scenario::describe_goal(*r->goal) << "\n";
  }
  std::cout << "  (J_sim: closed-loop cost, eq. 11; coll/viol: steps with a collision / inside the nominal safety "
               "ellipse; ms medians)\n  "
            << wall << " s wall in total; " << plan.out << "/comparison.json\n";
  return code;
}

struct DomainsOptions {
  std::string range = "0..101";
  std::string transport;
};

/// `bftsmpc domains`: which domains of the range carry a live bftsmpc run.
int do_domains(const DomainsOptions& o, const service::ShutdownWatcher& shutdown) {
  std::vector<std::string> errors;
  auto range = parse_range(o.range);
  if (!range)
    errors.push_back("--range " + quoted(o.range) + ": expected LO..HI with " + range_text() + " and LO <= HI");
  std::optional<std::string> cli;
  if (!o.transport.empty()) cli = o.transport;
  auto backend = transport::resolve_backend(cli);
  if (!backend) errors.push_back(backend.error().message);
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "bftsmpc: " << e << "\n";
    return kExitUsage;
  }
  std::vector<int> domains;
  for (int d = range->first; d <= range->second; ++d) domains.push_back(d);
  int busy = 0;
  for (std::size_t i = 0; i < domains.size(); i += kListBatch) {
    if (shutdown.requested()) return kExitSignalled;
    std::vector<int> batch(domains.begin() + static_cast<std::ptrdiff_t>(i),
                           domains.begin() + static_cast<std::ptrdiff_t>(std::min(domains.size(), i + kListBatch)));
    auto r = launcher::probe_domains(backend.value(), batch, kProbeWindow);
    if (!r) {
      std::cerr << "bftsmpc: " << r.error().message << "\n";
      return kExitFailed;
    }
    for (const auto& use : r.value())
      if (use.busy()) {
        ++busy;
        std::cout << "domain " << use.domain << ": in use: " << launcher::describe_use(use) << "\n";
      }
  }
  std::cout << domains.size() - static_cast<std::size_t>(busy) << " of " << domains.size() << " domains in "
            << range->first << ".." << range->second << " free (" << transport::to_string(backend.value()) << ")\n";
  return kExitOk;
}

/// `bftsmpc campaign` as typed.
struct CampaignCli {
  std::vector<std::string> scenarios;
  scenario::CampaignArgs args;
  std::string methods;  // comma-separated; empty: all five
  std::string jobs;     // empty: 2 (local), 1 per array task (slurm)
  std::string out;      // empty: out/campaign-NAME-NAME...
  std::string backend = "local";  // local | slurm
  std::string partition;          // slurm: empty = the cluster's default
  std::string tasks = "10";       // slurm: array tasks
  bool wait = false;              // slurm: wait for the array and merge here
  bool seeds_given = false;
};

/// `bftsmpc campaign merge|task|resubmit DIR` (the Slurm backend's steps) as typed.
struct CampaignStepCli {
  std::string dir;
  std::string task;   // task: the array index
  std::string tasks;  // resubmit: comma-separated indices; empty = every task with missing runs
  bool wait = false;
};

scenario::CampaignOptions local_campaign_options(int jobs, const std::string& worker,
                                                 const service::ShutdownWatcher& shutdown) {
  scenario::CampaignOptions o;
  o.jobs = jobs;
  o.worker_argv = {worker, "worker"};
  o.stop_requested = [&shutdown] { return shutdown.requested(); };
  o.progress = &std::cerr;
  o.progress_bar = ::isatty(2) != 0;
  return o;
}

/// `bftsmpc campaign`: runs in-process in worker processes (no DDS, no services).
int do_campaign(CampaignCli c, const service::ShutdownWatcher& shutdown) {
  std::vector<std::string> errors;
  for (const auto& name : c.scenarios) {
    if (auto p = service::resolve_scenario(name))
      c.args.scenario_files.push_back(p.value());
    else
      errors.push_back(p.error().message);
  }
  std::stringstream ms(c.methods);
  for (std::string m; std::getline(ms, m, ',');) c.args.methods.push_back(m);
  if (!c.methods.empty() && c.methods.back() == ',') c.args.methods.push_back("");
  if (!c.seeds_given) errors.push_back("--seeds is required");
  const bool slurm = c.backend == "slurm";
  if (!slurm && c.backend != "local") errors.push_back("--backend '" + c.backend + "': expected local or slurm");
  if (c.jobs.empty()) c.jobs = slurm ? "1" : "2";
  const auto jobs = parse_integer(c.jobs, 1, 64);
  if (!jobs) errors.push_back("--jobs '" + c.jobs + "': expected a whole number of worker processes in 1..64");
  const auto tasks = parse_integer(c.tasks, 1, scenario::kSlurmMaxTasks);
  if (!tasks)
    errors.push_back("--tasks '" + c.tasks + "': expected a whole number of array tasks in 1.." +
                     std::to_string(scenario::kSlurmMaxTasks));
  if (!slurm && (!c.partition.empty() || c.wait))
    errors.push_back("--partition and --wait need --backend slurm");
  auto spec = scenario::make_campaign_spec(c.args);
  if (!spec) errors.push_back(spec.error().message);
  const std::string worker = service::executable_dir() + "/bftsmpc-sim";
  if (::access(worker.c_str(), X_OK) != 0) errors.push_back(worker + ": the worker program is missing (build bftsmpc-sim)");
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "bftsmpc campaign: " << e << "\n";
    return kExitUsage;
  }
  std::string out = c.out;
  if (out.empty()) {
    out = "out/campaign";
    for (const auto& s : spec->scenarios) out += "-" + s.name;
  }
  if (slurm) {
    scenario::SlurmSettings st;
    st.launcher = service::executable_dir() + "/bftsmpc";
    st.workdir = std::filesystem::current_path().string();
    st.partition = c.partition;
    st.tasks = static_cast<int>(*tasks);
    st.jobs_per_task = static_cast<int>(*jobs);
    st.wait = c.wait;
    st.stop_requested = [&shutdown] { return shutdown.requested(); };
    return scenario::slurm_campaign_command("bftsmpc campaign", c.args, spec.value(), out, st, std::cout, std::cerr);
  }
  const auto o = local_campaign_options(static_cast<int>(*jobs), worker, shutdown);
  return scenario::campaign_command("bftsmpc campaign", spec.value(), out, o, std::cout, std::cerr);
}

/// `bftsmpc campaign task DIR K`: one array task of a Slurm campaign (run by task.sh).
int do_campaign_task(const CampaignStepCli& c, const service::ShutdownWatcher& shutdown) {
  const auto k = parse_integer(c.task, 0, scenario::kSlurmMaxTasks);
  if (!k) {
    std::cerr << "bftsmpc campaign task: task '" << c.task << "': expected an array index in 0.."
              << scenario::kSlurmMaxTasks << "\n";
    return kExitUsage;
  }
  auto o = local_campaign_options(1, service::executable_dir() + "/bftsmpc-sim", shutdown);
  o.progress_bar = false;
  return scenario::slurm_task_command("bftsmpc campaign task", c.dir, static_cast<int>(*k), o, std::cout, std::cerr);
}

/// `bftsmpc campaign resubmit DIR [--tasks K,...] [--wait]`.
int do_campaign_resubmit(const CampaignStepCli& c, const service::ShutdownWatcher& shutdown) {
  std::vector<int> tasks;
  std::stringstream ts(c.tasks);
  for (std::string t; std::getline(ts, t, ',');) {
    const auto k = parse_integer(t, 0, scenario::kSlurmMaxTasks);
    if (!k) {
      std::cerr << "bftsmpc campaign resubmit: --tasks '" << t << "': expected an array index in 0.."
                << scenario::kSlurmMaxTasks << "\n";
      return kExitUsage;
    }
    tasks.push_back(static_cast<int>(*k));
  }
  return scenario::slurm_resubmit_command("bftsmpc campaign resubmit", c.dir, tasks, c.wait,
                                          [&shutdown] { return shutdown.requested(); }, std::cout, std::cerr);
}

void add_common(CLI::App* cmd, Options& o) {
  cmd->add_option("scenario", o.scenario, "built-in scenario name (highway, intersection) or a file")->required();
  cmd->add_option("--transport", o.transport, "fastdds | cyclonedds for every service (default: $BFTSMPC_TRANSPORT, "
                                              "then fastdds)");
  cmd->add_option("--transport-of", o.transport_of,
                  "SERVICE=BACKEND: one service on another backend (SERVICE: scenario, fusion, belief, planner); "
                  "repeatable");
  cmd->add_option("--seed", o.seed, "random seed, 0..2^63-1 (default: the scenario's)");
  cmd->add_option("--out", o.out, "output directory (default: out/SCENARIO-METHOD); an earlier run's outputs in it "
                                  "are replaced, anything else in it refuses the run");
  cmd->add_flag("--realtime", o.realtime, "real-time mode: 5 Hz wall clock, a late planner's command is reused");
  cmd->add_option("--domain", o.domain, "DDS domain id " + range_text() +
                                            "; refused if another bftsmpc run is live there (default: a free one "
                                            "of --domain-range)");
  cmd->add_option("--domain-range", o.domain_range, "LO..HI: where the free domain is looked for")
      ->capture_default_str();
  cmd->add_flag("--no-plots", o.no_plots, "do not make the plots");
  cmd->add_option("--log-level", o.log_level, "services' log level: trace, debug, info, warn, error, critical, off "
                                              "(logs in DIR/logs/)")
      ->capture_default_str();
  cmd->add_option("--fusion-shards", o.fusion_shards,
                  "perception_fusion processes, 1..64, each serving the TPs of its shard (default 1)");
  cmd->add_option("--belief-shards", o.belief_shards,
                  "belief processes, 1..64, each serving the TPs of its shard (default 1)");
  cmd->add_option("--step-timeout", o.step_timeout, "lockstep: seconds to wait for a step's command, 0.01..3600")
      ->capture_default_str();
  cmd->add_flag("--restart-on-failure", o.restart_on_failure,
                "start a stage service that dies again (up to 3 times each) and go on with the run; off: the run "
                "fails naming the service");
  cmd->add_option("--secure", o.secure, "DIR: DDS Security (authenticated, encrypted, access-controlled) with the "
                                        "CA, identities and signed documents that scripts/make_security.sh DIR makes");
  cmd->add_option("--secure-rejoin-after", o.secure_rejoin_after,
                  "S: with --secure, a stage still silent S seconds into the start-up makes the player re-create its "
                  "participant, so every authentication handshake starts again (default 10; 0: never)");
}

int launcher_main(int argc, char** argv) {
  // First, before any thread or DDS participant: SIGINT/SIGTERM go to the watcher thread only.
  service::ShutdownWatcher shutdown;
  const auto signal_scope = shutdown.on_signal([](int) { on_shutdown_signal(); });
  CLI::App app{"bftsmpc: run the belief-function SMPC scenarios as four DDS services"};
  app.require_subcommand(1);
  Options run_o, cmp_o;
  DomainsOptions dom_o;
  auto* run = app.add_subcommand("run", "run one scenario with one method");
  add_common(run, run_o);
  run->add_option("--method", run_o.method,
                  "most_likely | all | probability | inverse_plausibility | tightening")->capture_default_str();
  auto* cmp = app.add_subcommand("compare", "run all five methods and print the paper-style table");
  add_common(cmp, cmp_o);
  const record::Commands bag_commands(app);  // record, replay (tools/record)
  auto* dom = app.add_subcommand("domains", "list the DDS domains that carry a live bftsmpc run");
  dom->add_option("--range", dom_o.range, "LO..HI: the domains to look at")->capture_default_str();
  dom->add_option("--transport", dom_o.transport, "fastdds | cyclonedds (default: $BFTSMPC_TRANSPORT, then fastdds)");
  CampaignCli camp_o;
  auto* camp = app.add_subcommand("campaign", "every (scenario, size law, seed, method) run in-process in parallel "
                                              "worker processes, resumable, with confidence intervals "
                                              "(docs/campaign.md)");
  camp->add_option("scenario", camp_o.scenarios, "built-in scenario names or files");
  camp->add_option("--seeds", camp_o.args.seeds, "number of seeds, 1..100000 (required)")
      ->each([&camp_o](const std::string&) { camp_o.seeds_given = true; });
  camp->add_option("--first-seed", camp_o.args.first_seed, "first seed")->capture_default_str();
  camp->add_option("--methods", camp_o.methods, "comma-separated methods (default: all five)");
  camp->add_option("--size-law", camp_o.args.size_law,
                   "confidence_region | linearized_gaussian | both (default: each scenario's)");
  camp->add_option("--vary", camp_o.args.vary_files, "vary file (scenarios/NAME.vary.yaml), one per scenario; "
                                                     "repeatable");
  camp->add_option("--jobs", camp_o.jobs, "worker processes, 1..64")->capture_default_str();
  camp->add_option("--out", camp_o.out, "campaign directory (default: out/campaign-NAME...); re-running the same "
                                        "command continues it, a different campaign there is refused");
  camp->add_option("--backend", camp_o.backend, "local | slurm: worker processes here, or a Slurm job array")
      ->capture_default_str();
  camp->add_option("--partition", camp_o.partition, "slurm: the partition (default: the cluster's)");
  camp->add_option("--tasks", camp_o.tasks, "slurm: array tasks, 1..1000 (at most the runs)")->capture_default_str();
  camp->add_flag("--wait", camp_o.wait, "slurm: wait for the tasks and merge here (else a dependent merge job)");
  CampaignStepCli merge_o, task_o, resub_o;
  auto* merge = camp->add_subcommand("merge", "Slurm campaign: gather the tasks' runs into DIR/runs.jsonl and "
                                              "campaign.json; list failed tasks");
  merge->add_option("dir", merge_o.dir, "the campaign directory")->required();
  auto* task = camp->add_subcommand("task", "Slurm campaign: run array task K (what the array job runs)");
  task->add_option("dir", task_o.dir, "the campaign directory")->required();
  task->add_option("task", task_o.task, "the array index")->required();
  auto* resub = camp->add_subcommand("resubmit", "Slurm campaign: submit failed tasks again, alone");
  resub->add_option("dir", resub_o.dir, "the campaign directory")->required();
  resub->add_option("--tasks", resub_o.tasks, "comma-separated task indices (default: every task with missing runs)");
  resub->add_flag("--wait", resub_o.wait, "wait for the tasks and merge here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help (CLI11 code 0) prints the help; every other parse error is a bad command line:
    // exit 2, not CLI11's own codes (104-109...).
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "bftsmpc: " << e.what() << "\nRun with --help for more information.\n";
    return kExitUsage;
  }
  if (auto rc = bag_commands.dispatch(shutdown)) return *rc;
  if (*dom) return do_domains(dom_o, shutdown);
  if (*merge) return scenario::slurm_merge_command("bftsmpc campaign merge", merge_o.dir, std::cout, std::cerr);
  if (*task) return do_campaign_task(task_o, shutdown);
  if (*resub) return do_campaign_resubmit(resub_o, shutdown);
  if (*camp) return do_campaign(camp_o, shutdown);
  if (*run) return do_run(run_o, {run_o.method}, false, shutdown);
  std::vector<std::string> methods;
  for (auto m : belief::all_risk_methods()) methods.emplace_back(belief::to_string(m));
  return do_run(cmp_o, methods, true, shutdown);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return launcher_main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "bftsmpc: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "bftsmpc: internal error (unknown exception)\n";
  }
  return kExitFailed;
}
