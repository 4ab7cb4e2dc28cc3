#include "bftsmpc/scenario/campaign_workers.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <deque>

namespace bftsmpc::scenario {

namespace {

struct Worker {
  pid_t pid = -1;
  int to = -1;    // its stdin
  int from = -1;  // its stdout
  std::string buffer;
  long request = -1;  // the request it works on, −1 idle
};

Result<Worker> start_worker(const std::vector<std::string>& argv) {
  int in[2], out[2];
  if (::pipe2(in, O_CLOEXEC) != 0) return make_error(std::string("pipe: ") + std::strerror(errno));
  if (::pipe2(out, O_CLOEXEC) != 0) {
    ::close(in[0]);
    ::close(in[1]);
    return make_error(std::string("pipe: ") + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) return make_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_IGN);  // Ctrl-C reaches the whole process group: the campaign decides
    ::dup2(in[0], 0);
    ::dup2(out[1], 1);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    const std::string msg = "cannot start " + argv[0] + ": " + std::strerror(errno) + "\n";
    (void)!::write(2, msg.data(), msg.size());
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  Worker w;
  w.pid = pid;
  w.to = in[1];
  w.from = out[0];
  return w;
}

void stop_worker(Worker& w, bool kill) {
  if (w.to >= 0) ::close(w.to);
  if (w.from >= 0) ::close(w.from);
  w.to = w.from = -1;
  if (w.pid > 0) {
    if (kill) ::kill(w.pid, SIGKILL);
    int st = 0;
    while (::waitpid(w.pid, &st, 0) < 0 && errno == EINTR) {
    }
  }
  w.pid = -1;
}

std::string exit_text(pid_t pid) {
  int st = 0;
  if (::waitpid(pid, &st, 0) < 0) return "worker lost";
  if (WIFSIGNALED(st)) return "worker killed by signal " + std::to_string(WTERMSIG(st));
  return "worker exited with status " + std::to_string(WEXITSTATUS(st)) + " before answering";
}

bool send(Worker& w, const std::string& line) {
  std::string msg = line + "\n";
  const char* p = msg.data();
  std::size_t left = msg.size();
  while (left > 0) {
    const ssize_t n = ::write(w.to, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

Result<std::size_t> run_with_workers(const std::vector<std::string>& argv, int jobs,
                                     const std::vector<std::string>& requests,
                                     const std::function<void(const WorkerOutcome&)>& on_outcome,
                                     const std::function<bool()>& stop_requested) {
  ::signal(SIGPIPE, SIG_IGN);  // a dead worker's stdin: write() fails with EPIPE instead
  std::deque<std::size_t> todo;
  for (std::size_t i = 0; i < requests.size(); ++i) todo.push_back(i);
  const std::size_t n_workers = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, jobs)), requests.size());
  std::vector<Worker> workers;
  auto shutdown = [&](bool kill) {
    for (auto& w : workers) stop_worker(w, kill);
  };
  for (std::size_t i = 0; i < n_workers; ++i) {
    auto w = start_worker(argv);
    if (!w) {
      shutdown(true);
      return make_error(w.error().message);
    }
    workers.push_back(w.value());
  }
  std::size_t answered = 0;
  auto fail = [&](Worker& w, const std::string& why) {
    if (w.request >= 0) {
      on_outcome({static_cast<std::size_t>(w.request), false, why});
      ++answered;
    }
    w.request = -1;
  };
  while (answered < requests.size()) {
    if (stop_requested()) {
      shutdown(true);
      return answered;
    }
    for (auto& w : workers) {
      if (w.request >= 0 || todo.empty() || w.pid < 0) continue;
      w.request = static_cast<long>(todo.front());
      todo.pop_front();
      if (!send(w, requests[static_cast<std::size_t>(w.request)])) {
        const pid_t pid = w.pid;
        ::close(w.to);
        ::close(w.from);
        w.to = w.from = -1;
        w.pid = -1;
        fail(w, exit_text(pid));
        auto nw = start_worker(argv);
        if (!nw) {
          shutdown(true);
          return make_error(nw.error().message);
        }
        w = nw.value();
      }
    }
    std::vector<pollfd> fds;
    for (auto& w : workers) fds.push_back({w.from, POLLIN, 0});
    const int pr = ::poll(fds.data(), fds.size(), 200);
    if (pr < 0 && errno != EINTR) {
      shutdown(true);
      return make_error(std::string("poll: ") + std::strerror(errno));
    }
    for (std::size_t i = 0; i < workers.size(); ++i) {
      if (pr <= 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Worker& w = workers[i];
      char buf[65536];
      const ssize_t n = ::read(w.from, buf, sizeof buf);
      if (n > 0) {
        w.buffer.append(buf, static_cast<std::size_t>(n));
        std::size_t nl;
        while ((nl = w.buffer.find('\n')) != std::string::npos) {
          std::string line = w.buffer.substr(0, nl);
          w.buffer.erase(0, nl + 1);
          if (w.request >= 0) {
            on_outcome({static_cast<std::size_t>(w.request), true, line});
            ++answered;
            w.request = -1;
          }
        }
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      // End of file: the worker died. Report its request and start a new one if work is left.
      const pid_t pid = w.pid;
      ::close(w.to);
      ::close(w.from);
      w.to = w.from = -1;
      w.pid = -1;
      w.buffer.clear();
      fail(w, exit_text(pid));
      if (!todo.empty()) {
        auto nw = start_worker(argv);
        if (!nw) {
          shutdown(true);
          return make_error(nw.error().message);
        }
        w = nw.value();
      }
    }
    // Workers that died with nothing left to do stay stopped; if every one is gone with work left, give up.
    bool any = false;
    for (auto& w : workers) any |= w.pid > 0;
    if (!any && answered < requests.size()) {
      shutdown(true);
      return make_error("every worker died (" + argv[0] + ")");
    }
  }
  shutdown(false);  // closing stdin ends each worker
  return answered;
}

}  // namespace bftsmpc::scenario
