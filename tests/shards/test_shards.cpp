// Sharded perception_fusion and belief (docs/services.md, "Shards"):
//  - the shard rule (tp_id mod N) and the shard-set check, no DDS;
//  - `bftsmpc run --fusion-shards N --belief-shards M` (2 + 2 and 3 + 1) gives exactly the metrics
//    and the recording of the in-process run, on Fast DDS, Cyclone DDS and mixed;
//  - a belief shard killed mid-run fails the run naming the shard (what the launcher does today
//    for any dead stage process);
//  - a player facing a missing shard refuses the run naming it, and one facing a shard served
//    twice fails naming both pids.
// Domain ids 24, 25, 26 (the equality runs), 28 (the killed shard), 29 (missing and duplicated).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/service/shard.hpp"
#include "in_process_reference.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// The shard rule and the shard-set check

TEST(ShardSpec, ParsesKOfNAndNamesABadValue) {
  auto s = service::parse_shard("2/3");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->index, 2);
  EXPECT_EQ(s->count, 3);
  EXPECT_EQ(service::to_string(s.value()), "2/3");
  for (const char* bad : {"0/2", "3/2", "2", "1/0", "a/b", "1/65", "-1/2", "1/2x", ""}) {
    auto r = service::parse_shard(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("--shard '" + std::string(bad) + "': expected K/N"), std::string::npos)
        << r.error().message;
  }
}

TEST(ShardSpec, EveryTpIsServedByExactlyOneShardAndTheShardsAreBalanced) {
  for (int n = 1; n <= 5; ++n) {
    std::vector<int> load(n + 1, 0);
    for (int tp = 0; tp < 50; ++tp) {
      int owners = 0;
      for (int k = 1; k <= n; ++k) owners += service::serves({k, n}, tp) ? 1 : 0;
      EXPECT_EQ(owners, 1) << "tp " << tp << " of " << n << " shards";
      ++load[service::shard_of_tp(tp, n)];
    }
    for (int k = 1; k <= n; ++k) EXPECT_LE(std::abs(load[k] - 50 / n), 1) << "shard " << k << "/" << n;
  }
  // Known answers (the rule is the wire contract between the shards and the planner's wait).
  EXPECT_EQ(service::shard_of_tp(0, 2), 1);
  EXPECT_EQ(service::shard_of_tp(1, 2), 2);
  EXPECT_EQ(service::shard_of_tp(5, 3), 3);
}

TEST(ShardSpec, AHeartbeatAnnouncesItsShardAndAnUnshardedOneIsOneOfOne) {
  msg::Heartbeat h;
  EXPECT_EQ(service::shard_of_heartbeat(h), (service::Shard{1, 1}));
  h.counters = {{"run_id", 5}, {service::kShardIndexCounter, 2}, {service::kShardCountCounter, 3}};
  EXPECT_EQ(service::shard_of_heartbeat(h), (service::Shard{2, 3}));
  EXPECT_EQ(service::shard_name("belief", {2, 3}), "belief shard 2/3");
  EXPECT_EQ(service::shard_name("belief", {1, 1}), "belief");
}

TEST(ShardSpec, ShardSetNamesMissingAndDuplicatedShards) {
  service::ShardSet ok("belief");
  ok.add({1, 2}, 10);
  ok.add({2, 2}, 11);
  EXPECT_TRUE(ok.conflicts().empty());
  EXPECT_TRUE(ok.missing().empty());

  service::ShardSet gap("perception_fusion");
  gap.add({1, 3}, 10);
  gap.add({3, 3}, 12);
  EXPECT_TRUE(gap.conflicts().empty());
  EXPECT_EQ(gap.missing(), std::vector<std::string>{"perception_fusion shard 2/3"});

  service::ShardSet twice("belief");
  twice.add({1, 2}, 10);
  twice.add({1, 2}, 11);
  twice.add({2, 2}, 12);
  EXPECT_EQ(twice.conflicts(), std::vector<std::string>{"belief shard 1/2 served twice (pids 10, 11)"});

  service::ShardSet mixed("belief");
  mixed.add({1, 1}, 10);  // an unsharded belief beside a sharded one: every risk twice
  mixed.add({1, 2}, 11);
  ASSERT_EQ(mixed.conflicts().size(), 1u);
  EXPECT_EQ(mixed.conflicts()[0], "belief announced as 1/1 and 1/2 (every shard of a stage must have the same N)");
}

