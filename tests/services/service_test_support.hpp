#pragma once
// Helpers of the per-service and end-to-end tests: start a real service process, write its config,
// wait for heartbeats with deadlines (never sleeps), stop it with SIGTERM and check the exit.

#include <fcntl.h>
#include <sys/prctl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/transport/topics.hpp"

namespace bftsmpc::test {

inline std::string bin(const std::string& name) { return std::string(BFTSMPC_BIN_DIR) + "/" + name; }

inline std::string temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("bftsmpc-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

inline void write_file(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

inline std::string service_block(int domain, const std::string& transport) {
  return "service:\n  domain_id: " + std::to_string(domain) + "\n  transport: " + transport +
         "\n  log_level: info\n  heartbeat_period_s: 0.2\n";
}

/// In a forked child: dies with the test (never outlives a crashed one), sends stdout and stderr
/// to `log_path`, execs argv. Never returns.
[[noreturn]] inline void exec_child(const std::vector<std::string>& argv, const std::string& log_path) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
  }
  std::vector<char*> a;
  for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
  a.push_back(nullptr);
  ::execv(a[0], a.data());
  _exit(127);
}

/// waitpid(pid) with a deadline: a reaper thread blocks in waitpid. Returns the wait status, or
/// nullopt when `pid` did not end in `timeout`; then `kill_on_timeout` (the pid, or −pgid for its
/// group) gets SIGKILL and the child is reaped before returning.
inline std::optional<int> wait_status_for(pid_t pid, std::chrono::milliseconds timeout, pid_t kill_on_timeout) {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  int status = 0;
  std::thread reaper([&] {
    int st = 0;
    ::waitpid(pid, &st, 0);
    std::lock_guard<std::mutex> lk(m);
    status = st;
    done = true;
    cv.notify_all();
  });
  bool ok;
  {
    std::unique_lock<std::mutex> lk(m);
    ok = cv.wait_for(lk, timeout, [&] { return done; });
    if (!ok) ::kill(kill_on_timeout, SIGKILL);
  }
  reaper.join();
  if (!ok) return std::nullopt;
  return status;
}

/// A child process; killed (SIGKILL) by the destructor if still running.
class Process {
 public:
  Process(const std::vector<std::string>& argv, const std::string& log_path) {
    pid_ = ::fork();
    if (pid_ == 0) exec_child(argv, log_path);
  }
  ~Process() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  bool running() {
    if (exited_ || pid_ <= 0) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      exited_ = true;
      status_ = st;
    }
    return !exited_;
  }
  /// Waits for the exit up to `timeout` (wait_status_for). True if it exited.
  bool wait_exit(std::chrono::milliseconds timeout) {
    if (!running()) return true;
    const std::optional<int> st = wait_status_for(pid_, timeout, pid_);
    if (st) status_ = *st;
    exited_ = true;
    return st.has_value();
  }
  /// SIGTERM, then wait_exit. Returns the exit code, or -1 if it did not exit normally in time.
  int terminate(std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) {
    if (running()) ::kill(pid_, SIGTERM);
    if (!wait_exit(timeout)) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }
  int exit_code() const { return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

/// Collects the latest heartbeat of every service (callback mode) and lets tests wait on them.
class HeartbeatWatch {
 public:
  explicit HeartbeatWatch(transport::Participant& p) {
    auto s = p.create_subscriber(topics::heartbeat, [this](const msg::Heartbeat& h, const transport::SampleInfo&) {
      std::lock_guard<std::mutex> lk(mutex_);
      latest_[h.service_name] = h;
      cv_.notify_all();
    });
    if (s) sub_ = std::move(s.value());
  }
  ~HeartbeatWatch() { sub_.reset(); }
  static int64_t counter(const msg::Heartbeat& h, const std::string& name) {
    for (const auto& c : h.counters)
      if (c.name == name) return c.value;
    return 0;
  }
  /// Waits until the latest heartbeat of `service` satisfies pred; returns it (or the last seen).
  template <typename Pred>
  bool wait(const std::string& service, Pred pred, std::chrono::milliseconds timeout, msg::Heartbeat* out = nullptr) {
    std::unique_lock<std::mutex> lk(mutex_);
    bool ok = cv_.wait_for(lk, timeout, [&] {
      auto it = latest_.find(service);
      return it != latest_.end() && pred(it->second);
    });
    if (out && latest_.count(service)) *out = latest_[service];
    return ok;
  }
  bool wait_ready(const std::string& service, uint32_t run_id, std::chrono::milliseconds timeout) {
    return wait(
        service,
        [&](const msg::Heartbeat& h) {
          return (h.state == "ready" || h.state == "running") && counter(h, "run_id") == static_cast<int64_t>(run_id);
        },
        timeout);
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, msg::Heartbeat> latest_;
  std::unique_ptr<transport::Subscriber<msg::Heartbeat>> sub_;
};

/// Collects samples of one topic in callback mode.
template <typename T>
class Collector {
 public:
  Collector(transport::Participant& p, const transport::Topic<T>& topic) {
    auto s = p.create_subscriber(topic, [this](const T& m, const transport::SampleInfo& info) {
      std::lock_guard<std::mutex> lk(mutex_);
      samples_.push_back(m);
      rx_ns_.push_back(info.reception_timestamp_ns);
      cv_.notify_all();
    });
    if (s) sub_ = std::move(s.value());
  }
  ~Collector() { sub_.reset(); }
  bool ok() const { return sub_ != nullptr; }
  template <typename Pred>
  bool wait_count(Pred pred, std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lk(mutex_);
    return cv_.wait_for(lk, timeout, [&] {
      std::size_t c = 0;
      for (const auto& s : samples_) c += pred(s) ? 1 : 0;
      return c >= n;
    });
  }
  template <typename Pred>
  std::vector<T> matching(Pred pred) {
    std::lock_guard<std::mutex> lk(mutex_);
    std::vector<T> out;
    for (const auto& s : samples_)
      if (pred(s)) out.push_back(s);
    return out;
  }
  std::size_t size() {
    std::lock_guard<std::mutex> lk(mutex_);
    return samples_.size();
  }
  transport::Subscriber<T>& subscriber() { return *sub_; }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<T> samples_;
  std::vector<int64_t> rx_ns_;
  std::unique_ptr<transport::Subscriber<T>> sub_;
};

/// The run spec a scenario player would publish for `scenario_path` (lockstep, the file's seed
/// and size law) — the only thing a stage service learns of the run.
inline scenario::RunSpec run_spec_of(const std::string& scenario_path, const std::string& method, uint32_t run_id) {
  auto sc = scenario::load_scenario(scenario_path);
  if (!sc) throw std::runtime_error(sc.error().message);
  return scenario::make_run_spec(sc.value(), belief::parse_risk_method(method).value(), sc->planner.size_law, sc->seed,
                                 scenario::RunMode::lockstep, run_id);
}

/// run_spec_of on the wire.
inline msg::RunSpec start_spec(uint32_t run_id, const std::string& scenario_path, const std::string& method) {
  msg::RunSpec m = service::encode_run_spec(run_spec_of(scenario_path, method, run_id));
  m.source_timestamp_ns = service::wall_now_ns();
  return m;
}

inline msg::RunControl stop_command(uint32_t run_id) {
  msg::RunControl rc;
  rc.step = -1;
  rc.run_id = run_id;
  rc.command = "stop";
  return rc;
}

}  // namespace bftsmpc::test
