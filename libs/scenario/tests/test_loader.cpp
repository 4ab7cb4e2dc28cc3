// Loader: the shipped scenarios and the minimal fixture load; every kind of bad file gives a clear
// error naming the file, the key path and the line, and never crashes.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "bftsmpc/scenario/scenario.hpp"

using namespace bftsmpc::scenario;

namespace {

std::string data(const std::string& f) { return std::string(BFTSMPC_SCENARIO_TEST_DATA) + "/" + f; }

std::string error_of(const std::string& file) {
  auto r = load_scenario(data(file));
  EXPECT_FALSE(r.ok()) << file << " loaded but should not";
  return r.ok() ? std::string() : r.error().message;
}

}  // namespace

TEST(ScenarioLoader, ShippedHighwayLoads) {
  auto r = load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->name, "highway");
  ASSERT_EQ(r->tps.size(), 2u);
  EXPECT_EQ(r->road.lanes.size(), 3u);
  EXPECT_EQ(r->tps[1].behaviour.size(), 2u);
  EXPECT_DOUBLE_EQ(r->tps[1].behaviour[1].from_s, 4.0);
  EXPECT_EQ(r->tps[1].candidates[r->tps[1].behaviour[1].candidate].name, "change");
  EXPECT_DOUBLE_EQ(r->ego.v_ref_mps, 30.0);
}

TEST(ScenarioLoader, ShippedIntersectionLoads) {
  auto r = load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/intersection.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->tps.size(), 3u);
  EXPECT_EQ(r->tps[0].type, TpType::cyclist);
  EXPECT_EQ(r->tps[2].type, TpType::pedestrian);
  EXPECT_EQ(r->tps[0].candidates.size(), 3u);
  EXPECT_EQ(r->tps[2].candidates.size(), 2u);
}

TEST(ScenarioLoader, ShippedHighwaySensorsLoads) {
  auto r = load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway_sensors.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->evidence.size(), 2u);
  EXPECT_EQ(r->evidence[0].kind, EvidenceKind::measurement);
  EXPECT_EQ(r->evidence[1].tps.size(), 2u);
  EXPECT_DOUBLE_EQ(r->evidence[1].discount_rate, 0.2);
  EXPECT_EQ(r->evidence[0].perturbation_window_steps, 10);
  EXPECT_TRUE(r->fusion.time_update);
}

