// Fault tests on real processes (docs/services.md, "Failure modes"): `bftsmpc run` with a stage
// service killed (SIGKILL) mid-run, in lockstep and in real time, with and without
// --restart-on-failure; a service stopped (SIGSTOP) for 2 s in real time; a run started without
// one service; a second scenario player on the domain. Every case asserts its outcome (completed
// with degraded steps, or a failure naming the service and how it ended), that every process ends
// (deadlines, never a hang) and that no service process outlives the launcher.
//
// DDS domains 11..16, one per test. A test watches the heartbeats of its domain to act mid-run and
// only ever signals processes whose parent is the launcher it started.

#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>
#include <filesystem>
#include <map>
#include <regex>
#include <set>

#include "bftsmpc/service/app.hpp"
#include "launcher_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

std::string data(const std::string& f) { return std::string(BFTSMPC_FAULTS_DATA_DIR) + "/" + f; }

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  try {
    in >> j;
  } catch (const std::exception&) {
    return json::object();
  }
  return j;
}

/// /proc/PID/NAME, empty if the process is gone (reading a file of a process that ends meanwhile
/// fails with ESRCH, which libstdc++ throws as an exception).
std::string read_proc(pid_t pid, const char* name) {
  try {
    std::ifstream in("/proc/" + std::to_string(pid) + "/" + name);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  } catch (const std::exception&) {
    return {};
  }
}

/// The parent pid of `pid` (/proc/PID/stat), -1 if it is gone.
pid_t parent_of(pid_t pid) {
  const std::string text = read_proc(pid, "stat");
  const auto close = text.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream rest(text.substr(close + 2));
  char state = 0;
  pid_t ppid = -1;
  rest >> state >> ppid;
  return ppid;
}

/// The command name of `pid` (/proc/PID/comm), empty if it is gone.
std::string comm_of(pid_t pid) {
  std::string name = read_proc(pid, "comm");
  if (!name.empty() && name.back() == '\n') name.pop_back();
  return name;
}

/// The live children of `parent` running `exe` (by /proc, no DDS: a fault test must not depend on
/// discovery being quicker than a 2 s lockstep run).
std::vector<pid_t> children_named(pid_t parent, const std::string& exe) {
  std::vector<pid_t> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string n = e.path().filename().string();
    if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t p = static_cast<pid_t>(std::stol(n));
    if (parent_of(p) == parent && comm_of(p) == exe.substr(0, 15)) out.push_back(p);
  }
  return out;
}

/// True while `pid` exists and is not a zombie.
bool alive(pid_t pid) {
  const std::string text = read_proc(pid, "stat");
  const auto close = text.rfind(')');
  return close != std::string::npos && close + 2 < text.size() && text[close + 2] != 'Z';
}

/// A short timed wait between polls of /proc or a log file (a condition variable nobody notifies).
void pause_for(std::chrono::milliseconds d) {
  std::mutex m;
  std::condition_variable cv;
  std::unique_lock<std::mutex> lk(m);
  cv.wait_for(lk, d);
}
void pause_50ms() { pause_for(50ms); }

/// Waits (deadline) until none of `pids` is alive: no service outlives its launcher.
::testing::AssertionResult no_orphans(const std::set<pid_t>& pids) {
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  for (;;) {
    std::string left;
    for (pid_t p : pids)
      if (alive(p)) left += " " + std::to_string(p);
    if (left.empty()) return ::testing::AssertionSuccess();
    if (std::chrono::steady_clock::now() > deadline)
      return ::testing::AssertionFailure() << "service processes still alive after the launcher ended:" << left;
    pause_50ms();
  }
}

/// A launcher run in its own process group, watched over DDS.
class LauncherRun {
 public:
  LauncherRun(const std::string& name, int domain, const std::vector<std::string>& args)
      : dir_(test::temp_dir(name)), domain_(domain) {
    auto part = transport::make_participant("fastdds", domain, {"fault-watch", transport::FastddsTransport::builtin});
    if (!part) throw std::runtime_error(part.error().message);
    part_ = std::move(part.value());
    watch_ = std::make_unique<test::HeartbeatWatch>(*part_);
    start(args);
  }
  ~LauncherRun() {
    // A failed assertion may leave a service stopped: continue it, so that it can end with the
    // launcher (parent-death signal).
    for (pid_t p : pids_)
      if (alive(p)) ::kill(p, SIGCONT);
    if (pid_ > 0 && !status_) {
      ::kill(-pid_, SIGKILL);
      test::wait_status_for(pid_, 10s, -pid_);
    }
    watch_.reset();
  }

