// The launcher against a live DDS domain: it refuses a domain that carries another run's
// heartbeats (naming the run, services and pids), picks a free one by itself, lists the busy ones
// (`bftsmpc domains`), replaces an earlier run's outputs, and on SIGINT stops the scenario player
// first (partial summary, "interrupted at step k", exit 130) and the stage services after it.
// Domains 40..46 and 100..101, one set per test.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "launcher_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// A pretend service of another run: publishes heartbeats on `domain` like a real one does.
class FakeService {
 public:
  FakeService(int domain, const std::string& name, const std::string& state, int64_t run_id, int64_t step = -1) {
    auto p = transport::make_participant("fastdds", domain, {"fake-" + name, transport::FastddsTransport::builtin});
    if (!p) {
      ADD_FAILURE() << p.error().message;
      return;
    }
    part_ = std::move(p.value());
    auto h = service::HealthReporter::create(*part_, name, "fastdds", 0.2);
    if (!h) {
      ADD_FAILURE() << h.error().message;
      return;
    }
    health_ = std::move(h.value());
    health_->set_counter("run_id", run_id);
    if (state == "stopped") {
      health_->stop("stopped");
    } else {
      health_->set_state(state, step);
    }
  }
  ~FakeService() {
    health_.reset();
    part_.reset();
  }

 private:
  std::unique_ptr<transport::Participant> part_;
  std::unique_ptr<service::HealthReporter> health_;
};

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  if (in) in >> j;
  return j;
}

TEST(LauncherDomain, BusyDomainIsRefusedNamingTheOtherRun) {
  const std::string dir = test::temp_dir("launcher-busy");
  FakeService fusion(40, "perception_fusion", "idle", 77);
  FakeService planner(40, "planner", "running", 77, 12);
  // An earlier run's outputs: a refused run must leave them alone.
  fs::create_directories(dir + "/out");
  test::write_file(dir + "/out/summary.json", "{\"earlier\": true}");
  const auto r = test::run_launcher({"run", "highway", "--domain", "40", "--no-plots", "--out", dir + "/out"},
                                    dir + "/launcher.log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bftsmpc: --domain 40: DDS domain 40 is in use by another bftsmpc run: run 77 ("),
            std::string::npos)
      << r.output;
  const std::string pid = std::to_string(::getpid());
  EXPECT_NE(r.output.find("perception_fusion pid " + pid + " idle"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("planner pid " + pid + " running at step 12"), std::string::npos) << r.output;
  EXPECT_FALSE(test::started_services(r, dir + "/out")) << r.output;
  EXPECT_EQ(read_json(dir + "/out/summary.json").value("earlier", false), true) << "earlier outputs kept";
}

TEST(LauncherDomain, NoFreeDomainInTheRangeIsRefused) {
  const std::string dir = test::temp_dir("launcher-nofree");
  FakeService planner(41, "planner", "idle", 5);
  const auto r = test::run_launcher({"run", "highway", "--domain-range", "41..41", "--no-plots", "--out", dir + "/out"},
                                    dir + "/launcher.log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bftsmpc: --domain-range 41..41: no free DDS domain"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("DDS domain 41 is in use (run 5 (planner pid"), std::string::npos) << r.output;
  EXPECT_FALSE(test::started_services(r, dir + "/out")) << r.output;
}

TEST(LauncherDomain, DomainsListsLiveRunsAndIgnoresStoppedServices) {
  const std::string dir = test::temp_dir("launcher-domains");
  FakeService live(42, "belief", "running", 9, 3);
  FakeService gone(43, "belief", "stopped", 10);
  // And a heartbeat 30 s old, as a killed process leaves it behind until its lease ends.
  auto stale_part = transport::make_participant("cyclonedds", 43, {"stale", transport::FastddsTransport::builtin});
  ASSERT_TRUE(stale_part) << stale_part.error().message;
  auto stale_pub = stale_part.value()->create_publisher(topics::heartbeat);
  ASSERT_TRUE(stale_pub) << stale_pub.error().message;
  msg::Heartbeat old;
  old.source_timestamp_ns = service::wall_now_ns() - 30'000'000'000LL;
  old.service_name = "planner";
  old.state = "running";
  old.pid = 1;
  ASSERT_TRUE(stale_pub.value()->write(old));
  const auto r = test::run_launcher({"domains", "--range", "42..43"}, dir + "/launcher.log");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("domain 42: in use: run 9 (belief pid " + std::to_string(::getpid()) + " running at step 3)"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("domain 43:"), std::string::npos)
      << "neither a stopped service nor a 30 s old heartbeat is a live run: " << r.output;
  EXPECT_NE(r.output.find("1 of 2 domains in 42..43 free"), std::string::npos) << r.output;
}