TEST(ScenarioLoader, MinimalLoadsWithEveryValue) {
  auto r = load_scenario(data("minimal.yaml"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Scenario& s = r.value();
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.simulation.steps, 10);
  EXPECT_DOUBLE_EQ(s.ego.limits.ax_mps2.lo, -9.0);
  EXPECT_EQ(s.ego.reference_lane, 0u);
  EXPECT_EQ(s.tps[0].candidates[1].anchor, Anchor::measured);
  ASSERT_EQ(s.evidence.size(), 1u);
  ASSERT_EQ(s.evidence[0].profiles[0].keyframes.size(), 2u);
  EXPECT_DOUBLE_EQ(s.evidence[0].profiles[0].keyframes[1].masses[0], 0.8);
  EXPECT_DOUBLE_EQ(s.method.gamma, 0.5);
  EXPECT_EQ(s.planner.size_law, SizeLaw::confidence_region);
  EXPECT_EQ(s.planner.degraded_choice, bftsmpc::planner::DegradedChoice::collision_outcome);
}

// planner.degraded_choice may be left out (the planner's default, fail_safe: the shipped scenarios) but a bad value
// is named with its line.
TEST(ScenarioLoader, DegradedChoiceIsOptionalAndChecked) {
  auto r = load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/intersection.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->planner.degraded_choice, bftsmpc::planner::DegradedChoice::fail_safe);
  const std::string msg = error_of("bad_degraded_choice.yaml");
  EXPECT_NE(msg.find("planner.degraded_choice: unknown value 'brake_always' (valid: soft_optimum, collision_outcome, fail_safe)"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("bad_degraded_choice.yaml:66"), std::string::npos) << msg;
}

TEST(ScenarioLoader, MissingFileNamesIt) {
  auto r = load_scenario(data("no_such_file.yaml"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no_such_file.yaml"), std::string::npos);
}

TEST(ScenarioLoader, MissingKeyNamesFileKeyAndLine) {
  std::string e = error_of("bad_missing_key.yaml");
  EXPECT_NE(e.find("bad_missing_key.yaml:6:"), std::string::npos) << e;  // the simulation map's line
  EXPECT_NE(e.find("simulation.steps: missing key"), std::string::npos) << e;
}

TEST(ScenarioLoader, UnknownKeyNamesFileKeyAndLine) {
  std::string e = error_of("bad_unknown_key.yaml");
  EXPECT_NE(e.find("bad_unknown_key.yaml:19: ego.v_reff_mps: unknown key"), std::string::npos) << e;
}

TEST(ScenarioLoader, WrongTypeNamesFileKeyAndLine) {
  std::string e = error_of("bad_wrong_type.yaml");
  EXPECT_NE(e.find("bad_wrong_type.yaml:36: traffic_participants[0].length_m: expected a number, got 'long'"),
            std::string::npos)
      << e;
}

TEST(ScenarioLoader, OutOfRangeNamesValueAndRange) {
  std::string e = error_of("bad_out_of_range.yaml");
  EXPECT_NE(e.find("bad_out_of_range.yaml:59: method.gamma: value 1.5 is out of range (0, 1)"), std::string::npos) << e;
}

TEST(ScenarioLoader, MalformedYamlNamesFileAndLine) {
  std::string e = error_of("bad_malformed.yaml");
  EXPECT_NE(e.find("bad_malformed.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed YAML"), std::string::npos) << e;
  std::string e2 = error_of("bad_not_yaml.yaml");
  EXPECT_NE(e2.find("bad_not_yaml.yaml:"), std::string::npos) << e2;
  EXPECT_NE(e2.find("malformed YAML"), std::string::npos) << e2;
}

TEST(ScenarioLoader, TopLevelNotAMap) {
  std::string e = error_of("bad_top_level.yaml");
  EXPECT_NE(e.find("bad_top_level.yaml:1:"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a map"), std::string::npos) << e;
}

TEST(ScenarioLoader, UnknownCandidateReference) {
  std::string e = error_of("bad_unknown_candidate.yaml");
  EXPECT_NE(e.find("traffic_participants[0].behaviour[0].candidate: unknown candidate 'turn'"), std::string::npos) << e;
}

TEST(ScenarioLoader, MassesMustSumToOne) {
  std::string e = error_of("bad_masses_sum.yaml");
  EXPECT_NE(e.find("evidence.sources[0].profiles[0].keyframes[1]: masses + uncertainty sum to 1.2"), std::string::npos)
      << e;
}

TEST(ScenarioLoader, DuplicateLane) {
  std::string e = error_of("bad_duplicate_lane.yaml");
  EXPECT_NE(e.find("road.lanes[1].name: duplicate lane name 'right'"), std::string::npos) << e;
}

TEST(ScenarioLoader, ReportsAllErrorsAtOnce) {
  std::string e = error_of("bad_many.yaml");
  EXPECT_NE(e.find("simulation.steps: missing key"), std::string::npos) << e;
  EXPECT_NE(e.find("ego.colour: unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("traffic_participants[0].type: unknown value 'truck' (valid: vehicle, cyclist, pedestrian)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("method.gamma: value 1.5 is out of range"), std::string::npos) << e;
  EXPECT_GE(std::count(e.begin(), e.end(), '\n'), 3) << e;
}

TEST(ScenarioLoader, GarbageNeverCrashes) {
  // Every prefix of a valid file is either valid or a clean error.
  std::string text =
      "name: x\ndescription: d\nseed: 1\nsimulation: {step_s: 0.2, steps: 3}\nroad: {lanes: [{name: a, centre_y_m: 0}], "
      "markings: []}\n";
  for (std::size_t n = 0; n <= text.size(); ++n) {
    auto r = parse_scenario(text.substr(0, n), "prefix.yaml");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("prefix.yaml"), std::string::npos);
  }
  for (const char* s : {"", "~", "[]", "42", "name: {a: [1, {b: }]}", "seed: -3", "seed: 1.5", "simulation: 3",
                        "ego: {initial_state: [1,2]}", "traffic_participants: {a: 1}", "evidence: {sources: [1]}"}) {
    auto r = parse_scenario(s, "g.yaml");
    EXPECT_FALSE(r.ok()) << s;
  }
}

TEST(ScenarioLoader, SizeLawNames) {
  EXPECT_EQ(parse_size_law("confidence_region").value(), SizeLaw::confidence_region);
  EXPECT_EQ(parse_size_law("linearized_gaussian").value(), SizeLaw::linearized_gaussian);
  auto bad = parse_size_law("box");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("'box'"), std::string::npos);
}

// planner.linear_solver: optional (default PlannerConfig's), a bad value is named.
TEST(ScenarioLoader, PlannerLinearSolver) {
  std::stringstream minimal;
  minimal << std::ifstream(data("minimal.yaml")).rdbuf();
  ASSERT_NE(minimal.str().find("  horizon_steps: 8\n"), std::string::npos);
  auto load_with = [&](const std::string& line) {
    const auto path = std::filesystem::temp_directory_path() / ("bftsmpc_linear_solver_" + std::to_string(::getpid()) + ".yaml");
    std::ofstream(path) << minimal.str() << line;
    auto r = load_scenario(path.string());
    std::filesystem::remove(path);
    return r;
  };
  ASSERT_TRUE(load_scenario(data("minimal.yaml")).ok());
  EXPECT_EQ(load_scenario(data("minimal.yaml")).value().planner.linear_solver, bftsmpc::planner::PlannerConfig{}.linear_solver);
  auto ok = load_with("  linear_solver: eigen_ldlt\n");
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok.value().planner.linear_solver, bftsmpc::planner::LinearSolver::eigen_ldlt);
  auto bad = load_with("  linear_solver: ma57\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("planner.linear_solver: unknown value 'ma57' (valid: mumps, eigen_ldlt, automatic)"), std::string::npos)
      << bad.error().message;
  // Wrong type and empty value: an error naming the key, never an exception.
  for (const char* line : {"  linear_solver: [mumps]\n", "  linear_solver:\n", "  degraded_choice: {a: 1}\n"}) {
    auto r = load_with(line);
    ASSERT_FALSE(r.ok()) << line;
    EXPECT_NE(r.error().message.find("planner."), std::string::npos) << line << ": " << r.error().message;
  }
}

// The shared strict reader's rules as the scenario format sees them: a duplicate key is named at
// its own line, an empty value is a wrong type at the key's line (not "missing", not the next line).
TEST(ScenarioLoader, DuplicateKeyAndEmptyValue) {
  std::stringstream minimal;
  minimal << std::ifstream(data("minimal.yaml")).rdbuf();
  std::string text = minimal.str();
  const std::string line = "  horizon_steps: 8\n";
  const auto at = text.find(line);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, line.size(), "  horizon_steps:\n");
  text += "seed: 8\n";
  auto r = parse_scenario(text, "dup.yaml");
  ASSERT_FALSE(r.ok());
  const std::string& e = r.error().message;
  EXPECT_NE(e.find("dup.yaml:65: planner.horizon_steps: expected an integer, got nothing (null)"), std::string::npos) << e;
  EXPECT_NE(e.find("dup.yaml:67: seed: duplicate key"), std::string::npos) << e;
  EXPECT_EQ(e.find("missing key"), std::string::npos) << e;
}

// Inputs the scenario loader fuzz target (fuzz/) found: a list item whose key another check reads
// directly was missing, and yaml-cpp threw InvalidNode out of the loader (std::terminate in
// bftsmpc-sim). Each must be a clear error naming the missing key.
TEST(ScenarioLoader, FuzzFoundMissingKeysInListItemsAreErrors) {
  const std::string dir = std::string(BFTSMPC_SCENARIOS_DIR) + "/../fuzz/regressions/fuzz_scenario_loader/";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"behaviour_segment_without_candidate.yaml", "traffic_participants[1].behaviour[1].candidate: missing key"},
      {"source_without_kind.yaml", "evidence.sources[0]: expected a map with a 'kind'"},
      {"profile_without_tp.yaml", "evidence.sources[0].profiles[0].tp: missing key"},
  };
  for (const auto& [file, message] : cases) {
    auto r = load_scenario(dir + file);
    ASSERT_FALSE(r.ok()) << file;
    EXPECT_NE(r.error().message.find(message), std::string::npos) << file << ":\n" << r.error().message;
  }
}
