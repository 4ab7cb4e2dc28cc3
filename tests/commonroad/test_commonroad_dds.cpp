// A CommonRoad file through the four DDS services with the real launcher: all five methods
// complete, the goal is reported, and every method's metrics equal the in-process run's (lockstep
// runs are deterministic, so the DDS path must not change a number). Domain 47.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/scenario/runner.hpp"
#include "launcher_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kDomain = 47;
const std::string kFile = std::string(BFTSMPC_SCENARIOS_DIR) + "/commonroad/DEU_Test-1_1_T-1.xml";

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  if (in) in >> j;
  return j;
}

}  // namespace

TEST(CommonRoadDds, CompareAndRunAsInProcess) {
  const std::string dir = fs::temp_directory_path() / ("bftsmpc-commonroad-dds-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto r = test::run_launcher({"compare", kFile, "--domain", std::to_string(kDomain), "--no-plots", "--out", dir + "/out"},
                                    dir + "/launcher.log", 240s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("goal: "), std::string::npos) << r.output;
  auto sc = scenario::load_scenario(kFile);
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  for (belief::RiskMethod m : belief::all_risk_methods()) {
    const std::string name(belief::to_string(m));
    json s = read_json(dir + "/out/" + name + "/summary.json");
    ASSERT_TRUE(s.is_object()) << "no summary for " << name << "\n" << r.output;
    EXPECT_EQ(s.value("status", ""), "completed") << name << ": " << s.dump(2);
    EXPECT_EQ(s.value("steps", 0), sc->simulation.steps) << name;
    ASSERT_TRUE(s.contains("goal")) << name;
    auto in = scenario::run_in_process(sc.value(), {m, sc->seed, sc->planner.size_law}, nullptr);
    ASSERT_TRUE(in.ok()) << in.error().message;
    EXPECT_NEAR(s.value("j_sim", -1.0), in->metrics.j_sim, 1e-6 * std::max(1.0, in->metrics.j_sim)) << name;
    EXPECT_EQ(s.value("collisions", -1), in->metrics.collisions) << name;
    EXPECT_EQ(s.value("safety_violations", -1), in->metrics.safety_violations) << name;
    EXPECT_EQ(s["goal"].value("reached", false), in->goal->reached) << name;
  }

  // `bftsmpc run` on another file (2018b) prints the goal line (one test: the domain is its own).
  const std::string us101 = std::string(BFTSMPC_SCENARIOS_DIR) + "/commonroad/USA_US101-3_3_T-1.xml";
  const auto run = test::run_launcher({"run", us101, "--domain", std::to_string(kDomain), "--no-plots", "--out", dir + "/run"},
                                      dir + "/run.log", 120s);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("bftsmpc run: USA_US101-3_3_T-1, method inverse_plausibility"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("  goal               "), std::string::npos) << run.output;
  EXPECT_EQ(read_json(dir + "/run/summary.json").value("steps", 0), 15) << run.output;
  fs::remove_all(dir);
}