  /// Starts `bftsmpc run ARGS --domain D --no-plots --out DIR/out` (again, for a retry).
  void start(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {test::bin("bftsmpc"), "run"};
    argv.insert(argv.end(), args.begin(), args.end());
    for (const char* a : {"--no-plots", "--domain"}) argv.push_back(a);
    argv.push_back(std::to_string(domain_));
    argv.push_back("--out");
    argv.push_back(out());
    ++starts_;
    status_.reset();
    pid_ = test::start_group_leader(argv, log());
  }

  /// Waits until the launcher's log shows the player's progress line of a step >= k ("  step 7/75").
  bool wait_progress(int k, std::chrono::milliseconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    const std::regex line("step ([0-9]+)/[0-9]+");
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = output();
      for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator(); ++it)
        if (std::stoi((*it)[1]) >= k) return true;
      if (!alive(pid_)) return false;
      pause_for(2ms);  // a lockstep step takes ~10 ms: act within a step or two of step k
    }
    return false;
  }

  /// The launcher's live child running bftsmpc-`service` other than `not_pid` (/proc); -1 if none
  /// appears within `timeout`. Remembered for the orphan check.
  pid_t child(const std::string& service, pid_t not_pid = -1, std::chrono::milliseconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      for (pid_t p : children_named(pid_, "bftsmpc-" + service))
        if (p != not_pid) {
          pids_.insert(p);
          return p;
        }
      pause_50ms();
    }
    return -1;
  }

  /// Remembers every live child of the launcher (services and player) for the orphan check.
  void note_children() {
    for (const char* s : {"fusion", "belief", "planner", "scenario"})
      for (pid_t p : children_named(pid_, std::string("bftsmpc-") + s)) pids_.insert(p);
  }

  /// Waits until the scenario player of this launcher reports step >= k.
  bool wait_step(int64_t k, std::chrono::milliseconds timeout = 60s) {
    msg::Heartbeat h;
    const bool ok = watch_->wait("scenario",
                                 [&](const msg::Heartbeat& x) {
                                   return parent_of(static_cast<pid_t>(x.pid)) == pid_ && x.state == "running" &&
                                          x.step >= k;
                                 },
                                 timeout, &h);
    if (ok) pids_.insert(static_cast<pid_t>(h.pid));
    return ok;
  }

  /// The pid the launcher restarted `service` (launcher name) as after `victim` ended, read from its
  /// line "service NAME (pid VICTIM) ended (...); restarted it as pid NEW"; -1 if that line does
  /// not appear within `timeout`. Remembered for the orphan check. (Not a /proc scan: the launcher
  /// names the process it started, so a lookup can never pick the old or another process.)
  pid_t restarted_as(const std::string& service, pid_t victim, std::chrono::milliseconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    const std::regex line("service " + service + " \\(pid " + std::to_string(victim) +
                          "\\) ended \\([^)]*\\); restarted it as pid ([0-9]+)");
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = output();
      std::smatch m;
      if (std::regex_search(text, m, line)) {
        const auto p = static_cast<pid_t>(std::stol(m[1]));
        pids_.insert(p);
        return p;
      }
      if (!alive(pid_)) return -1;
      pause_50ms();
    }
    return -1;
  }

  /// Waits until the service log `log` shows that the service started a run ("run ID: scenario
  /// '...'", written when it has configured the run from its run spec: it serves the run from
  /// then on); false at the deadline. (The log, not a heartbeat: the test's participant would
  /// first have to discover the new process, ~1 s, while a lockstep run races on.)
  bool started_run(const std::string& log, std::chrono::milliseconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    const std::regex line("run [0-9]+: scenario '");
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = test::read_text(log);
      if (std::regex_search(text, line)) return true;
      pause_for(10ms);
    }
    return false;
  }

  /// The pid of the live `service` (heartbeat name) started by this launcher, other than `not_pid`;
  /// -1 if none reports ready/running within `timeout`. Remembered for the orphan check.
  pid_t stage_pid(const std::string& service, pid_t not_pid = -1, std::chrono::milliseconds timeout = 60s) {
    msg::Heartbeat h;
    const bool ok = watch_->wait(service,
                                 [&](const msg::Heartbeat& x) {
                                   const auto p = static_cast<pid_t>(x.pid);
                                   return p != not_pid && (x.state == "ready" || x.state == "running") &&
                                          parent_of(p) == pid_;
                                 },
                                 timeout, &h);
    if (!ok) return -1;
    pids_.insert(static_cast<pid_t>(h.pid));
    return static_cast<pid_t>(h.pid);
  }

  /// The latest heartbeat of `service` (after the run: its final "stopped" one).
  msg::Heartbeat last_heartbeat(const std::string& service, pid_t pid) {
    msg::Heartbeat h;
    watch_->wait(service, [&](const msg::Heartbeat& x) { return static_cast<pid_t>(x.pid) == pid && x.state == "stopped"; },
                 20s, &h);
    return h;
  }

  /// Waits for the launcher's exit; its exit code (-1: killed at the deadline).
  int wait_exit(std::chrono::milliseconds timeout = 90s) {
    status_ = test::wait_status_for(pid_, timeout, -pid_);
    if (!status_) return -1;
    return WIFEXITED(*status_) ? WEXITSTATUS(*status_) : -1;
  }

  /// Waits until the launcher has started the services; starts it again while it refuses because
  /// the killed service of a previous run still looks live on the domain (its last heartbeat ages
  /// out after 5 s). False: it ended otherwise, or the deadline passed.
  bool started_when_domain_free(const std::vector<std::string>& args) {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < deadline) {
      if (output().find("starting the services") != std::string::npos) return true;
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        status_ = st;
        if (!(WIFEXITED(st) && WEXITSTATUS(st) == 2 && output().find("is in use by another bftsmpc run") != std::string::npos))
          return false;
        start(args);
        continue;
      }
      pause_50ms();
    }
    return false;
  }

  std::string output() const { return test::read_text(log()); }
  json summary() const { return read_json(out() + "/summary.json"); }
  std::string out() const { return dir_ + "/out"; }
  std::string log() const { return dir_ + "/launcher.log"; }
  const std::string& dir() const { return dir_; }
  pid_t pid() const { return pid_; }
  const std::set<pid_t>& pids() const { return pids_; }
  test::HeartbeatWatch& watch() { return *watch_; }

 private:
  std::string dir_;
  int domain_;
  std::unique_ptr<transport::Participant> part_;
  std::unique_ptr<test::HeartbeatWatch> watch_;
  pid_t pid_ = -1;
  int starts_ = 0;
  std::optional<int> status_;
  std::set<pid_t> pids_;
};

