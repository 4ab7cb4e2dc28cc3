#pragma once
// The run specification: everything the decision stages (fusion, risk mapping, planner) need to
// serve one run, and nothing of the world they must not see (true TP behaviour, noise, seeds of
// the sensors, road drawing). The scenario player builds it from the scenario file
// (make_run_spec) and publishes it on the `run_spec` topic; the stage services configure each run
// from it and open no file. The in-process pipeline is built from the same struct, so the two
// paths cannot read different parameters.
//
// Thread-safety: plain value type; the functions are pure.

#include <cstdint>
#include <string>
#include <vector>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/planner/config.hpp"
#include "bftsmpc/planner/types.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// A traffic participant as the stages know it. Index in RunSpec::tps = the wire's tp_id.
struct RunTp {
  std::string name;  ///< the scenario's TP id, for messages
  planner::TpType type = planner::TpType::vehicle;
  double length_m = 5.0;
  double width_m = 2.0;
  /// Candidate names; index = candidate_index, bit i of the focal-set masks. 1..16 entries.
  std::vector<std::string> candidates;
};

/// An evidence source and the model that turns its samples into an opinion (docs/maths.md §2).
/// Index in RunSpec::sources = the wire's source_id.
struct SourceModel {
  std::string name;
  /// scripted: every sample is a mass function (singletons + Θ); measurement: every sample is
  /// the measured position's lateral offset from each candidate path, turned into likelihood
  /// beliefs with likelihood_std_m, perturbation uncertainty and Shafer discounting.
  EvidenceKind kind = EvidenceKind::scripted;
  /// TPs (indices into RunSpec::tps) this source reports on at every step.
  std::vector<std::size_t> tps;
  double likelihood_std_m = 1.0;       ///< measurement: σ of the likelihood, > 0
  double discount_rate = 0.0;          ///< measurement: Shafer discount rate, [0, 1]
  double perturbation_gain = 0.02;     ///< measurement: perturbation-uncertainty gain, >= 0
  int perturbation_window_steps = 10;  ///< measurement: window of the perturbation estimate, >= 1
};

/// One EV of a run with several EVs (multi_ev.hpp): its id, the TP the other EVs see it as, and
/// its own planning problem.
struct RunEv {
  std::string id;
  std::size_t tp = 0;  ///< index into RunSpec::tps
  planner::PlannerConfig planner;
  /// μ it states with a plan that met every constraint (stated_plan_uncertainty, multi_ev.hpp).
  double plan_uncertainty = 0.1;
};

/// The EV id of a single-EV run (and of the scenario's `ego` among several EVs).
inline constexpr const char* kDefaultEvId = "ev0";

enum class RunMode { lockstep, realtime };
const char* to_string(RunMode mode);
/// "lockstep" | "realtime"; the error names the value.
Result<RunMode> parse_run_mode(const std::string& name);

struct RunSpec {
  /// Identifies the run on the wire; samples of other runs are ignored. 0 = not set.
  std::uint32_t run_id = 0;
  std::string scenario;  ///< the scenario's name (not a path: stages open no file)
  RunMode mode = RunMode::lockstep;
  std::uint64_t seed = 1;
  int total_steps = 1;
  double step_s = 0.2;  ///< control period T
  std::vector<RunTp> tps;
  std::vector<SourceModel> sources;
  /// WBF time update of the previous estimate with the fused evidence (docs/maths.md §2 step 5).
  bool fusion_time_update = false;
  belief::RiskMethod method = belief::RiskMethod::inverse_plausibility;
  belief::RiskParams risk;
  /// The planning problem (planner_problem_fields lists which fields belong to it) on top of
  /// solver settings. In a spec made by make_run_spec the solver settings are the library's
  /// defaults, with the lockstep limits (apply_lockstep_limits) in lockstep mode.
  planner::PlannerConfig planner;
  /// Several EVs: every EV in EV order (ev0 first, its planner equal to `planner`); empty for a
  /// single-EV run (EV kDefaultEvId planned with `planner`). multi_ev.hpp makes it and the view of
  /// one EV (ev_view).
  std::vector<RunEv> evs;
};