TEST(LauncherDomain, DomainsRejectsABadRange) {
  const std::string dir = test::temp_dir("launcher-domains-bad");
  const auto r = test::run_launcher({"domains", "--range", "0..500"}, dir + "/launcher.log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bftsmpc: --range '0..500': expected LO..HI with 0..101"), std::string::npos) << r.output;
}

TEST(LauncherRun, PicksAFreeDomainAndReplacesAnEarlierRunsOutputs) {
  const std::string dir = test::temp_dir("launcher-autopick");
  const std::string out = dir + "/out";
  FakeService other(100, "planner", "idle", 31);
  // What an earlier run (and an earlier compare) left: all of it must go.
  for (const char* d : {"/logs", "/config", "/most_likely"}) fs::create_directories(out + d);
  test::write_file(out + "/summary.json", "{\"earlier\": true}");
  test::write_file(out + "/comparison.json", "{}");
  test::write_file(out + "/trajectories.png", "old");
  test::write_file(out + "/logs/old-service.log", "old");
  test::write_file(out + "/config/old.yaml", "old: 1");
  test::write_file(out + "/most_likely/summary.json", "{}");
  const auto r = test::run_launcher({"run", "highway", "--domain-range", "100..101", "--no-plots", "--out", out},
                                    dir + "/launcher.log", 150s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("bftsmpc: DDS domain 101 (free; chosen from 100..101"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bftsmpc: removed an earlier run's outputs from " + out +
                          ": comparison.json, config/, logs/, most_likely/, summary.json, trajectories.png"),
            std::string::npos)
      << r.output;
  const json s = read_json(out + "/summary.json");
  EXPECT_FALSE(s.contains("earlier"));
  EXPECT_EQ(s.value("status", ""), "completed") << s.dump(2);
  EXPECT_EQ(s.value("domain_id", -1), 101) << s.dump(2);
  EXPECT_LT(s.value("domain_check_s", 99.0), 3.0) << s.dump(2);
  for (const char* gone : {"/comparison.json", "/trajectories.png", "/logs/old-service.log", "/config/old.yaml",
                           "/most_likely"})
    EXPECT_FALSE(fs::exists(out + gone)) << gone;
  EXPECT_TRUE(fs::exists(out + "/logs/planner.log"));
}

TEST(LauncherRun, SigintStopsThePlayerFirstAndReportsTheStep) {
  const std::string dir = test::temp_dir("launcher-sigint");
  const std::string out = dir + "/out";
  constexpr int kDomain = 44;
  auto part = transport::make_participant("fastdds", kDomain, {"watch", transport::FastddsTransport::builtin});
  ASSERT_TRUE(part) << part.error().message;
  test::HeartbeatWatch watch(*part.value());
  // Real-time mode: 75 steps at 5 Hz, so the run is surely still going when the signal arrives.
  // The launcher leads its own process group and SIGINT goes to the whole group, as a terminal's
  // Ctrl-C does: the stage services must not get it before the player has finished.
  const pid_t pid = test::start_group_leader({test::bin("bftsmpc"), "run", "highway", "--realtime", "--domain",
                                              std::to_string(kDomain), "--no-plots", "--out", out},
                                             dir + "/launcher.log");
  ASSERT_GT(pid, 0);
  const bool running =
      watch.wait("scenario", [](const msg::Heartbeat& h) { return h.state == "running" && h.step >= 5; }, 60s);
  if (!running) ::kill(pid, SIGKILL);
  ASSERT_TRUE(running) << test::read_text(dir + "/launcher.log");
  ASSERT_EQ(::kill(-pid, SIGINT), 0);
  const std::optional<int> status = test::wait_status_for(pid, 60s, -pid);
  const bool exited = status.has_value();
  ASSERT_TRUE(exited) << "the launcher did not end after SIGINT";
  const std::string log = test::read_text(dir + "/launcher.log");
  EXPECT_EQ(WIFEXITED(*status) ? WEXITSTATUS(*status) : -1, 130) << log;
  EXPECT_EQ(log.find("ended early"), std::string::npos) << "the stage services must outlive the player: " << log;
  std::smatch m;
  int k = -1;
  if (std::regex_search(log, m, std::regex("bftsmpc: interrupted at step ([0-9]+)"))) k = std::stoi(m[1]);
  EXPECT_GE(k, 5) << "\"interrupted at step k\" with k from the player's summary: " << log;
  EXPECT_LT(k, 75) << log;
  const json s = read_json(out + "/summary.json");
  EXPECT_EQ(s.value("status", ""), "interrupted") << s.dump(2);
  EXPECT_EQ(s.value("completed", true), false) << s.dump(2);
  ASSERT_TRUE(s.contains("interrupted_at_step") && s["interrupted_at_step"].is_number_integer()) << s.dump(2);
  EXPECT_EQ(s["interrupted_at_step"].get<int>(), k) << s.dump(2);
  ASSERT_TRUE(s.contains("steps") && s["steps"].is_number_integer()) << s.dump(2);
  EXPECT_EQ(s["steps"].get<int>(), k) << "steps done = the step it stopped at: " << s.dump(2);
  EXPECT_TRUE(s.contains("j_sim")) << "the metrics of what ran: " << s.dump(2);
  for (const char* svc : {"fusion", "belief", "planner"})
    EXPECT_EQ(s["service_exits"].value(svc, ""), "exit code 0") << svc << ": " << s.dump(2);
  EXPECT_EQ(s.value("scenario_exit", ""), "exit code " + std::to_string(service::kExitInterrupted)) << s.dump(2);
}