const std::vector<std::pair<std::string, std::string>> kStages = {
    {"fusion", "perception_fusion"}, {"belief", "belief"}, {"planner", "planner"}};

std::vector<json> record_steps(const std::string& path) {
  std::vector<json> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    try {
      json j = json::parse(line);
      if (j.value("type", "") == "step") out.push_back(j);
    } catch (const std::exception&) {
    }
  }
  return out;
}

/// Kills each stage (one run per stage) once the player is at step `at_step`; without
/// --restart-on-failure every run fails naming the killed service and how it ended.
void kill_each_without_restart(const std::string& name, int domain, const std::vector<std::string>& args,
                               int at_step) {
  for (const auto& [launcher_name, heartbeat_name] : kStages) {
    SCOPED_TRACE(launcher_name);
    LauncherRun run(name + "-" + launcher_name, domain, args);
    // The previous run's killed service may still look live: retry until the domain is free.
    ASSERT_TRUE(run.started_when_domain_free(args)) << run.output();
    // The victim's pid first (a /proc scan takes long on a busy host), then the step.
    const pid_t victim = run.child(launcher_name);
    ASSERT_GT(victim, 0) << run.output();
    ASSERT_TRUE(run.wait_progress(at_step)) << run.output();
    ASSERT_EQ(::kill(victim, SIGKILL), 0);
    run.note_children();
    const int code = run.wait_exit();
    const std::string out = run.output();
    EXPECT_EQ(code, 1) << out;
    EXPECT_NE(out.find("service " + launcher_name + " ended early (killed by signal Killed)"), std::string::npos)
        << out;
    const json s = run.summary();
    EXPECT_EQ(s.value("status", ""), "failed") << s.dump(2);
    EXPECT_EQ(s.value("reason", ""), "service " + launcher_name + " ended early (killed by signal Killed)") << s.dump(2);
    EXPECT_TRUE(s.contains("restarts") && s["restarts"].empty()) << s.dump(2);
    for (const auto& [l, h] : kStages)
      if (l != launcher_name) EXPECT_EQ(s["service_exits"].value(l, ""), "exit code 0") << s.dump(2);
    EXPECT_TRUE(no_orphans(run.pids()));
  }
}

