// End-to-end: `bftsmpc run` (the launcher, four service processes over DDS) gives exactly the
// metrics and the recording of the in-process run with the same seed, for both built-in scenarios,
// all five methods, on Fast DDS, on Cyclone DDS and mixed (fusion and planner on Cyclone DDS,
// scenario and belief on Fast DDS, so that every hop of the pipeline crosses vendors).
// Domain ids 60..99, one per test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bftsmpc/scenario/runner.hpp"
#include "in_process_reference.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

using test::InProcess;
using test::in_process;
using test::kMetricKeys;
using test::step_lines;

struct Case {
  std::string scenario;
  std::string method;
  std::string mode;  // fastdds | cyclonedds | mixed
  int domain;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.scenario << "/" << c.method << "/" << c.mode << " (domain " << c.domain << ")"; }

std::string case_name(const testing::TestParamInfo<Case>& i) {
  return i.param.scenario + "_" + i.param.method + "_" + i.param.mode;
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  int domain = 60;
  for (const char* sc : {"highway", "intersection"})
    for (const char* m : {"most_likely", "all", "probability", "inverse_plausibility", "tightening"})
      for (const char* mode : {"fastdds", "cyclonedds", "mixed"}) cases.push_back({sc, m, mode, domain++});
  return cases;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  if (in) in >> j;
  return j;
}

}  // namespace

class BftsmpcRun : public testing::TestWithParam<Case> {};

TEST_P(BftsmpcRun, EqualsTheInProcessRun) {
  const Case& c = GetParam();
  const std::string dir = test::temp_dir("e2e-" + case_name({c, 0}));
  std::vector<std::string> argv = {test::bin("bftsmpc"), "run", c.scenario, "--method", c.method,
                                   "--domain", std::to_string(c.domain), "--no-plots", "--out", dir + "/out"};
  if (c.mode == "mixed") {
    for (const char* a : {"--transport", "fastdds", "--transport-of", "fusion=cyclonedds", "--transport-of",
                          "planner=cyclonedds"})
      argv.emplace_back(a);
  } else {
    argv.insert(argv.end(), {"--transport", c.mode});
  }
  test::Process p(argv, dir + "/launcher.log");
  ASSERT_TRUE(p.wait_exit(180s)) << "launcher did not finish; " << dir;
  ASSERT_EQ(p.exit_code(), 0) << "see " << dir << "/launcher.log and " << dir << "/out/logs";
  const json got = read_json(dir + "/out/summary.json");
  ASSERT_TRUE(got.value("completed", false)) << got.dump(2);
  const InProcess& want = in_process(c.scenario, c.method);
  for (const char* k : kMetricKeys) EXPECT_EQ(got[k], want.summary[k]) << "summary key " << k;  // exact doubles
  // The summary fields the issue asks for.
  for (const char* k : {"transport", "solve_ms", "step_latency_ms", "wall_s", "dds_overhead_ms"})
    EXPECT_TRUE(got.contains(k)) << k;
  EXPECT_EQ(got["service_exits"]["fusion"], "exit code 0");
  EXPECT_EQ(got["service_exits"]["belief"], "exit code 0");
  EXPECT_EQ(got["service_exits"]["planner"], "exit code 0");
  if (c.mode == "mixed") {
    EXPECT_EQ(got["transports"]["fusion"], "cyclonedds");
    EXPECT_EQ(got["transports"]["scenario"], "fastdds");
  }
  // The recording equals the in-process one step by step (opinions, risk, plan, metrics, states).
  std::ifstream rec(dir + "/out/record.jsonl");
  ASSERT_TRUE(rec.good());
  const auto steps = step_lines(rec);
  ASSERT_EQ(steps.size(), want.steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] != want.steps[i]) {
      ADD_FAILURE() << "record step " << i << " differs:\n  dds:        " << steps[i].dump().substr(0, 600)
                    << "\n  in-process: " << want.steps[i].dump().substr(0, 600);
      break;
    }
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Matrix, BftsmpcRun, testing::ValuesIn(all_cases()), case_name);

