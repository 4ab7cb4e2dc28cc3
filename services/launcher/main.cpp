// bftsmpc: the launcher. Starts the four service processes on a private DDS domain, runs a scenario
// (lockstep by default), shuts the services down, prints a summary and writes DIR/summary.json.
//
//   bftsmpc run SCENARIO [--method M] [--transport fastdds|cyclonedds] [--transport-of SVC=T]...
//                        [--seed N] [--out DIR] [--realtime] [--domain N] [--no-plots]
//   bftsmpc compare SCENARIO [--transport T] [--transport-of SVC=T]... [--seed N] [--out DIR] ...
//
// SCENARIO is a built-in name (highway, intersection) or a path. SVC is scenario, fusion, belief
// or planner. Exit code: 0 when every run completed, 1 otherwise, 2 on a bad command line.

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <random>
#include <thread>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/service/paths.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace fs = std::filesystem;
using namespace bftsmpc;
using nlohmann::json;

namespace {

const std::vector<std::string> kStageServices = {"fusion", "belief", "planner"};

struct Options {
  std::string scenario;
  std::string method = "inverse_plausibility";
  std::string transport;  // empty: $BFTSMPC_TRANSPORT, then fastdds
  std::vector<std::string> transport_of;
  std::optional<uint64_t> seed;
  std::string out;
  bool realtime = false;
  std::optional<int> domain;
  bool no_plots = false;
  std::string log_level = "info";
  double step_timeout_s = 10.0;
  double startup_timeout_s = 30.0;
  double run_timeout_s = 600.0;
};

struct Child {
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
};

std::mutex g_children_mutex;
std::vector<Child*> g_children;

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

/// In a forked child: dies with the launcher, takes SIGINT/SIGTERM again, sends stderr (and
/// stdout when `log_stdout`) to `log_path`, and execs argv. Never returns.
[[noreturn]] void exec_child(const std::vector<std::string>& argv, const std::string& log_path, bool log_stdout) {
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // the services end with the launcher, even if it is killed
  sigset_t all;
  sigemptyset(&all);
  sigaddset(&all, SIGINT);
  sigaddset(&all, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &all, nullptr);
  int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ::dup2(fd, STDERR_FILENO);
    if (log_stdout) ::dup2(fd, STDOUT_FILENO);
    ::close(fd);
  }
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
  return pid;
}

/// Waits for `target` to exit; returns false if another child exited first (then `other` names it).
bool wait_for(Child& target, std::vector<Child*>& all, Child** other) {
  while (!target.exited) {
    int status = 0;
    pid_t p = ::waitpid(-1, &status, 0);
    if (p < 0) {
      if (errno == EINTR) continue;
      return target.exited;
    }
    for (Child* c : all)
      if (c->pid == p) {
        c->exited = true;
        c->status = status;
        if (c != &target && other) {
          *other = c;
          return false;
        }
      }
  }
  return true;
}