/// Kills planner, fusion and belief one after the other in one run with --restart-on-failure,
/// each once its predecessor's replacement serves the run (its log shows it started the run: it
/// received the run spec); the run completes.
/// Returns the planner's last heartbeat (of its replacement, which lived through the fusion and
/// belief faults).
msg::Heartbeat kill_each_with_restart(LauncherRun& run, int at_step) {
  msg::Heartbeat planner_hb;
  // The victims' pids first (a /proc scan is slow on a busy host; between two faults the test
  // must act within a few steps of the lockstep run).
  std::map<std::string, pid_t> victims;
  for (const auto& [svc, heartbeat_name] : kStages) {
    victims[svc] = run.child(svc);
    EXPECT_GT(victims[svc], 0) << svc << ": " << run.output();
    if (victims[svc] <= 0) return planner_hb;
  }
  EXPECT_TRUE(run.wait_progress(at_step)) << run.output();
  pid_t new_planner = -1;
  for (const auto& [svc, heartbeat_name] : {kStages[2], kStages[0], kStages[1]}) {
    const pid_t victim = victims[svc];
    EXPECT_EQ(::kill(victim, SIGKILL), 0);
    run.note_children();
    const pid_t replacement = run.restarted_as(svc, victim);
    EXPECT_GT(replacement, 0) << svc << " was not restarted: " << run.output();
    if (replacement <= 0) return planner_hb;
    // The defect this guards against: a replacement that never received the run spec. It serves
    // the run before the next fault.
    const std::string log = run.out() + "/logs/" + svc + "-restart1.log";
    EXPECT_TRUE(run.started_run(log)) << svc << " (pid " << replacement << ") never started the run; " << log
                                      << ":\n" << test::read_text(log) << "\n" << run.output();
    if (svc == "planner") new_planner = replacement;
  }
  const int code = run.wait_exit();
  const std::string out = run.output();
  EXPECT_EQ(code, 0) << out;
  for (const auto& [l, h] : kStages)
    EXPECT_NE(out.find("bftsmpc: service " + l + " (pid "), std::string::npos) << "restart of " << l << ": " << out;
  const json s = run.summary();
  EXPECT_EQ(s.value("status", ""), "completed") << s.dump(2);
  EXPECT_TRUE(s.contains("restarts") && s["restarts"].size() == 3) << s.dump(2);
  std::set<std::string> restarted;
  for (const auto& r : s.value("restarts", json::array())) {
    restarted.insert(r.value("service", ""));
    EXPECT_EQ(r.value("ended", ""), "killed by signal Killed") << r.dump();
  }
  EXPECT_EQ(restarted, (std::set<std::string>{"fusion", "belief", "planner"})) << s.dump(2);
  for (const auto& [l, h] : kStages) EXPECT_EQ(s["service_exits"].value(l, ""), "exit code 0") << s.dump(2);
  if (new_planner > 0) planner_hb = run.last_heartbeat("planner", new_planner);
  EXPECT_TRUE(no_orphans(run.pids()));
  return planner_hb;
}

}  // namespace

TEST(FaultLockstep, KillingEachStageWithoutRestartFailsNamingIt) {
  kill_each_without_restart("fault-ls-norestart", 11, {"highway"}, 5);
}

