#pragma once
// A private single-node Slurm cluster for tests and benchmarks, from the Debian packages
// (slurm-wlm, munge): munged with its own key and socket, slurmctld and slurmd in the foreground
// (-D) as children of this process, listening on 127.0.0.1 only, every file (config, state, spool,
// logs) under one base directory. Started in order, each waited for with a deadline (munge
// answers, `scontrol ping` says UP, `sinfo` says the node is idle), woken by inotify on the base
// directory rather than by sleeping; stopped by PID (SIGTERM, SIGKILL after a deadline, reaped)
// by stop() and the destructor, so in every path. A daemon that cannot start makes start() fail
// with the reason and the tail of its log. Ports 6817/6818 are fixed by Slurm's protocol here:
// one cluster at a time (the tests that start one hold a ctest RESOURCE_LOCK).
// Thread-safety: one thread. start() sets SLURM_CONF in this process's environment so that
// children (bftsmpc, sbatch) find the cluster.

#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/inotify.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/campaign_slurm.hpp"
#include "service_test_support.hpp"

namespace bftsmpc::test {

class SlurmCluster {
 public:
  explicit SlurmCluster(std::string base) : base_(std::move(base)) {}
  SlurmCluster(const SlurmCluster&) = delete;
  SlurmCluster& operator=(const SlurmCluster&) = delete;
  ~SlurmCluster() { stop(); }

  std::string conf() const { return base_ + "/slurm.conf"; }

  /// Starts munged, slurmctld, slurmd; each must be ready within `timeout`.
  Status start(std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
    namespace fs = std::filesystem;
    for (const char* prog : {"munged", "mungekey", "munge", "unmunge", "slurmctld", "slurmd", "scontrol",
                             "sinfo", "sbatch", "squeue"})
      if (find_program(prog).empty())
        return make_error(std::string(prog) +
                          " is not installed: the Slurm test needs the Debian packages slurm-wlm "
                          "and munge (scripts/install_deps.sh)");
    for (const char* d : {"state", "spool/slurmd", "run", "log", "munge"})
      fs::create_directories(fs::path(base_) / d);
    for (fs::path d = fs::absolute(base_).parent_path(); !d.empty() && d != d.root_path();
         d = d.parent_path())
      if ((fs::status(d).permissions() & fs::perms::others_exec) == fs::perms::none)
        return make_error(d.string() +
                          ": others cannot traverse it (mode o-x), so munged refuses a socket below it; "
                          "put the cluster elsewhere or chmod o+x it");
    // munged refuses a socket below a directory others cannot traverse.
    for (const std::string d : {base_, base_ + "/munge"})
      fs::permissions(d, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                             fs::perms::others_read | fs::perms::others_exec);
    const std::string m = base_ + "/munge";
    if (auto r = scenario::run_program({find_program("mungekey"), "-c", "-f", "-k", m + "/munge.key"});
        r.exit_code != 0)
      return make_error("mungekey failed: " + r.output);
    pids_.push_back(spawn({find_program("munged"), "-F", "--key-file=" + m + "/munge.key",
                           "--socket=" + m + "/munge.sock", "--pid-file=" + m + "/munged.pid",
                           "--log-file=" + m + "/munged.log", "--seed-file=" + m + "/munged.seed"},
                          base_ + "/log/munged.out"));
    const auto munge_ok = [&] {
      return scenario::run_program(
                 {"sh", "-c",
                  "munge -n -S '" + m + "/munge.sock' | unmunge -S '" + m + "/munge.sock' >/dev/null"})
                 .exit_code == 0;
    };
    if (!wait_until(munge_ok, timeout))
      return failure("munged does not answer", {"log/munged.out", "munge/munged.log"});
    write_conf();
    ::setenv("SLURM_CONF", conf().c_str(), 1);
    pids_.push_back(spawn({find_program("slurmctld"), "-D", "-f", conf()}, base_ + "/log/slurmctld.out"));
    const auto ctld_up = [] {
      return scenario::run_program({"scontrol", "ping"}).output.find("is UP") != std::string::npos;
    };
    if (!wait_until(ctld_up, timeout))
      return failure("slurmctld is not UP", {"log/slurmctld.out", "log/slurmctld.log"});
    pids_.push_back(spawn({find_program("slurmd"), "-D", "-f", conf()}, base_ + "/log/slurmd.out"));
    const auto idle = [this] {
      return scenario::run_program({"sinfo", "-h", "-n", node_, "-o", "%T"}).output.rfind("idle", 0) == 0;
    };
    if (!wait_until(idle, timeout))
      return failure("node " + node_ + " is not idle (" +
                         scenario::run_program({"sinfo", "-h", "-n", node_, "-o", "%T %E"}).output + ")",
                     {"log/slurmd.out", "log/slurmd.log", "log/slurmctld.log"});
    return Ok{};
  }