TEST(BftsmpcCompare, RunsAllFiveMethodsAndWritesTheComparison) {
  const std::string dir = test::temp_dir("e2e-compare");
  test::Process p({test::bin("bftsmpc"), "compare", "highway", "--seed", "4", "--domain", "90", "--no-plots", "--out",
                   dir + "/out"},
                  dir + "/launcher.log");
  ASSERT_TRUE(p.wait_exit(300s));
  ASSERT_EQ(p.exit_code(), 0) << dir;
  const json all = read_json(dir + "/out/comparison.json");
  EXPECT_EQ(all["scenario"], "highway");
  ASSERT_EQ(all["runs"].size(), 5u);
  auto sc = scenario::load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml");
  ASSERT_TRUE(sc.ok());
  std::size_t i = 0;
  for (belief::RiskMethod m : belief::all_risk_methods()) {
    const json& run = all["runs"][i++];
    EXPECT_EQ(run["method"], belief::to_string(m));
    EXPECT_EQ(run["seed"], 4);
    auto r = scenario::run_in_process(sc.value(), {m, 4, sc->planner.size_law}, nullptr);
    ASSERT_TRUE(r.ok());
    const json want = scenario::to_json(r.value());
    for (const char* k : {"j_sim", "collisions", "safety_violations", "min_safety_value", "mean_speed_mps", "steps"})
      EXPECT_EQ(run[k], want[k]) << belief::to_string(m) << " " << k;
  }
  std::ifstream log(dir + "/launcher.log");
  std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("inverse_plausibility"), std::string::npos);
  EXPECT_NE(text.find("J_sim"), std::string::npos) << "the paper-style table";
}

TEST(BftsmpcRun, RealtimeModeRunsAtTheControlRate) {
  const std::string dir = test::temp_dir("e2e-realtime");
  test::Process p({test::bin("bftsmpc"), "run", "highway", "--realtime", "--domain", "91", "--no-plots", "--out",
                   dir + "/out"},
                  dir + "/launcher.log");
  ASSERT_TRUE(p.wait_exit(120s));
  ASSERT_EQ(p.exit_code(), 0) << dir;
  const json s = read_json(dir + "/out/summary.json");
  ASSERT_TRUE(s.value("completed", false)) << s.dump(2);
  EXPECT_EQ(s["mode"], "realtime");
  const int steps = s["steps"].get<int>();
  EXPECT_EQ(steps, 75);
  // 5 Hz: the stepping loop takes at least (steps - 1) periods of wall time.
  EXPECT_GE(s["loop_wall_s"].get<double>(), (steps - 1) * 0.2);
  EXPECT_GE(s["reused_commands"].get<int>(), 0);
  EXPECT_LE(s["reused_commands"].get<int>(), steps);
}

TEST(BftsmpcRun, UnknownScenarioAndBackendGiveClearErrors) {
  const std::string dir = test::temp_dir("e2e-errors");
  {
    test::Process p({test::bin("bftsmpc"), "run", "no_such_scenario", "--domain", "92"}, dir + "/a.log");
    ASSERT_TRUE(p.wait_exit(30s));
    EXPECT_EQ(p.exit_code(), 2);
    std::ifstream in(dir + "/a.log");
    std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(t.find("scenario 'no_such_scenario' is neither a file nor a built-in scenario"), std::string::npos) << t;
    EXPECT_NE(t.find("highway"), std::string::npos) << "lists the built-in ones: " << t;
  }
  {
    test::Process p({test::bin("bftsmpc"), "run", "highway", "--transport-of", "planner=zenoh", "--domain", "92"},
                    dir + "/b.log");
    ASSERT_TRUE(p.wait_exit(30s));
    EXPECT_EQ(p.exit_code(), 2);
    std::ifstream in(dir + "/b.log");
    std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(t.find("zenoh"), std::string::npos) << t;
    EXPECT_NE(t.find("cyclonedds"), std::string::npos) << "lists the available backends: " << t;
  }
}

// docs/topics.md is enough to write a compatible stage: tests/e2e/standin_belief.cpp (no
// libs/scenario, libs/belief, libs/service, no scenario file) takes the place of bftsmpc-belief
// next to the real player, fusion and planner, and the run equals the in-process run.
class StandIn : public testing::TestWithParam<std::string> {};

