// End-to-end: both scenarios, all five methods, in-process, with the scenario's seed and size law;
// the paper's qualitative outcomes (section IV) as the issue states them.
//
// Each run takes seconds (75-80 planner steps with five initial guesses each), and CTest runs every
// test case in its own process, so the summaries are cached on disk (keyed by the scenario file's
// content, method, seed and size law) and shared by the test cases; a stale cache cannot be used
// because the key changes with the file and with the test binary.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "bftsmpc/scenario/claims.hpp"
#include "bftsmpc/scenario/runner.hpp"

using namespace bftsmpc;
using namespace bftsmpc::scenario;
namespace fs = std::filesystem;

namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const Scenario& shipped(const std::string& name) {
  static std::map<std::string, Scenario> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    auto r = load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/" + name + ".yaml");
    if (!r) throw std::runtime_error(r.error().message);
    // CTest runs this suite a second time with the other linear solver (libs/scenario/CMakeLists.txt).
    if (const char* solver = std::getenv("BFTSMPC_TEST_LINEAR_SOLVER")) {
      auto s = planner::parse_linear_solver(solver);
      if (!s) throw std::runtime_error("BFTSMPC_TEST_LINEAR_SOLVER: " + s.error().message);
      r.value().planner.linear_solver = s.value();
    }
    it = cache.emplace(name, r.value()).first;
  }
  return it->second;
}

RunSummary run_cached(const std::string& name, belief::RiskMethod method) {
  const Scenario& sc = shipped(name);
  std::string text = read(std::string(BFTSMPC_SCENARIOS_DIR) + "/" + name + ".yaml");
  std::ostringstream key;
  key << name << "-" << belief::to_string(method) << "-" << sc.seed << "-" << to_string(sc.planner.size_law) << "-"
      << planner::to_string(sc.planner.linear_solver) << "-"
      << std::hex << std::hash<std::string>{}(text) << "-"
      // The test binary is relinked whenever the scenario, belief or planner code changes.
      << fs::last_write_time("/proc/self/exe").time_since_epoch().count();
  fs::path dir = fs::path(BFTSMPC_E2E_CACHE_DIR);
  fs::create_directories(dir);
  fs::path file = dir / (key.str() + ".json");
  if (fs::exists(file)) {
    auto s = summary_from_json(nlohmann::json::parse(read(file.string())));
    if (s) return s.value();
  }
  auto r = run_in_process(sc, RunOptions{method, sc.seed, sc.planner.size_law}, nullptr);
  if (!r) throw std::runtime_error(r.error().message);
  fs::path tmp = file;
  tmp += ".tmp" + std::to_string(::getpid());
  std::ofstream(tmp) << to_json(r.value()).dump() << "\n";
  fs::rename(tmp, file);  // atomic: concurrent test processes never read half a file
  return r.value();
}

std::map<std::string, RunSummary> all_methods(const std::string& name) {
  std::map<std::string, RunSummary> out;
  for (auto m : belief::all_risk_methods()) out[std::string(belief::to_string(m))] = run_cached(name, m);
  return out;
}

ClaimResult claim(const std::string& scenario_name, const std::string& claim_name) {
  for (const auto& c : evaluate_claims(scenario_name, all_methods(scenario_name)))
    if (c.name == claim_name) return c;
  ADD_FAILURE() << "no claim " << claim_name;
  return {};
}

}  // namespace

TEST(ScenarioHighwayE2E, EveryMethodRunsToTheEndWithFiniteResults) {
  for (const auto& [m, s] : all_methods("highway")) {
    EXPECT_EQ(s.metrics.steps, shipped("highway").simulation.steps) << m;
    EXPECT_TRUE(std::isfinite(s.metrics.j_sim)) << m;
    EXPECT_GT(s.metrics.progress_m, 100.0) << m;
    EXPECT_EQ(s.status_counts.count("fallback_brake"), 0u) << m;
  }
}