void stop_child(Child& c, std::chrono::milliseconds grace) {
  if (c.exited || c.pid <= 0) return;
  ::kill(c.pid, SIGTERM);
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  int status = 0;
  std::thread reaper([&] {
    int st = 0;
    while (::waitpid(c.pid, &st, 0) < 0 && errno == EINTR) {
    }
    std::lock_guard<std::mutex> lk(m);
    status = st;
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

void write_config(const std::string& path, const std::string& service_block, const std::string& body) {
  std::ofstream(path) << "# written by bftsmpc (the launcher) for this run\n" << service_block << body;
}

struct Plan {
  std::string exe_dir;
  std::string scenario_path;
  std::string scenario_name;
  int domain = 0;
  std::map<std::string, std::string> transport;  // service -> backend
};

Result<Plan> make_plan(const Options& o) {
  Plan p;
  p.exe_dir = service::executable_dir();
  auto sp = service::resolve_scenario(o.scenario);
  if (!sp) return make_error(sp.error().message);
  p.scenario_path = sp.value();
  p.scenario_name = fs::path(p.scenario_path).stem().string();
  p.domain = o.domain ? *o.domain : 10 + static_cast<int>(::getpid() % 30);
  std::optional<std::string> cli;
  if (!o.transport.empty()) cli = o.transport;
  auto b = transport::resolve_backend(cli);
  if (!b) return make_error(b.error().message);
  for (const auto& s : {"scenario", "fusion", "belief", "planner"}) p.transport[s] = std::string(transport::to_string(*b));
  for (const auto& spec : o.transport_of) {
    auto eq = spec.find('=');
    std::string svc = spec.substr(0, eq);
    if (svc == "perception_fusion") svc = "fusion";
    if (eq == std::string::npos || !p.transport.count(svc))
      return make_error("--transport-of '" + spec + "': expected SERVICE=BACKEND with SERVICE one of scenario, fusion, "
                        "belief, planner");
    auto bb = transport::parse_backend(spec.substr(eq + 1));
    if (!bb) return make_error("--transport-of '" + spec + "': " + bb.error().message);
    p.transport[svc] = std::string(transport::to_string(*bb));
  }
  for (const auto& s : {"scenario", "fusion", "belief", "planner"}) {
    std::error_code ec;
    if (!fs::exists(fs::path(p.exe_dir) / ("bftsmpc-" + std::string(s)), ec))
      return make_error("service executable " + (fs::path(p.exe_dir) / ("bftsmpc-" + std::string(s))).string() +
                        " not found (build all targets)");
  }
  return p;
}

std::string transports_text(const Plan& p) {
  bool same = true;
  for (const auto& [s, t] : p.transport) same = same && t == p.transport.at("scenario");
  if (same) return p.transport.at("scenario") + " (all services)";
  std::string s;
  for (const auto& [svc, t] : p.transport) s += (s.empty() ? "" : ", ") + svc + "=" + t;
  return "mixed: " + s;
}

class Session {
 public:
  Session(const Options& o, const Plan& p, std::string dir) : o_(o), p_(p), dir_(std::move(dir)) {}

  std::string service_block(const std::string& svc) const {
    std::ostringstream os;
    os << "service:\n  domain_id: " << p_.domain << "\n  transport: " << p_.transport.at(svc)
       << "\n  log_level: " << o_.log_level << "\n  heartbeat_period_s: 0.5\n";
    return os.str();
  }

  /// The run ids of this session, one per run, chosen before the services start: each stage
  /// serves only these (--run-id), so another launcher's run on the same domain is never taken.
  void set_run_ids(std::vector<uint32_t> ids) { run_ids_ = std::move(ids); }

  Status start_services() {
    fs::create_directories(dir_ + "/config");
    fs::create_directories(dir_ + "/logs");
    write_config(dir_ + "/config/fusion.yaml", service_block("fusion"), "fusion:\n  max_pending_steps: 16\n");
    write_config(dir_ + "/config/belief.yaml", service_block("belief"), "belief:\n  method: from_run\n");
    write_config(dir_ + "/config/planner.yaml", service_block("planner"),
                 "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n  solver: {}\n");
    for (const auto& s : kStageServices) {
      auto c = std::make_unique<Child>();
      c->name = s;
      std::vector<std::string> argv = {p_.exe_dir + "/bftsmpc-" + s, "--config", dir_ + "/config/" + s + ".yaml",
                                       "--domain", std::to_string(p_.domain), "--transport", p_.transport.at(s)};
      for (uint32_t id : run_ids_) {
        argv.push_back("--run-id");
        argv.push_back(std::to_string(id));
      }
      auto pid = spawn(argv, dir_ + "/logs/" + s + ".log");
      if (!pid) return make_error(pid.error().message);
      c->pid = pid.value();
      register_child(c.get());
      children_.push_back(std::move(c));
    }
    return Ok{};
  }

  /// One scenario run into `run_dir`; returns its summary (completed or not).
  json run_one(const std::string& method, const std::string& run_dir, uint32_t run_id) {
    fs::create_directories(run_dir);
    write_config(dir_ + "/config/scenario.yaml", service_block("scenario"),
                 "scenario:\n  scenario: " + p_.scenario_path + "\n  method: " + method + "\n  seed: " +
                     (o_.seed ? std::to_string(*o_.seed) : std::string("-1")) + "\n  mode: " +
                     (o_.realtime ? "realtime" : "lockstep") + "\n  step_timeout_s: " + std::to_string(o_.step_timeout_s) +
                     "\n  startup_timeout_s: " + std::to_string(o_.startup_timeout_s) + "\n  record: true\n  plots: " +
                     (o_.no_plots ? "false" : "true") + "\n");
    std::vector<std::string> argv = {p_.exe_dir + "/bftsmpc-scenario", "--config", dir_ + "/config/scenario.yaml",
                                     "--out", run_dir, "--domain", std::to_string(p_.domain), "--transport",
                                     p_.transport.at("scenario"), "--progress", "--run-id", std::to_string(run_id)};
    const std::string log = run_dir == dir_ ? dir_ + "/logs/scenario.log" : dir_ + "/logs/scenario-" + method + ".log";
    Child sc;
    sc.name = "scenario";
    json failure = {{"scenario", p_.scenario_name}, {"method", method}, {"completed", false}};
    auto pid = spawn_scenario(argv, log);
    if (!pid) {
      failure["reason"] = pid.error().message;
      return failure;
    }
    sc.pid = pid.value();
    register_child(&sc);
    std::vector<Child*> all;
    for (auto& c : children_) all.push_back(c.get());
    all.push_back(&sc);
    Child* other = nullptr;
    if (!wait_for(sc, all, &other)) {
      std::cerr << "\nbftsmpc: service " << other->name << " ended early (" << describe_status(other->status)
                << "); its log " << dir_ << "/logs/" << other->name << ".log ends with:\n"
                << tail_of(dir_ + "/logs/" + other->name + ".log", 8);
      stop_child(sc, std::chrono::milliseconds(5000));
      failure["reason"] = "service " + other->name + " ended early (" + describe_status(other->status) + ")";
      unregister_child(&sc);
      return failure;
    }
    unregister_child(&sc);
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
    if (!s.value("completed", false))
      std::cerr << "\nbftsmpc: the run failed (" << describe_status(sc.status) << "): " << s.value("reason", "")
                << "\n  scenario log " << log << " ends with:\n"
                << tail_of(log, 8);
    s["scenario_exit"] = describe_status(sc.status);
    return s;
  }

  /// SIGTERM to every stage service, then wait (5 s grace, then SIGKILL). Returns their exit states.
  json stop_services() {
    json st;
    // Signal all first so that their DDS teardowns overlap, then reap each.
    for (auto& c : children_)
      if (!c->exited && c->pid > 0) ::kill(c->pid, SIGTERM);
    for (auto& c : children_) {
      stop_child(*c, std::chrono::milliseconds(5000));
      st[c->name] = describe_status(c->status);
      unregister_child(c.get());
    }
    return st;
  }

  static void register_child(Child* c) {
    std::lock_guard<std::mutex> lk(g_children_mutex);
    g_children.push_back(c);
  }
  static void unregister_child(Child* c) {
    std::lock_guard<std::mutex> lk(g_children_mutex);
    g_children.erase(std::remove(g_children.begin(), g_children.end(), c), g_children.end());
  }

 private:
  const Options& o_;
  const Plan& p_;
  std::string dir_;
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

void print_summary(const json& s, const Plan& p, const Options& o, const std::string& dir) {
  std::cout << "\nbftsmpc run: " << s.value("scenario", p.scenario_name) << ", method " << s.value("method", "")
            << ", seed " << s.value("seed", 0) << ", " << transports_text(p) << ", " << (o.realtime ? "real-time" : "lockstep")
            << ", DDS domain " << p.domain << "\n";
  if (!s.value("completed", false)) {
    std::cout << "  FAILED: " << s.value("reason", "") << "\n";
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
  if (o.realtime) std::cout << "  reused commands    " << s.value("reused_commands", 0) << "   (planner late)\n";
  std::cout << "  output             " << dir << "/summary.json, record.jsonl"
            << (o.no_plots ? "" : ", *.png") << "; logs in " << dir << "/logs/\n";
}

int do_run(const Options& o, const std::vector<std::string>& methods, bool compare) {
  const auto t0 = std::chrono::steady_clock::now();
  auto plan = make_plan(o);
  if (!plan) {
    std::cerr << "bftsmpc: " << plan.error().message << "\n";
    return 2;
  }
  for (const auto& m : methods)
    if (!belief::parse_risk_method(m)) {
      std::cerr << "bftsmpc: " << belief::parse_risk_method(m).error().message << "\n";
      return 2;
    }
  const std::string dir =
      !o.out.empty() ? o.out : "out/" + plan->scenario_name + "-" + (compare ? std::string("compare") : methods.front());
  service::ShutdownWatcher shutdown;
  shutdown.on_signal([](int) {
    std::lock_guard<std::mutex> lk(g_children_mutex);
    for (Child* c : g_children)
      if (!c->exited && c->pid > 0) ::kill(c->pid, SIGTERM);
  });
  std::cerr << "bftsmpc: " << plan->scenario_name << " on DDS domain " << plan->domain << ", " << transports_text(*plan)
            << "; starting the services\n";
  Session session(o, plan.value(), dir);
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
    return 1;
  }
  std::vector<json> runs;
  std::vector<std::string> run_dirs;
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const std::string& m = methods[i];
    if (shutdown.requested()) break;
    const std::string run_dir = compare ? dir + "/" + m : dir;
    std::cerr << "bftsmpc: running " << plan->scenario_name << " / " << m << "\n";
    const auto tr = std::chrono::steady_clock::now();
    json s = session.run_one(m, run_dir, run_ids[i]);
    s["run_wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count();
    runs.push_back(s);
    run_dirs.push_back(run_dir);
    if (!s.value("completed", false)) break;
  }
  json exits = session.stop_services();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bool all_ok = runs.size() == methods.size();
  for (auto& s : runs) all_ok = all_ok && s.value("completed", false);
  if (!compare) {
    json s = runs.empty() ? json{{"completed", false}, {"reason", "interrupted"}} : runs.front();
    s["wall_s"] = wall;  // the whole run: start-up, run, shutdown
    s["transports"] = plan->transport;
    s["service_exits"] = exits;
    std::ofstream(dir + "/summary.json") << s.dump(2) << "\n";
    print_summary(s, plan.value(), o, dir);
    return all_ok ? 0 : 1;
  }
  json all = {{"scenario", plan->scenario_name}, {"runs", runs}, {"transports", plan->transport},
              {"wall_s", wall}, {"service_exits", exits}};
  std::ofstream(dir + "/comparison.json") << all.dump(2) << "\n";
  if (!o.no_plots && all_ok) {
    if (auto st = service::make_plots(run_dirs, dir); !st) std::cerr << "bftsmpc: " << st.error().message << "\n";
  }
  char line[512];
  std::cout << "\nbftsmpc compare: " << plan->scenario_name << ", seed "
            << (runs.empty() ? 0 : runs.front().value("seed", 0)) << ", " << transports_text(*plan) << "\n";
  std::snprintf(line, sizeof line, "%-22s %10s %5s %5s %8s %8s %8s %5s %9s %9s\n", "method", "J_sim", "coll", "viol",
                "min_h", "min_d_m", "v_mean", "degr", "solve_md", "latency");
  std::cout << line;
  for (const auto& s : runs) {
    if (!s.value("completed", false)) {
      std::cout << s.value("method", "") << ": FAILED: " << s.value("reason", "") << "\n";
      continue;
    }
    std::snprintf(line, sizeof line, "%-22s %10s %5d %5d %8s %8s %8s %5d %9s %9s\n", s.value("method", "").c_str(),
                  num(s, "j_sim", 1).c_str(), s.value("collisions", 0), s.value("safety_violations", 0),
                  num(s, "min_safety_value", 3).c_str(), num(s, "min_distance_m", 2).c_str(),
                  num(s, "mean_speed_mps", 2).c_str(), s.value("degraded_steps", 0),
                  sub(s, "solve_ms", "median", 2).c_str(), sub(s, "step_latency_ms", "median", 2).c_str());
    std::cout << line;
  }
  std::cout << "  (J_sim: closed-loop cost, eq. 11; coll/viol: steps with a collision / inside the nominal safety "
               "ellipse; ms medians)\n  "
            << wall << " s wall in total; " << dir << "/comparison.json\n";
  return all_ok ? 0 : 1;
}

void add_common(CLI::App* cmd, Options& o) {
  cmd->add_option("scenario", o.scenario, "built-in scenario name (highway, intersection) or a file")->required();
  cmd->add_option("--transport", o.transport, "fastdds | cyclonedds for every service (default: $BFTSMPC_TRANSPORT, "
                                              "then fastdds)");
  cmd->add_option("--transport-of", o.transport_of,
                  "SERVICE=BACKEND: one service on another backend (SERVICE: scenario, fusion, belief, planner); "
                  "repeatable");
  cmd->add_option("--seed", o.seed, "random seed (default: the scenario's)");
  cmd->add_option("--out", o.out, "output directory");
  cmd->add_flag("--realtime", o.realtime, "real-time mode: 5 Hz wall clock, a late planner's command is reused");
  cmd->add_option("--domain", o.domain, "DDS domain id (default: 10 + pid % 30)")->check(CLI::Range(0, 101));
  cmd->add_flag("--no-plots", o.no_plots, "do not make the plots");
  cmd->add_option("--log-level", o.log_level, "services' log level (logs in DIR/logs/)");
  cmd->add_option("--step-timeout", o.step_timeout_s, "lockstep: seconds to wait for a step's command");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bftsmpc: run the belief-function SMPC scenarios as four DDS services"};
  app.require_subcommand(1);
  Options run_o, cmp_o;
  auto* run = app.add_subcommand("run", "run one scenario with one method");
  add_common(run, run_o);
  run->add_option("--method", run_o.method,
                  "most_likely | all | probability | inverse_plausibility | tightening")->capture_default_str();
  auto* cmp = app.add_subcommand("compare", "run all five methods and print the paper-style table");
  add_common(cmp, cmp_o);
  CLI11_PARSE(app, argc, argv);
  if (*run) return do_run(run_o, {run_o.method}, false);
  std::vector<std::string> methods;
  for (auto m : belief::all_risk_methods()) methods.emplace_back(belief::to_string(m));
  return do_run(cmp_o, methods, true);
}