TEST(ShardSpec, ABadShardOrShardCountIsRefusedNamingTheValue) {
  const std::string dir = test::temp_dir("shard-bad-input");
  // The stage exits before it touches DDS (config exit code 2).
  test::write_file(dir + "/fusion.yaml", test::service_block(29, "fastdds") + "fusion:\n  max_pending_steps: 16\n");
  test::Process fusion({test::bin("bftsmpc-fusion"), "--config", dir + "/fusion.yaml", "--shard", "3/2"},
                       dir + "/fusion.log");
  ASSERT_TRUE(fusion.wait_exit(30s));
  EXPECT_EQ(fusion.exit_code(), 2);
  std::ifstream fl(dir + "/fusion.log");
  const std::string flog((std::istreambuf_iterator<char>(fl)), std::istreambuf_iterator<char>());
  EXPECT_NE(flog.find("bftsmpc-fusion: --shard '3/2': expected K/N with 1 <= K <= N <= 64"), std::string::npos) << flog;
  // The launcher refuses before it starts anything (and before the domain check).
  test::Process launcher({test::bin("bftsmpc"), "run", "highway", "--fusion-shards", "0", "--belief-shards", "x",
                          "--out", dir + "/out"},
                         dir + "/launcher.log");
  ASSERT_TRUE(launcher.wait_exit(30s));
  EXPECT_EQ(launcher.exit_code(), 2);
  std::ifstream ll(dir + "/launcher.log");
  const std::string llog((std::istreambuf_iterator<char>(ll)), std::istreambuf_iterator<char>());
  EXPECT_NE(llog.find("--fusion-shards '0': expected a number of processes in 1..64"), std::string::npos) << llog;
  EXPECT_NE(llog.find("--belief-shards 'x': expected a number of processes in 1..64"), std::string::npos) << llog;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/logs")) << "nothing may start on a refused command line";
}

// ---------------------------------------------------------------------------------------------
// Sharded runs against the in-process run

using test::InProcess;
using test::in_process;
using test::kMetricKeys;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  if (in) in >> j;
  return j;
}

/// Backend options of the launcher: every service on one backend, or mixed (fusion and planner on
/// Cyclone DDS, scenario and belief on Fast DDS: every hop crosses vendors).
std::vector<std::string> transport_args(const std::string& mode) {
  if (mode == "mixed")
    return {"--transport", "fastdds", "--transport-of", "fusion=cyclonedds", "--transport-of", "planner=cyclonedds"};
  return {"--transport", mode};
}