TEST(ScenarioHighwayE2E, InversePlausibilityNoCollisionNoSafetyViolation) {
  auto c = claim("highway", "ip_safe");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioHighwayE2E, TighteningNoCollisionNoSafetyViolation) {
  auto c = claim("highway", "ct_safe");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioHighwayE2E, AllIsMarkedlySlowerThanBothNewMethods) {
  auto c = claim("highway", "all_slower");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioHighwayE2E, AllCostsMoreThanBothNewMethods) {
  auto c = claim("highway", "all_costlier");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioHighwayE2E, MostLikelyViolatesTheSafetyDistanceOfTp2) {
  auto c = claim("highway", "most_likely_violates_tp2");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioIntersectionE2E, EveryMethodRunsToTheEndWithFiniteResults) {
  for (const auto& [m, s] : all_methods("intersection")) {
    EXPECT_EQ(s.metrics.steps, shipped("intersection").simulation.steps) << m;
    EXPECT_TRUE(std::isfinite(s.metrics.j_sim)) << m;
    EXPECT_GT(s.metrics.progress_m, 40.0) << m;  // every method gets through the intersection
    EXPECT_EQ(s.status_counts.count("fallback_brake"), 0u) << m;
  }
}

// Reproduced since the linearised law keeps every candidate's footprint clear
// (planner::PlannerConfig::linearized_keep_footprint): seed 1, linearized_gaussian, J_ip = 973.8
// below most_likely (1604.6), all (1326.6) and probability (1240.1); it holds in 3 of 4 linearised
// runs, 0 of 4 confidence-region runs (docs/BENCHMARKS.md, "Scenario runs"). Before the floor
// probability ran at 584.5 by planning through its unlikely candidates' footprints, and this test
// was disabled.
TEST(ScenarioIntersectionE2E, InversePlausibilityCheaperThanEachComparisonMethod) {
  auto c = claim("intersection", "ip_cheapest");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioIntersectionE2E, TighteningCheaperThanEachComparisonMethod) {
  auto c = claim("intersection", "ct_cheapest");
  EXPECT_TRUE(c.holds) << c.detail;
}

TEST(ScenarioRecording, RecordAndPlotsExistAfterARunOfEachScenario) {
  // A run writes its JSON Lines record; plots/plot_run.py turns it into the four PNGs, and two runs
  // into the comparison PNGs as well.
  for (const std::string name : {"highway", "intersection"}) {
    Scenario sc = shipped(name);
    sc.simulation.steps = 10;
    fs::path base = fs::path(BFTSMPC_E2E_CACHE_DIR) / ("plots-" + name + "-" + std::to_string(::getpid()));
    std::vector<fs::path> dirs;
    for (auto method : {belief::RiskMethod::tightening, belief::RiskMethod::most_likely}) {
      fs::path dir = base / std::string(belief::to_string(method));
      fs::create_directories(dir);
      {
        std::ofstream rec(dir / "record.jsonl");
        auto r = run_in_process(sc, RunOptions{method, 1, SizeLaw::confidence_region}, &rec);
        ASSERT_TRUE(r.ok()) << r.error().message;
      }
      std::ifstream in(dir / "record.jsonl");
      std::string line;
      int steps = 0;
      bool header = false, summary = false;
      while (std::getline(in, line)) {
        auto j = nlohmann::json::parse(line);
        std::string type = j.at("type");
        header |= type == "header";
        summary |= type == "summary";
        if (type == "step") {
          ++steps;
          ASSERT_EQ(j.at("tps").size(), sc.tps.size());
          EXPECT_EQ(j.at("tps")[0].at("predictions").size(), sc.tps[0].candidates.size());
          EXPECT_EQ(j.at("tps")[0].at("risk").size(), sc.tps[0].candidates.size());
          EXPECT_TRUE(j.at("tps")[1].at("opinion").contains("uncertainty"));
        }
      }
      EXPECT_TRUE(header) << name;
      EXPECT_TRUE(summary) << name;
      EXPECT_EQ(steps, 10) << name;
      dirs.push_back(dir);
    }
    std::string cmd = "/usr/bin/python3 " + std::string(BFTSMPC_SOURCE_DIR) + "/plots/plot_run.py --out '" + base.string() + "'";
    for (const auto& d : dirs) cmd += " '" + d.string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    for (const auto& d : dirs)
      for (const char* png : {"trajectories.png", "beliefs.png", "speed.png", "cost.png"}) {
        ASSERT_TRUE(fs::exists(d / png)) << d << " " << png;
        EXPECT_GT(fs::file_size(d / png), 5000u) << png;
      }
    for (const char* png : {"compare_trajectories.png", "compare_speed.png", "compare_cost.png"})
      EXPECT_TRUE(fs::exists(base / png)) << name << " " << png;
    fs::remove_all(base);
  }
}