TEST(LauncherRun, SigtermDuringCompareStopsAfterTheRunningMethod) {
  const std::string dir = test::temp_dir("launcher-sigterm");
  const std::string out = dir + "/out";
  constexpr int kDomain = 46;
  auto part = transport::make_participant("fastdds", kDomain, {"watch", transport::FastddsTransport::builtin});
  ASSERT_TRUE(part) << part.error().message;
  test::HeartbeatWatch watch(*part.value());
  test::Process p({test::bin("bftsmpc"), "compare", "highway", "--realtime", "--domain", std::to_string(kDomain),
                   "--no-plots", "--out", out},
                  dir + "/launcher.log");
  ASSERT_TRUE(watch.wait("scenario", [](const msg::Heartbeat& h) { return h.state == "running" && h.step >= 3; }, 60s))
      << test::read_text(dir + "/launcher.log");
  ASSERT_EQ(::kill(p.pid(), SIGTERM), 0);
  ASSERT_TRUE(p.wait_exit(60s)) << "the launcher did not end after SIGTERM";
  const std::string log = test::read_text(dir + "/launcher.log");
  EXPECT_EQ(p.exit_code(), 130) << log;
  EXPECT_EQ(log.find("ended early"), std::string::npos) << log;
  EXPECT_EQ(log.find("running highway / all"), std::string::npos) << "no method after the interrupted one: " << log;
  const json all = read_json(out + "/comparison.json");
  EXPECT_EQ(all.value("status", ""), "interrupted") << all.dump(2);
  ASSERT_EQ(all["runs"].size(), 1u) << all.dump(2);
  EXPECT_EQ(all["runs"][0].value("status", ""), "interrupted") << all.dump(2);
  EXPECT_EQ(all["runs"][0].value("method", ""), "most_likely") << all.dump(2);
  for (const char* svc : {"fusion", "belief", "planner"})
    EXPECT_EQ(all["service_exits"].value(svc, ""), "exit code 0") << svc << ": " << all.dump(2);
}

TEST(LauncherRun, AnotherRunAppearingMidRunStopsThisOne) {
  // What the start-up check cannot see: a run that joins later (or was missed by the window).
  const std::string dir = test::temp_dir("launcher-conflict");
  constexpr int kDomain = 45;
  auto part = transport::make_participant("fastdds", kDomain, {"watch", transport::FastddsTransport::builtin});
  ASSERT_TRUE(part) << part.error().message;
  test::HeartbeatWatch watch(*part.value());
  test::Process p({test::bin("bftsmpc"), "run", "highway", "--realtime", "--domain", std::to_string(kDomain),
                   "--no-plots", "--out", dir + "/out"},
                  dir + "/launcher.log");
  ASSERT_TRUE(watch.wait("scenario", [](const msg::Heartbeat& h) { return h.state == "running" && h.step >= 2; }, 60s))
      << test::read_text(dir + "/launcher.log");
  FakeService intruder(kDomain, "planner_of_another_run", "idle", 4242);
  ASSERT_TRUE(p.wait_exit(60s)) << "the launcher did not stop its run";
  const std::string log = test::read_text(dir + "/launcher.log");
  EXPECT_EQ(p.exit_code(), 1) << log;
  EXPECT_NE(log.find("bftsmpc: another bftsmpc run is on DDS domain 45 too: run 4242 (planner_of_another_run pid " +
                     std::to_string(::getpid()) + " idle)"),
            std::string::npos)
      << log;
  const json s = read_json(dir + "/out/summary.json");
  EXPECT_EQ(s.value("status", ""), "failed") << s.dump(2);
  EXPECT_NE(s.value("reason", "").find("another bftsmpc run is on DDS domain 45"), std::string::npos) << s.dump(2);
  for (const char* svc : {"fusion", "belief", "planner"})
    EXPECT_EQ(s["service_exits"].value(svc, ""), "exit code 0") << svc << ": " << s.dump(2);
}

}  // namespace