void expect_sharded_run_equals_in_process(const std::string& scenario, const std::string& method, int fusion,
                                          int belief, const std::string& mode, int domain) {
  SCOPED_TRACE(scenario + "/" + method + " with " + std::to_string(fusion) + " + " + std::to_string(belief) +
               " shards on " + mode);
  const std::string dir = test::temp_dir("shards-" + scenario + "-" + mode + "-" + std::to_string(fusion) +
                                         std::to_string(belief));
  std::vector<std::string> argv = {test::bin("bftsmpc"), "run", scenario, "--method", method,
                                   "--domain", std::to_string(domain), "--no-plots", "--out", dir + "/out",
                                   "--fusion-shards", std::to_string(fusion), "--belief-shards", std::to_string(belief)};
  for (const auto& a : transport_args(mode)) argv.push_back(a);
  test::Process p(argv, dir + "/launcher.log");
  ASSERT_TRUE(p.wait_exit(180s)) << "launcher did not finish; " << dir;
  ASSERT_EQ(p.exit_code(), 0) << "see " << dir << "/launcher.log and " << dir << "/out/logs";
  const json got = read_json(dir + "/out/summary.json");
  ASSERT_TRUE(got.value("completed", false)) << got.dump(2);
  const InProcess& want = in_process(scenario, method);
  for (const char* k : kMetricKeys) EXPECT_EQ(got[k], want.summary[k]) << "summary key " << k;  // exact doubles
  EXPECT_EQ(got["shards"]["fusion"], fusion);
  EXPECT_EQ(got["shards"]["belief"], belief);
  for (const auto& [svc, n] : {std::pair{"fusion", fusion}, std::pair{"belief", belief}})
    for (int k = 1; k <= n; ++k) {
      const std::string name = n == 1 ? svc : std::string(svc) + "-" + std::to_string(k) + "of" + std::to_string(n);
      EXPECT_EQ(got["service_exits"][name], "exit code 0") << name << ": " << got["service_exits"].dump();
    }
  std::ifstream rec(dir + "/out/record.jsonl");
  ASSERT_TRUE(rec.good());
  const auto steps = test::step_lines(rec);
  ASSERT_EQ(steps.size(), want.steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] != want.steps[i]) {
      ADD_FAILURE() << "record step " << i << " differs:\n  dds:        " << steps[i].dump().substr(0, 600)
                    << "\n  in-process: " << want.steps[i].dump().substr(0, 600);
      break;
    }
  }
  if (!testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

TEST(ShardedRun, TwoPlusTwoAndThreePlusOneEqualTheInProcessRunOnFastDds) {
  expect_sharded_run_equals_in_process("highway", "inverse_plausibility", 2, 2, "fastdds", 24);
  expect_sharded_run_equals_in_process("intersection", "tightening", 3, 1, "fastdds", 24);
}

TEST(ShardedRun, TwoPlusTwoAndThreePlusOneEqualTheInProcessRunOnCycloneDds) {
  expect_sharded_run_equals_in_process("intersection", "all", 2, 2, "cyclonedds", 25);
  expect_sharded_run_equals_in_process("highway", "most_likely", 3, 1, "cyclonedds", 25);
}

TEST(ShardedRun, TwoPlusTwoAndThreePlusOneEqualTheInProcessRunMixed) {
  expect_sharded_run_equals_in_process("highway", "probability", 2, 2, "mixed", 26);
  expect_sharded_run_equals_in_process("intersection", "inverse_plausibility", 3, 1, "mixed", 26);
}

// ---------------------------------------------------------------------------------------------
// Dead, missing and duplicated shards

/// The latest heartbeat of every process (by pid) on a domain.
class HeartbeatsByPid {
 public:
  explicit HeartbeatsByPid(transport::Participant& p) {
    auto s = p.create_subscriber(topics::heartbeat, [this](const msg::Heartbeat& h, const transport::SampleInfo&) {
      std::lock_guard<std::mutex> lk(mutex_);
      latest_[h.pid] = h;
      cv_.notify_all();
    });
    if (s) sub_ = std::move(s.value());
  }
  ~HeartbeatsByPid() { sub_.reset(); }
  bool ok() const { return sub_ != nullptr; }
  /// Waits until some process's latest heartbeat satisfies pred; returns its pid (0: none in time).
  template <typename Pred>
  uint32_t wait_any(Pred pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lk(mutex_);
    uint32_t pid = 0;
    cv_.wait_for(lk, timeout, [&] {
      for (const auto& [p, h] : latest_)
        if (pred(h)) pid = p;
      return pid != 0;
    });
    return pid;
  }
  /// Waits until every pid of `pids` has announced `state`.
  bool wait_all(const std::vector<pid_t>& pids, const std::string& state, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lk(mutex_);
    return cv_.wait_for(lk, timeout, [&] {
      for (pid_t p : pids)
        if (auto it = latest_.find(static_cast<uint32_t>(p)); it == latest_.end() || it->second.state != state)
          return false;
      return true;
    });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<uint32_t, msg::Heartbeat> latest_;
  std::unique_ptr<transport::Subscriber<msg::Heartbeat>> sub_;
};

TEST(ShardKilled, ABeliefShardKilledMidRunFailsTheRunNamingTheShard) {
  const int domain = 28;
  const std::string dir = test::temp_dir("shard-killed");
  auto part = std::move(transport::make_participant("fastdds", domain).value());
  HeartbeatsByPid hb(*part);
  ASSERT_TRUE(hb.ok());
  // Real time (75 steps at 5 Hz, 15 s): the run is surely still going when the shard is killed.
  test::Process p({test::bin("bftsmpc"), "run", "highway", "--realtime", "--domain", std::to_string(domain),
                   "--transport", "fastdds", "--no-plots", "--out", dir + "/out", "--fusion-shards", "2",
                   "--belief-shards", "2"},
                  dir + "/launcher.log");
  const uint32_t victim = hb.wait_any(
      [](const msg::Heartbeat& h) {
        return h.service_name == "belief" && service::shard_of_heartbeat(h) == service::Shard{2, 2} &&
               h.state == "running" && h.step >= 3;
      },
      90s);
  ASSERT_NE(victim, 0u) << "belief shard 2/2 never ran step 3; see " << dir;
  ASSERT_EQ(::kill(static_cast<pid_t>(victim), SIGKILL), 0);
  ASSERT_TRUE(p.wait_exit(90s)) << "launcher did not finish; " << dir;
  EXPECT_EQ(p.exit_code(), 1);
  const json s = read_json(dir + "/out/summary.json");
  EXPECT_EQ(s.value("status", ""), "failed") << s.dump(2);
  EXPECT_EQ(s.value("reason", ""), "service belief-2of2 ended early (killed by signal Killed)") << s.dump(2);
  EXPECT_FALSE(s.value("completed", true));
  const std::string log = read_text(dir + "/launcher.log");
  EXPECT_NE(log.find("bftsmpc: service belief-2of2 ended early (killed by signal Killed); its log " + dir +
                     "/out/logs/belief-2of2.log ends with:"),
            std::string::npos)
      << log;
}

/// Stage processes on `domain` (fastdds, heartbeat period 0.2 s), one per (executable, shard).
struct Stages {
  std::string dir;
  std::vector<std::unique_ptr<test::Process>> procs;
  std::vector<pid_t> pids;
  void start(const std::string& exe, const std::string& config, const std::string& shard, int domain) {
    std::vector<std::string> argv = {test::bin(exe), "--config", dir + "/" + config, "--domain", std::to_string(domain)};
    if (!shard.empty()) argv.insert(argv.end(), {"--shard", shard});
    const std::string log = dir + "/" + exe + "-" + std::to_string(procs.size()) + ".log";
    procs.push_back(std::make_unique<test::Process>(argv, log));
    pids.push_back(procs.back()->pid());
  }
};

/// Writes the configs of the stages and the player into `dir`.
void write_configs(const std::string& dir, int domain) {
  const std::string block = test::service_block(domain, "fastdds");
  test::write_file(dir + "/fusion.yaml", block + "fusion:\n  max_pending_steps: 16\n");
  test::write_file(dir + "/belief.yaml", block + "belief:\n  method: from_run\n");
  test::write_file(dir + "/planner.yaml",
                   block + "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n  solver: {}\n");
  test::write_file(dir + "/scenario.yaml",
                   block + "scenario:\n  scenario: highway\n  method: inverse_plausibility\n  seed: -1\n  mode: lockstep\n"
                           "  step_timeout_s: 30\n  startup_timeout_s: 15\n  record: true\n  plots: false\n");
}

/// Runs the player once against the stages; returns its summary's reason (empty if completed).
std::string play(const std::string& dir, int domain, uint32_t run_id) {
  test::Process player({test::bin("bftsmpc-scenario"), "--config", dir + "/scenario.yaml", "--out",
                        dir + "/out-" + std::to_string(run_id), "--domain", std::to_string(domain), "--run-id",
                        std::to_string(run_id)},
                       dir + "/scenario-" + std::to_string(run_id) + ".log");
  EXPECT_TRUE(player.wait_exit(120s)) << "player did not finish; " << dir;
  const json s = read_json(dir + "/out-" + std::to_string(run_id) + "/summary.json");
  EXPECT_NE(player.exit_code(), 0) << s.dump(2);
  std::cout << "run " << run_id << ": " << s.value("reason", "") << "\n";  // the text docs/services.md shows
  return s.value("reason", "");
}

TEST(ShardMissing, APlayerRefusesARunWithAMissingOrDuplicatedShardNamingIt) {
  const int domain = 29;
  const std::string dir = test::temp_dir("shard-missing");
  write_configs(dir, domain);
  auto part = std::move(transport::make_participant("fastdds", domain).value());
  HeartbeatsByPid hb(*part);
  ASSERT_TRUE(hb.ok());
  {
    // perception_fusion 1/2 alone: shard 2/2 is missing.
    Stages st{dir, {}, {}};
    st.start("bftsmpc-fusion", "fusion.yaml", "1/2", domain);
    st.start("bftsmpc-belief", "belief.yaml", "", domain);
    st.start("bftsmpc-planner", "planner.yaml", "", domain);
    ASSERT_TRUE(hb.wait_all(st.pids, "idle", 60s)) << "the stages did not come up; see " << dir;
    const std::string reason = play(dir, domain, 501);
    EXPECT_NE(reason.find("services not ready for run 501"), std::string::npos) << reason;
    EXPECT_NE(reason.find("perception_fusion shard 2/2"), std::string::npos) << reason;
    EXPECT_EQ(reason.find("perception_fusion shard 1/2"), std::string::npos) << reason;
    EXPECT_EQ(reason.find("belief"), std::string::npos) << reason;
  }
  {
    // perception_fusion 1/2 twice (and 2/2): every opinion of shard 1 would go out twice.
    Stages st{dir, {}, {}};
    st.start("bftsmpc-fusion", "fusion.yaml", "1/2", domain);
    st.start("bftsmpc-fusion", "fusion.yaml", "1/2", domain);
    st.start("bftsmpc-fusion", "fusion.yaml", "2/2", domain);
    st.start("bftsmpc-belief", "belief.yaml", "", domain);
    st.start("bftsmpc-planner", "planner.yaml", "", domain);
    ASSERT_TRUE(hb.wait_all(st.pids, "idle", 60s)) << "the stages did not come up; see " << dir;
    const std::string reason = play(dir, domain, 502);
    const auto [lo, hi] = std::minmax(st.pids[0], st.pids[1]);
    EXPECT_NE(reason.find("DUPLICATED: perception_fusion shard 1/2 served twice (pids " + std::to_string(lo) + ", " +
                          std::to_string(hi) + ")"),
              std::string::npos)
        << reason;
  }
}

}  // namespace
