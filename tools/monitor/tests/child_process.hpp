#pragma once
// Runs a child process with its stdout and stderr on pipes, for tests of the real executable.
// Every wait has a deadline; the destructor kills (SIGKILL) and reaps a child still running.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace bftsmpc::monitor::testing {

class ChildProcess {
 public:
  /// Starts argv[0] (a path) with argv; `env` entries "NAME=value" are set, "NAME=" unsets NAME.
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& env = {}) {
    int out[2], err[2];
    if (pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) std::abort();
    pid_ = fork();
    if (pid_ < 0) std::abort();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(err[1], STDERR_FILENO);
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      for (const auto& e : env) {
        const auto eq = e.find('=');
        const std::string name = e.substr(0, eq), value = e.substr(eq + 1);
        if (value.empty())
          unsetenv(name.c_str());
        else
          setenv(name.c_str(), value.c_str(), 1);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(out[1]);
    close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
    fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    fcntl(err_fd_, F_SETFL, O_NONBLOCK);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  ~ChildProcess() {
    if (!exit_code_ && pid_ > 0) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
    if (err_fd_ >= 0) close(err_fd_);
  }

  /// Reads stdout until a complete line satisfies pred (checked on every line, in order, from the
  /// first line not yet checked) or the timeout passes or stdout closes. Returns that line.
  std::optional<std::string> read_until(const std::function<bool(const std::string&)>& pred,
                                        std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      while (checked_ < lines_.size()) {
        const auto& line = lines_[checked_++];
        if (pred(line)) return line;
      }
      if (out_fd_ < 0 || !pump(deadline)) return std::nullopt;
    }
  }

  /// Sends a signal (default SIGTERM).
  void signal(int sig = SIGTERM) { kill(pid_, sig); }

  /// Drains both pipes until the child closes them, then reaps it. Returns the exit code
  /// (128 + signal if killed by one), or nullopt at the timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (out_fd_ >= 0 || err_fd_ >= 0)
      if (!pump(deadline)) return std::nullopt;
    int status = 0;
    if (waitpid(pid_, &status, 0) != pid_) return std::nullopt;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return exit_code_;
  }

  const std::vector<std::string>& stdout_lines() const { return lines_; }
  const std::string& stderr_text() const { return err_; }

 private:
  /// Waits for data on the open pipes until the deadline; false at the deadline.
  bool pump(std::chrono::steady_clock::time_point deadline) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd fds[2];
    int n = 0;
    if (out_fd_ >= 0) fds[n++] = {out_fd_, POLLIN, 0};
    if (err_fd_ >= 0) fds[n++] = {err_fd_, POLLIN, 0};
    if (n == 0) return false;
    const int r = poll(fds, n, static_cast<int>(left.count()));
    if (r == 0) return false;
    if (r < 0) return errno == EINTR;
    drain(out_fd_, out_partial_, true);
    drain(err_fd_, err_, false);
    return true;
  }

  void drain(int& fd, std::string& buffer, bool split_lines) {
    if (fd < 0) return;
    char buf[65536];
    for (;;) {
      const ssize_t k = read(fd, buf, sizeof buf);
      if (k > 0) {
        buffer.append(buf, static_cast<size_t>(k));
        continue;
      }
      if (k == 0) {  // EOF
        close(fd);
        fd = -1;
      } else if (errno == EINTR) {
        continue;
      }
      break;  // EAGAIN or error
    }
    if (split_lines) {
      size_t pos;
      while ((pos = buffer.find('\n')) != std::string::npos) {
        lines_.push_back(buffer.substr(0, pos));
        buffer.erase(0, pos + 1);
      }
    }
  }

  pid_t pid_ = -1;
  int out_fd_ = -1, err_fd_ = -1;
  std::string out_partial_, err_;
  std::vector<std::string> lines_;
  size_t checked_ = 0;
  std::optional<int> exit_code_;
};

}  // namespace bftsmpc::monitor::testing
