#pragma once
// The in-process run of a shipped scenario as the reference of the DDS process tests (e2e,
// shards): its summary and its record's step lines, computed once per (scenario, method), and
// the summary keys that must be equal exactly. Needs BFTSMPC_SCENARIOS_DIR.

#include <gtest/gtest.h>

#include <istream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bftsmpc/scenario/runner.hpp"

namespace bftsmpc::test {

struct InProcess {
  nlohmann::json summary;
  std::vector<nlohmann::json> steps;  // record lines of type "step"
};

/// The record lines of type "step", without solve_ms (the solve's wall time: the only field
/// allowed to differ).
inline std::vector<nlohmann::json> step_lines(std::istream& in) {
  std::vector<nlohmann::json> out;
  std::string line;
  while (std::getline(in, line)) {
    nlohmann::json j = nlohmann::json::parse(line);
    if (j["type"] == "step") {
      j.erase("solve_ms");
      out.push_back(j);
    }
  }
  return out;
}

/// The in-process run of scenarios/SCENARIO.yaml with `method`, computed once per process.
inline const InProcess& in_process(const std::string& scenario, const std::string& method) {
  static std::map<std::string, InProcess> cache;
  const std::string key = scenario + "/" + method;
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  auto sc = scenario::load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/" + scenario + ".yaml");
  EXPECT_TRUE(sc.ok()) << (sc.ok() ? "" : sc.error().message);
  scenario::RunOptions opt{belief::parse_risk_method(method).value(), sc->seed, sc->planner.size_law};
  std::stringstream rec;
  auto r = scenario::run_in_process(sc.value(), opt, &rec);
  EXPECT_TRUE(r.ok());
  InProcess ip;
  ip.summary = scenario::to_json(r.value());
  ip.steps = step_lines(rec);
  return cache[key] = ip;
}

/// The summary keys a DDS run must reproduce exactly (doubles compared bit for bit).
inline const char* const kMetricKeys[] = {"scenario",       "method",       "seed",          "steps",
                                          "j_sim",          "collisions",   "collisions_ev_moving", "collisions_ev_standing",
                                          "safety_violations", "min_safety_value",
                                          "min_distance_m", "mean_speed_mps", "progress_m",  "min_speed_mps",
                                          "tp_collisions",  "tp_safety_violations", "degraded_steps", "status_counts",
                                          "overtake_time_s"};

}  // namespace bftsmpc::test
