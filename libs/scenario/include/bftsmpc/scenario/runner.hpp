#pragma once
// Closed-loop runs: World + DecisionPipeline, step by step, with the recording of every step
// (JSON Lines, format in docs/scenarios.md "Recording") and the run summary.
//
// Thread-safety: run_scenario is reentrant for distinct worlds/pipelines (planner solves are
// serialised process-wide by libs/planner).

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/stats.hpp"
#include "bftsmpc/scenario/criticality.hpp"
#include "bftsmpc/scenario/goal.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/risk_audit.hpp"
#include "bftsmpc/scenario/world.hpp"

namespace bftsmpc::scenario {

struct RunOptions {
  belief::RiskMethod method = belief::RiskMethod::inverse_plausibility;
  std::uint64_t seed = 1;
  SizeLaw size_law = SizeLaw::confidence_region;
};

struct RunSummary {
  std::string scenario;
  std::string method;
  std::string size_law;
  std::uint64_t seed = 0;
  MetricsSummary metrics;
  /// Steps whose plan did not meet every constraint (planner status degraded_soft or
  /// fallback_brake).
  int degraded_steps = 0;
  /// Count per planner status name.
  std::map<std::string, int> status_counts;
  Summary solve_ms;
  double wall_s = 0.0;
  /// Step (time) at which the EV's x first exceeds each TP's x (overtaken), −1 if never.
  std::vector<double> overtake_time_s;
  /// J_sim split into its terms (metrics.hpp CostTerms); they sum to metrics.j_sim up to rounding.
  CostTerms j_terms;
  /// TTC, DRAC, PET per TP and over the run (criticality.hpp).
  RunCriticality criticality;
  /// The risk audit of the run's constraints (risk_audit.hpp).
  RiskAudit risk_audit = empty_risk_audit();
  /// Whether (when, where, how fast) the EV reached the scenario's goal; nullopt without a goal.
  std::optional<GoalOutcome> goal;
};

/// The cost weights of a scenario's J_sim: the planner config's Q, R, S and reference.
CostWeights cost_weights(const Scenario& scenario);

/// Writes the header line of a recording: the scenario's static data (road, ego, TPs with their
/// candidate paths, evidence sources) and the run's method, seed, size law.
void write_record_header(std::ostream& out, const Scenario& scenario, const RunOptions& options);
/// One step line: observation, decision, metrics after the step, true TP states after the step.
void write_record_step(std::ostream& out, const Observation& observation, const Decision& decision,
                       const StepMetrics& metrics, const World& world_after);

/// Runs the scenario to its end. `record` may be null (no recording). `wall_clock` measures wall_s
/// (null: steady clock). Errors: the pipeline's errors, with the step index; then `partial` (if
/// not null) receives the summary of the steps that ran (metrics.steps = their number).
Result<RunSummary> run_scenario(const Scenario& scenario, const RunOptions& options, DecisionPipeline& pipeline,
                                std::ostream* record, const Clock* wall_clock = nullptr,
                                RunSummary* partial = nullptr);

/// run_scenario with an InProcessPipeline.
Result<RunSummary> run_in_process(const Scenario& scenario, const RunOptions& options, std::ostream* record);

/// summary.json: scenario, method, seed, size_law, steps, j_sim, collisions, collisions_ev_moving,
/// collisions_ev_standing (metrics.hpp), safety_violations, min_safety_value, min_distance_m,
/// mean_speed_mps, progress_m, degraded_steps, solve_ms{median,p99,max}, wall_s, status_counts, overtake_time_s,
/// j_terms{speed,lateral,lateral_speed,input,input_rate}, criticality{min_ttc_s, max_drac_mps2, min_pet_s,
/// tps[{min_ttc_s, max_drac_mps2, pet_s}] in TP order}, risk_audit[{beta_lo, beta_hi, constraints, outside,
/// sum_allotted_outside, sum_scale}] (docs/scenarios.md "summary.json"). Non-finite numbers → null.
/// and with a goal goal{reached, time_s (null if not reached), x_m, y_m, speed_mps}. Non-finite numbers → null.
nlohmann::json to_json(const RunSummary& summary);

/// Inverse of to_json (null numbers read back as +inf for minima and TTC/PET, −1 for overtake times).
/// Errors: a missing or mistyped field (names it).
Result<RunSummary> summary_from_json(const nlohmann::json& j);

/// "reached at t = 3.0 s, (31.2, -0.4) m, 8.12 m/s" or "not reached (at the end: …)".
std::string describe_goal(const GoalOutcome& goal);

/// The paper-style comparison table (one row per summary), then a goal line per run that has a goal.
std::string comparison_table(const std::vector<RunSummary>& runs);

}  // namespace bftsmpc::scenario
