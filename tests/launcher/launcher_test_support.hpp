#pragma once
// Running the real build/bin/bftsmpc from a test: its combined output, its exit code, and whether
// it started anything.

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "service_test_support.hpp"

namespace bftsmpc::test {

struct LauncherResult {
  int exit_code = -1;  ///< -1: did not exit normally in time
  std::string output;  ///< stdout + stderr
};

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Runs `bftsmpc ARGS...` to completion (deadline `timeout`), output to LOG.
inline LauncherResult run_launcher(const std::vector<std::string>& args, const std::string& log,
                                   std::chrono::milliseconds timeout = std::chrono::milliseconds(30000)) {
  std::vector<std::string> argv = {bin("bftsmpc")};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, log);
  LauncherResult r;
  if (p.wait_exit(timeout)) r.exit_code = p.exit_code();
  r.output = read_text(log);
  return r;
}

/// Starts ARGV as the leader of a new session and process group, as a shell starts a foreground
/// job, so that a test can send a signal to the whole group as a terminal's Ctrl-C does.
/// Returns the pid (= the group id); the caller waits with wait_group_exit.
inline pid_t start_group_leader(const std::vector<std::string>& argv, const std::string& log_path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setsid();
    exec_child(argv, log_path);
  }
  return pid;
}

/// What a launcher that started services leaves behind: DIR/logs/, DIR/config/, and the line
/// announcing the start.
inline bool started_services(const LauncherResult& r, const std::string& out_dir) {
  return std::filesystem::exists(out_dir + "/logs") || std::filesystem::exists(out_dir + "/config") ||
         r.output.find("starting the services") != std::string::npos;
}

}  // namespace bftsmpc::test
