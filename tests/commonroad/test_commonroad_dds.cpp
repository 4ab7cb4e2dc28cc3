// A CommonRoad file through the four DDS services with the real launcher (`bftsmpc run FILE.xml`):
// all five methods complete, the goal is printed and in summary.json, and every method's metrics
// equal the in-process run's (lockstep runs are deterministic, so the DDS path must not change a
// number). Domain 38.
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

constexpr int kDomain = 38;
const std::string kFile = std::string(BFTSMPC_SCENARIOS_DIR) + "/commonroad/DEU_Test-1_1_T-1.xml";

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  if (in) in >> j;
  return j;
}

/// Waits (deadline 90 s) until `bftsmpc domains` sees no bftsmpc service on kDomain: the services
/// of the previous run go on announcing themselves for a moment after their launcher returned, and
/// the launcher refuses a busy domain. Each probe is a discovery window of its own, not a sleep.
bool wait_domain_free(const std::string& log) {
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  const std::string range = std::to_string(kDomain) + ".." + std::to_string(kDomain);
  while (std::chrono::steady_clock::now() < deadline) {
    const auto r = test::run_launcher({"domains", "--range", range}, log, 30s);
    if (r.exit_code == 0 && r.output.find("1 of 1 domains in " + range + " free") != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST(CommonRoadDds, AllFiveMethodsAsInProcess) {
  // One `bftsmpc run` per method (fresh services each), not `compare`: under heavy load a stage
  // of `compare`'s shared services can stay bound to the previous run (README, known limitations).
  const std::string dir = fs::temp_directory_path() / ("bftsmpc-commonroad-dds-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto sc = scenario::load_scenario(kFile);
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  for (belief::RiskMethod m : belief::all_risk_methods()) {
    const std::string name(belief::to_string(m));
    ASSERT_TRUE(wait_domain_free(dir + "/domains.log")) << "DDS domain " << kDomain << " stayed busy for 90 s: "
                                                        << test::read_text(dir + "/domains.log");
    const auto r = test::run_launcher({"run", kFile, "--method", name, "--domain", std::to_string(kDomain), "--no-plots",
                                       "--out", dir + "/" + name},
                                      dir + "/" + name + ".log", 120s);
    ASSERT_EQ(r.exit_code, 0) << name << "\n" << r.output;
    EXPECT_NE(r.output.find("bftsmpc run: DEU_Test-1_1_T-1, method " + name), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("  goal               not reached"), std::string::npos) << r.output;
    json s = read_json(dir + "/" + name + "/summary.json");
    ASSERT_TRUE(s.is_object()) << "no summary for " << name << "\n" << r.output;
    EXPECT_EQ(s.value("status", ""), "completed") << name << ": " << s.dump(2);
    EXPECT_EQ(s.value("steps", 0), sc->simulation.steps) << name;
    ASSERT_TRUE(s.contains("goal")) << name;
    auto in = scenario::run_in_process(sc.value(), {m, sc->seed, sc->planner.size_law}, nullptr);
    ASSERT_TRUE(in.ok()) << in.error().message;
    EXPECT_NEAR(s.value("j_sim", -1.0), in->metrics.j_sim, 1e-6 * std::max(1.0, in->metrics.j_sim)) << name;
    EXPECT_EQ(s.value("collisions", -1), in->metrics.collisions) << name;
    EXPECT_EQ(s.value("safety_violations", -1), in->metrics.safety_violations) << name;
    EXPECT_EQ(s.value("degraded_steps", -1), in->degraded_steps) << name;
    EXPECT_EQ(s["goal"].value("reached", true), in->goal->reached) << name;
  }
  fs::remove_all(dir);
}