// A stage service restarted mid-run in lockstep receives the current step's samples
// (transient-local history) and its run spec in any order; the RunGate holds the samples that come
// first until the run starts. Each replacement must get the run spec: before the fix in the Fast
// DDS backend (participant ids, libs/transport/src/fastdds_backend.cpp) a replacement took the
// killed process's shared-memory port, which the player's Fast DDS kept writing into for the dead
// listener, and never heard the player (run spec included): 6 of 10 runs failed. The run is
// long_road (350 steps, ~4 s in lockstep here): with restarts of ~0.1-0.5 s the 75-step highway
// ended before the test could inject its next fault.
TEST(FaultLockstep, KilledStagesAreRestartedAndTheRunCompletes) {
  // The step timeout covers a replacement's start-up on a loaded host (it is not needed for
  // discovery any more: a replacement typically has the run spec within 0.2 s).
  const std::vector<std::string> args = {"long_road", "--restart-on-failure", "--step-timeout", "60"};
  LauncherRun run("fault-ls-restart", 12, args);
  // A run of this test just before (a repeat) may still look live on the domain: retry until free.
  ASSERT_TRUE(run.started_when_domain_free(args)) << run.output();
  kill_each_with_restart(run, 5);
  const json s = run.summary();
  EXPECT_EQ(s.value("steps", 0), 350) << s.dump(2);
  EXPECT_EQ(s.value("mode", ""), "lockstep") << s.dump(2);
  // Lockstep waits for the replacement: every step was planned, none replaced by the player.
  EXPECT_EQ(s.value("reused_commands", -1), 0) << s.dump(2);
  EXPECT_EQ(s.value("emergency_commands", -1), 0) << s.dump(2);
}

TEST(FaultRealtime, KillingEachStageWithoutRestartFailsNamingIt) {
  kill_each_without_restart("fault-rt-norestart", 13, {data("highway_short.yaml"), "--realtime"}, 5);
}

// The real-time counterpart: the steps go on while a stage is down. It was flaky (2 of 6 runs
// failed) for the lockstep test's reason (a restarted planner that never heard the player, so the
// run went on without it) and because the replacement's pid came from a /proc scan that could see
// the old process; the pid now comes from the launcher's own restart line.
TEST(FaultRealtime, KilledStagesAreRestartedTheLostStepsAreDegraded) {
  const std::vector<std::string> args = {"highway", "--realtime", "--restart-on-failure"};
  LauncherRun run("fault-rt-restart", 14, args);
  ASSERT_TRUE(run.started_when_domain_free(args)) << run.output();
  const msg::Heartbeat planner = kill_each_with_restart(run, 5);
  const json s = run.summary();
  EXPECT_EQ(s.value("steps", 0), 75) << s.dump(2);
  // While the planner was down the player stood in for it: the previous command reused
  // (`late planner`), and emergency braking once no command had come for emergency_after_s. A
  // replacement planner now plans again within ~0.4 s of the kill, often before the player needs
  // its command (no step lost; emergency braking itself: StoppedPlannerBrakesStoppedBeliefIsIgnorance),
  // so what holds in every run is: every step has a command, planned or replaced (below), and the
  // degraded steps include every emergency step.
  EXPECT_GE(s.value("degraded_steps", 0), s.value("emergency_commands", 0)) << s.dump(2);
  // While fusion or belief was down the planner planned their TPs as total ignorance, and
  // recovered once the risk came back.
  // (Recovery is read from the recording, not from the heartbeat taken after the last restart:
  // under load the restarted belief's first risks can come after that heartbeat.)
  EXPECT_GE(test::HeartbeatWatch::counter(planner, "ignorance_tp_steps"), 1);
  int emergency = 0, reused = 0;
  int64_t first_ignorance = -1, planned_with_risk_after = 0;
  const std::vector<json> steps = record_steps(run.out() + "/record.jsonl");
  EXPECT_EQ(steps.size(), 75u) << "one recorded step (with its command) per step";
  for (const auto& st : steps) {
    const std::string reason = st.value("reason", "");
    if (reason.find("emergency braking") != std::string::npos) {
      ++emergency;
      EXPECT_EQ(st.value("status", ""), "fallback_brake") << st.dump();
    }
    if (reason.find("previous command reused") != std::string::npos) ++reused;
    if (reason.find("total ignorance") != std::string::npos) {
      if (first_ignorance < 0) first_ignorance = st.value("k", int64_t{-1});
    } else if (first_ignorance >= 0 && reason.find("emergency braking") == std::string::npos) {
      ++planned_with_risk_after;
    }
  }
  EXPECT_EQ(emergency, s.value("emergency_commands", -1)) << "every emergency step is in the recording";
  EXPECT_EQ(reused, s.value("reused_commands", -1)) << "every reused command is in the recording";
  // A replacement fusion/belief is back within ~0.1-0.5 s, so whether a step planned with total
  // ignorance reaches the recording depends on timing: that step's command may come late and be
  // replaced by the previous one (seen in CI: the heartbeat counted ignorance, the recording had
  // none). What holds in every run: if one is recorded, a step planned with the risk follows it;
  // and the run's last step is planned with the risk (the planner recovered).
  if (first_ignorance >= 0)
    EXPECT_GE(planned_with_risk_after, 1) << "the planner never planned with the risk again after step " << first_ignorance;
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.back().value("reason", "").find("total ignorance"), std::string::npos)
      << "the last step is still planned with a TP as total ignorance: " << steps.back().dump();
}