TEST_P(StandIn, BeliefStageWrittenAgainstTheIdlOnly) {
  const std::string method = GetParam();
  const int domain = method == "all" ? 99 : 39;
  const std::string dir = test::temp_dir("standin-" + method);
  auto block = [&](const char* backend) { return test::service_block(domain, backend); };
  test::write_file(dir + "/fusion.yaml", block("fastdds") + "fusion:\n  max_pending_steps: 16\n");
  test::write_file(dir + "/planner.yaml", block("cyclonedds") +
                                              "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: "
                                              "16\n  solver: {}\n");
  test::write_file(dir + "/scenario.yaml",
                   block("fastdds") + "scenario:\n  scenario: " + std::string(BFTSMPC_SCENARIOS_DIR) +
                       "/highway.yaml\n  method: " + method +
                       "\n  seed: -1\n  mode: lockstep\n  step_timeout_s: 30\n  startup_timeout_s: 30\n"
                       "  record: true\n  plots: false\n");
  test::Process belief({BFTSMPC_STANDIN_BELIEF, std::to_string(domain), "cyclonedds"}, dir + "/standin.log");
  test::Process fusion({test::bin("bftsmpc-fusion"), "--config", dir + "/fusion.yaml"}, dir + "/fusion.log");
  test::Process planner({test::bin("bftsmpc-planner"), "--config", dir + "/planner.yaml"}, dir + "/planner.log");
  test::Process player({test::bin("bftsmpc-scenario"), "--config", dir + "/scenario.yaml", "--out", dir + "/out",
                        "--no-plots"},
                       dir + "/scenario.log");
  ASSERT_TRUE(player.wait_exit(180s)) << "player did not finish; " << dir;
  ASSERT_EQ(player.exit_code(), 0) << "see " << dir << "/scenario.log";
  const json got = read_json(dir + "/out/summary.json");
  ASSERT_TRUE(got.value("completed", false)) << got.dump(2);
  const InProcess& want = in_process("highway", method);
  for (const char* k : kMetricKeys) EXPECT_EQ(got[k], want.summary[k]) << "summary key " << k;
  std::ifstream rec(dir + "/out/record.jsonl");
  const auto steps = step_lines(rec);
  ASSERT_EQ(steps.size(), want.steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i)
    ASSERT_EQ(steps[i], want.steps[i]) << "record step " << i;
  EXPECT_EQ(belief.terminate(), 0);
  EXPECT_EQ(fusion.terminate(), 0);
  EXPECT_EQ(planner.terminate(), 0);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Methods, StandIn, testing::Values("all", "most_likely"),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

// Isolated runs: two `bftsmpc run highway` with different methods started together on one
// --domain. Each either returns exactly its solo (in-process) result with exit code 0, or refuses
// clearly (a non-zero exit code and a message naming the domain or the other run); never a wrong
// result with exit code 0. Repeated, since which of the outcomes happens depends on timing.
TEST(ConcurrentRuns, OnOneDomainEachEqualsItsSoloRunOrRefusesClearly) {
  const int domain = 47;
  const std::vector<std::string> methods = {"inverse_plausibility", "tightening"};
  int completed = 0, refused = 0;
  for (int round = 0; round < 3; ++round) {
    std::vector<std::unique_ptr<test::Process>> procs;
    std::vector<std::string> dirs;
    for (const auto& m : methods) {
      dirs.push_back(test::temp_dir("concurrent-" + std::to_string(round) + "-" + m));
      procs.push_back(std::make_unique<test::Process>(
          std::vector<std::string>{test::bin("bftsmpc"), "run", "highway", "--method", m, "--domain",
                                   std::to_string(domain), "--no-plots", "--out", dirs.back() + "/out"},
          dirs.back() + "/launcher.log"));
    }
    for (std::size_t i = 0; i < methods.size(); ++i) {
      SCOPED_TRACE("round " + std::to_string(round) + ", " + methods[i] + ": " + dirs[i]);
      ASSERT_TRUE(procs[i]->wait_exit(180s));
      std::ifstream in(dirs[i] + "/launcher.log");
      const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (procs[i]->exit_code() == 0) {
        ++completed;
        const json got = read_json(dirs[i] + "/out/summary.json");
        const InProcess& want = in_process("highway", methods[i]);
        for (const char* k : kMetricKeys) EXPECT_EQ(got[k], want.summary[k]) << "summary key " << k << "\n" << log;
      } else {
        ++refused;
        const bool names_it = log.find("domain " + std::to_string(domain)) != std::string::npos ||
                              log.find("run ") != std::string::npos;
        EXPECT_TRUE(names_it) << "a refusal must name the domain or the other run:\n" << log;
      }
    }
  }
  std::printf("concurrent launches: %d completed with the solo result, %d refused\n", completed, refused);
}