  /// Stops the daemons by PID, last started first: SIGTERM, SIGKILL after 20 s; each reaped.
  void stop() {
    for (auto it = pids_.rbegin(); it != pids_.rend(); ++it) {
      ::kill(*it, SIGTERM);
      wait_status_for(*it, std::chrono::seconds(20), *it);  // SIGKILL after the deadline; reaped
    }
    pids_.clear();
  }

 private:
  static std::string find_program(const std::string& name) {
    for (const char* d : {"/usr/sbin/", "/usr/bin/", "/sbin/", "/bin/"})
      if (::access((d + name).c_str(), X_OK) == 0) return d + name;
    return "";
  }

  static std::string hostname_short() {
    char h[256] = {};
    ::gethostname(h, sizeof h - 1);
    std::string s(h);
    return s.substr(0, s.find('.'));
  }

  pid_t spawn(const std::vector<std::string>& argv, const std::string& log) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives a crashed test
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
      }
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      std::vector<char*> a;
      for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      ::execv(a[0], a.data());
      ::_exit(127);
    }
    return pid;
  }

  /// Waits until pred() holds, re-checked whenever a file under the base directory's log and
  /// munge directories changes and at least every 200 ms, up to `timeout`.
  bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    const int fd = ::inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
    for (const char* d : {"/log", "/munge", "/state"})
      if (fd >= 0)
        ::inotify_add_watch(fd, (base_ + d).c_str(), IN_MODIFY | IN_CREATE | IN_CLOSE_WRITE | IN_MOVED_TO);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    bool ok = pred();
    while (!ok && std::chrono::steady_clock::now() < deadline && all_alive()) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, fd >= 0 ? 1 : 0, 200) > 0) {
        char buf[4096];
        while (::read(fd, buf, sizeof buf) > 0) {
        }
      }
      ok = pred();
    }
    if (fd >= 0) ::close(fd);
    return ok;
  }

  /// Whether every daemon started so far is still running (one that exited cannot become ready).
  bool all_alive() {
    for (pid_t p : pids_) {
      int st = 0;
      if (::waitpid(p, &st, WNOHANG) == p) {
        exited_.push_back(p);
        std::erase(pids_, p);
        return false;
      }
    }
    return true;
  }

  Error failure(const std::string& what, const std::vector<std::string>& logs) {
    std::string msg = "the Slurm test cluster in " + base_ + " cannot start: " + what;
    if (!exited_.empty()) msg += " (a daemon exited)";
    for (const auto& l : logs) {
      std::ifstream in(base_ + "/" + l);
      std::vector<std::string> lines;
      for (std::string s; std::getline(in, s);) lines.push_back(s);
      msg += "\n--- " + l + " (last lines):";
      for (std::size_t i = lines.size() > 15 ? lines.size() - 15 : 0; i < lines.size(); ++i)
        msg += "\n" + lines[i];
    }
    stop();
    return Error{msg};
  }

  void write_conf() {
    node_ = hostname_short();
    const long mb = ::sysconf(_SC_PHYS_PAGES) / 1024 * ::sysconf(_SC_PAGESIZE) / 1024;
    const long cpus = std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN));
    std::ofstream c(conf());
    c << "ClusterName=bftsmpctest\nSlurmctldHost=" << node_ << "(127.0.0.1)\n"
      << "SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nCredType=cred/munge\n"
      << "AuthInfo=socket=" << base_ << "/munge/munge.sock\n"
      << "CommunicationParameters=NoCtldInAddrAny,NoInAddrAny\nSlurmctldPort=6817\nSlurmdPort=6818\n"
      << "StateSaveLocation=" << base_ << "/state\nSlurmdSpoolDir=" << base_ << "/spool/slurmd\n"
      << "SlurmctldPidFile=" << base_ << "/run/slurmctld.pid\nSlurmdPidFile=" << base_ << "/run/slurmd.pid\n"
      << "SlurmctldLogFile=" << base_ << "/log/slurmctld.log\nSlurmdLogFile=" << base_ << "/log/slurmd.log\n"
      << "SlurmctldDebug=info\nSlurmdDebug=info\nMailProg=/bin/true\n"
      << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nJobAcctGatherType=jobacct_gather/none\n"
      << "AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\n"
      << "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nSchedulerType=sched/backfill\n"
      // The defaults wait 3 s before each batch job and backfill every 30 s.
      << "SchedulerParameters=batch_sched_delay=0,bf_interval=1\n"
      << "MpiDefault=none\nReturnToService=2\nSlurmdTimeout=300\nSlurmctldTimeout=120\n"
      << "NodeName=" << node_ << " NodeAddr=127.0.0.1 CPUs=" << cpus
      << " Boards=1 SocketsPerBoard=1 CoresPerSocket=" << cpus
      << " ThreadsPerCore=1 RealMemory=" << std::max(256L, mb / 2) << " State=UNKNOWN\n"
      << "PartitionName=debug Nodes=" << node_ << " Default=YES MaxTime=INFINITE State=UP\n";
  }

  std::string base_;
  std::string node_;
  std::vector<pid_t> pids_;
  std::vector<pid_t> exited_;
};

}  // namespace bftsmpc::test