TEST(FaultRealtime, StoppedPlannerBrakesStoppedBeliefIsIgnorance) {
  LauncherRun run("fault-rt-sigstop", 15, {"highway", "--realtime"});
  ASSERT_TRUE(run.wait_step(5)) << run.output();
  run.note_children();
  const pid_t planner = run.child("planner");
  const pid_t belief = run.child("belief");
  ASSERT_GT(planner, 0);
  ASSERT_GT(belief, 0);
  // Planner stopped for 2 s: no command, so reused commands and then emergency braking.
  ASSERT_EQ(::kill(planner, SIGSTOP), 0);
  const bool braked = run.watch().wait(
      "scenario", [](const msg::Heartbeat& h) { return test::HeartbeatWatch::counter(h, "emergency_commands") >= 1; },
      20s);
  // 2 s of wall time, measured by the player's own steps (5 Hz): 10 steps after the stop.
  msg::Heartbeat at;
  run.watch().wait("scenario", [](const msg::Heartbeat&) { return true; }, 1s, &at);
  const bool waited = run.wait_step(at.step + 10 - 3, 20s);
  ::kill(planner, SIGCONT);
  EXPECT_TRUE(braked) << run.output();
  EXPECT_TRUE(waited) << run.output();
  // Belief stopped for 2 s: the planner goes on with total ignorance for every TP.
  ASSERT_TRUE(run.wait_step(at.step + 10, 20s)) << run.output();
  ASSERT_EQ(::kill(belief, SIGSTOP), 0);
  const bool ignorant = run.watch().wait(
      "planner", [](const msg::Heartbeat& h) { return test::HeartbeatWatch::counter(h, "ignorance_tps") >= 1; }, 20s);
  run.watch().wait("scenario", [](const msg::Heartbeat&) { return true; }, 1s, &at);
  const bool waited2 = run.wait_step(at.step + 10 - 3, 20s);
  ::kill(belief, SIGCONT);
  EXPECT_TRUE(ignorant) << run.output();
  EXPECT_TRUE(waited2) << run.output();
  const int code = run.wait_exit();
  EXPECT_EQ(code, 0) << run.output();
  const json s = run.summary();
  EXPECT_EQ(s.value("status", ""), "completed") << s.dump(2);
  EXPECT_EQ(s.value("steps", 0), 75) << s.dump(2);
  EXPECT_GE(s.value("emergency_commands", 0), 1) << s.dump(2);
  EXPECT_GE(s.value("reused_commands", 0), 1) << s.dump(2);
  const msg::Heartbeat p = run.last_heartbeat("planner", planner);
  EXPECT_GE(test::HeartbeatWatch::counter(p, "ignorance_tp_steps"), 2) << "two TPs, several steps";
  EXPECT_EQ(test::HeartbeatWatch::counter(p, "ignorance_tps"), 0) << "recovered once belief answered again";
  // Recovered: the last steps are planned again, not braked blindly.
  const auto steps = record_steps(run.out() + "/record.jsonl");
  ASSERT_EQ(steps.size(), 75u);
  EXPECT_EQ(steps.back().value("reason", "").find("emergency braking"), std::string::npos) << steps.back().dump();
  bool any_ignorance = false;
  for (const auto& st : steps) any_ignorance |= st.value("reason", "").find("total ignorance") != std::string::npos;
  EXPECT_TRUE(any_ignorance) << "the planner's reason names the TPs planned as total ignorance";
  EXPECT_TRUE(no_orphans(run.pids()));
}

