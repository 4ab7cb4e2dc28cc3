// `bftsmpc campaign` end to end through the real executables (launcher + bftsmpc-sim workers):
// exit 2 naming every bad value and creating nothing; a tiny campaign (exit 0), re-run resumes
// (nothing left), a different campaign in the directory refused (exit 2); Ctrl-C to the process
// group mid-campaign (exit 130, every line of runs.jsonl whole) and the same command continuing.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "launcher_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) n += l.empty() ? 0 : 1;
  return n;
}

/// Waits until pred() holds, woken by inotify events in `dir` (no sleeping), up to `timeout`.
template <typename Pred>
bool wait_in_dir(const fs::path& dir, Pred pred, std::chrono::milliseconds timeout) {
  const int fd = ::inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
  if (fd < 0) return pred();
  fs::create_directories(dir);
  ::inotify_add_watch(fd, dir.c_str(), IN_MODIFY | IN_CREATE | IN_CLOSE_WRITE | IN_MOVED_TO);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool ok = pred();
  while (!ok) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) > 0) {
      char buf[4096];
      while (::read(fd, buf, sizeof buf) > 0) {
      }
    }
    ok = pred();
  }
  ::close(fd);
  return ok;
}

/// The exit code of `pid` within `timeout`, or −1 (its process group killed) when it does not end.
int wait_exit_code(pid_t pid, std::chrono::milliseconds timeout) {
  const std::optional<int> st = test::wait_status_for(pid, timeout, -pid);
  return st && WIFEXITED(*st) ? WEXITSTATUS(*st) : -1;
}

}  // namespace

TEST(CampaignCli, BadInputExitsTwoNamingEveryValueAndCreatesNothing) {
  const std::string dir = test::temp_dir("campaign-cli-bad");
  const std::string out = dir + "/c";
  auto r = test::run_launcher({"campaign", "highway", "nosuch_scenario", "--seeds", "0", "--first-seed", "x",
                               "--methods", "inverse_plausibility,fastest", "--size-law", "round", "--jobs", "0",
                               "--out", out},
                              dir + "/log.txt");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const char* part : {"nosuch_scenario", "--seeds '0'", "--first-seed 'x'", "--methods 'fastest'",
                           "--size-law 'round'", "--jobs '0'"})
    EXPECT_NE(r.output.find(part), std::string::npos) << part << " in\n" << r.output;
  EXPECT_FALSE(fs::exists(out));
  auto missing = test::run_launcher({"campaign", "highway", "--out", out}, dir + "/log2.txt");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("--seeds is required"), std::string::npos) << missing.output;
  fs::remove_all(dir);
}

TEST(CampaignCli, TinyCampaignResumesAndRefusesADifferentOne) {
  const std::string dir = test::temp_dir("campaign-cli-tiny");
  const std::string out = dir + "/c";
  const std::vector<std::string> args = {"campaign", BFTSMPC_MINIMAL_SCENARIO, "--seeds", "2", "--methods",
                                         "tightening,inverse_plausibility", "--jobs", "2", "--out", out};
  auto r = test::run_launcher(args, dir + "/log.txt", 120000ms);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(line_count(fs::path(out) / "runs.jsonl"), 4u);
  const json c = json::parse(test::read_text(out + "/campaign.json"));
  EXPECT_EQ(c["scenarios"][0]["methods"][0]["runs"], 2);
  EXPECT_NE(r.output.find("| tightening | 2 |"), std::string::npos) << r.output;  // the printed table
  auto again = test::run_launcher(args, dir + "/log2.txt", 60000ms);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("4 runs, 4 already in"), std::string::npos) << again.output;
  EXPECT_EQ(line_count(fs::path(out) / "runs.jsonl"), 4u);
  std::vector<std::string> other = args;
  other[3] = "3";
  auto refused = test::run_launcher(other, dir + "/log3.txt");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("holds a different campaign (seeds: was 2, now 3)"), std::string::npos)
      << refused.output;
  fs::remove_all(dir);
}

TEST(CampaignCli, CtrlCStopsWithWholeLinesAndTheSameCommandContinues) {
  const std::string dir = test::temp_dir("campaign-cli-int");
  const std::string out = dir + "/c";
  // 10 highway runs of 75 steps: the first is done long before the last.
  const std::vector<std::string> args = {test::bin("bftsmpc"), "campaign", "highway", "--seeds", "2",
                                         "--jobs", "1", "--out", out};
  const pid_t pid = test::start_group_leader(args, dir + "/log.txt");
  ASSERT_GT(pid, 0);
  const bool first = wait_in_dir(out, [&] { return line_count(fs::path(out) / "runs.jsonl") >= 1; }, 120s);
  if (!first) ::kill(-pid, SIGKILL);
  ASSERT_TRUE(first) << test::read_text(dir + "/log.txt");
  ASSERT_EQ(::kill(-pid, SIGINT), 0);  // as a terminal's Ctrl-C: the whole group
  const int code = wait_exit_code(pid, 60s);
  const std::string log = test::read_text(dir + "/log.txt");
  const std::size_t done = line_count(fs::path(out) / "runs.jsonl");
  if (done < 10) {  // interrupted (not already finished when the signal came)
    EXPECT_EQ(code, 130) << log;
    EXPECT_NE(log.find("interrupted;"), std::string::npos) << log;
  }
  std::ifstream in(fs::path(out) / "runs.jsonl");
  for (std::string l; std::getline(in, l);) EXPECT_FALSE(json::parse(l, nullptr, false).is_discarded()) << l;
  std::vector<std::string> rest(args.begin() + 1, args.end());
  auto r = test::run_launcher(rest, dir + "/log2.txt", 240000ms);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("10 runs, " + std::to_string(done) + " already in"), std::string::npos) << r.output;
  EXPECT_EQ(line_count(fs::path(out) / "runs.jsonl"), 10u);
  fs::remove_all(dir);
}