/// The run specification of a scenario run. `size_law` overrides the scenario's planner.size_law.
/// Precondition: `scenario` was validated by the loader.
RunSpec make_run_spec(const Scenario& scenario, belief::RiskMethod method, SizeLaw size_law, std::uint64_t seed,
                      RunMode mode, std::uint32_t run_id);

/// Checks the spec's consistency (what a decoder cannot see field by field): 1..16 candidates and
/// unique names per TP, source TP indices in range, every TP reported by at least one source, the
/// risk parameters, the planner config (planner::validate), horizon and step period consistent
/// with the planner's. Errors name every offending field and value, all at once.
Status validate(const RunSpec& spec);

/// The planning-problem fields, the one list: calls f(name, a.field, b.field) for each (the wire
/// type msg::RunSpecPlanner has the same names, so the codec visits it with PlannerConfig).
template <typename A, typename B, typename F>
void for_each_problem_field(A& a, B& b, F&& f) {
  f("sample_time_s", a.sample_time_s, b.sample_time_s);
  f("horizon_steps", a.horizon_steps, b.horizon_steps);
  f("q_diag", a.q_diag, b.q_diag);
  f("p_diag", a.p_diag, b.p_diag);
  f("r_diag", a.r_diag, b.r_diag);
  f("s_diag", a.s_diag, b.s_diag);
  f("v_ref_mps", a.v_ref_mps, b.v_ref_mps);
  f("lane_centre_y_m", a.lane_centre_y_m, b.lane_centre_y_m);
  f("lane_centres_m", a.lane_centres_m, b.lane_centres_m);
  f("y_min_m", a.y_min_m, b.y_min_m);
  f("y_max_m", a.y_max_m, b.y_max_m);
  f("vx_min_mps", a.vx_min_mps, b.vx_min_mps);
  f("vx_max_mps", a.vx_max_mps, b.vx_max_mps);
  f("vy_min_mps", a.vy_min_mps, b.vy_min_mps);
  f("vy_max_mps", a.vy_max_mps, b.vy_max_mps);
  f("ax_min_mps2", a.ax_min_mps2, b.ax_min_mps2);
  f("ax_max_mps2", a.ax_max_mps2, b.ax_max_mps2);
  f("ay_min_mps2", a.ay_min_mps2, b.ay_min_mps2);
  f("ay_max_mps2", a.ay_max_mps2, b.ay_max_mps2);
  f("ev_length_m", a.ev_length_m, b.ev_length_m);
  f("ev_width_m", a.ev_width_m, b.ev_width_m);
  f("size_law", a.size_law, b.size_law);
  f("footprint_enclosing_factor", a.footprint_enclosing_factor, b.footprint_enclosing_factor);
  f("beta_cap", a.beta_cap, b.beta_cap);
  f("degraded_choice", a.degraded_choice, b.degraded_choice);
  f("linear_solver", a.linear_solver, b.linear_solver);
}

/// Copies the planning-problem fields (the ones the run spec carries on the wire: T, N, weights,
/// reference, lanes, bounds, EV footprint, size law, footprint factor, β cap, degraded choice,
/// linear solver) from `problem` into `settings` and returns it; every other field (solver
/// settings: multistart, tolerances, time limits) stays as in `settings`.
planner::PlannerConfig with_problem(planner::PlannerConfig settings, const planner::PlannerConfig& problem);
/// The names of the planning-problem fields (as with_problem copies them) where `a` and `b`
/// differ, e.g. to reject a planner service config that sets part of the run's problem.
std::vector<std::string> problem_fields_differing(const planner::PlannerConfig& a, const planner::PlannerConfig& b);

/// Lockstep determinism: a CPU- or wall-time limit that binds depends on the machine's load, and
/// a different plan at one step changes the rest of the closed-loop run; so in lockstep the
/// per-solve limit is 10 s and the per-step budget 60 s (max_iterations still bounds each solve).
/// Real-time runs keep the configured limits.
planner::PlannerConfig apply_lockstep_limits(planner::PlannerConfig config);

}  // namespace bftsmpc::scenario