TEST(FaultStartup, MissingServiceIsNamedAndASecondPlayerStopsTheRun) {
  constexpr int kDomain = 16;
  const std::string dir = test::temp_dir("fault-startup");
  // 1. belief never started: the player gives up after its start-up timeout, naming belief.
  {
    std::vector<std::unique_ptr<test::Process>> stages;
    for (const std::string s : {"fusion", "planner"}) {
      const std::string cfg = dir + "/" + s + ".yaml";
      test::write_file(cfg, test::service_block(kDomain, "fastdds") +
                                (s == "fusion" ? "fusion:\n  max_pending_steps: 16\n"
                                               : "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  "
                                                 "max_pending_steps: 16\n  solver: {}\n"));
      stages.push_back(std::make_unique<test::Process>(
          std::vector<std::string>{test::bin("bftsmpc-" + s), "--config", cfg}, dir + "/" + s + ".log"));
    }
    const std::string cfg = dir + "/scenario.yaml";
    test::write_file(cfg, test::service_block(kDomain, "fastdds") + "scenario:\n  scenario: " +
                              std::string(BFTSMPC_SCENARIOS_DIR) +
                              "/highway.yaml\n  method: inverse_plausibility\n  seed: -1\n  mode: lockstep\n  "
                              "step_timeout_s: 10\n  startup_timeout_s: 4\n  record: false\n  plots: false\n");
    test::Process player({test::bin("bftsmpc-scenario"), "--config", cfg, "--out", dir + "/out1", "--run-id", "61"},
                         dir + "/player1.log");
    ASSERT_TRUE(player.wait_exit(60s)) << "the player hangs without belief";
    EXPECT_EQ(player.exit_code(), service::kExitRunFailed) << test::read_text(dir + "/player1.log");
    const json s = read_json(dir + "/out1/summary.json");
    EXPECT_EQ(s.value("status", ""), "failed") << s.dump(2);
    const std::string reason = s.value("reason", "");
    EXPECT_NE(reason.find("services not ready for run 61"), std::string::npos) << reason;
    EXPECT_NE(reason.find("missing: belief"), std::string::npos) << reason;
    EXPECT_EQ(reason.find("perception_fusion"), std::string::npos) << "fusion was there: " << reason;
    for (auto& p : stages) EXPECT_EQ(p->terminate(), 0);
  }
  // 2. A second player joins the domain of a running launcher: the launcher stops its run, naming
  //    the other run; the second player (whose run no stage serves) gives up; nothing hangs.
  LauncherRun run("fault-second-player", kDomain, {data("highway_short.yaml"), "--realtime"});
  ASSERT_TRUE(run.started_when_domain_free({data("highway_short.yaml"), "--realtime"})) << run.output();
  ASSERT_TRUE(run.wait_step(3)) << run.output();
  run.note_children();
  const std::string cfg = dir + "/scenario2.yaml";
  test::write_file(cfg, test::service_block(kDomain, "fastdds") + "scenario:\n  scenario: " +
                            std::string(BFTSMPC_SCENARIOS_DIR) +
                            "/highway.yaml\n  method: inverse_plausibility\n  seed: -1\n  mode: lockstep\n  "
                            "step_timeout_s: 10\n  startup_timeout_s: 4\n  record: false\n  plots: false\n");
  test::Process second({test::bin("bftsmpc-scenario"), "--config", cfg, "--out", dir + "/out2", "--run-id", "62"},
                       dir + "/player2.log");
  const int code = run.wait_exit();
  const std::string out = run.output();
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("another bftsmpc run is on DDS domain 16 too: "), std::string::npos) << out;
  EXPECT_NE(out.find("scenario pid " + std::to_string(second.pid())), std::string::npos) << "names the other player: " << out;
  EXPECT_EQ(run.summary().value("status", ""), "failed") << run.summary().dump(2);
  ASSERT_TRUE(second.wait_exit(60s)) << "the second player hangs";
  EXPECT_EQ(second.exit_code(), service::kExitRunFailed) << test::read_text(dir + "/player2.log");
  EXPECT_NE(read_json(dir + "/out2/summary.json").value("reason", "").find("services not ready for run 62"),
            std::string::npos)
      << read_json(dir + "/out2/summary.json").dump(2);
  EXPECT_TRUE(no_orphans(run.pids()));
}
