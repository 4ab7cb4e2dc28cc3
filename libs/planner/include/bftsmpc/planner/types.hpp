#pragma once
// Plain data exchanged with the SMPC planner: ego state, traffic participants (TPs) with their
// candidate predictions and risk parameters, and the plan result. No Ipopt, no DDS.
//
// Frame and units: x longitudinal [m], y lateral [m] (positive to the left), velocities [m/s],
// accelerations [m/s^2]. Prediction step k = 1..N is at time k*T after the current state.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace bftsmpc::planner {

/// Ego vehicle (EV) state xi = [x, v_x, y, v_y] of the double integrator (docs/maths.md §5).
struct EgoState {
  double x_m = 0.0;
  double vx_mps = 0.0;
  double y_m = 0.0;
  double vy_mps = 0.0;

  Eigen::Vector4d as_vector() const { return {x_m, vx_mps, y_m, vy_mps}; }
  static EgoState from_vector(const Eigen::Vector4d& v) { return {v(0), v(1), v(2), v(3)}; }
};

/// Kind of traffic participant; selects the default prediction noise (docs/maths.md §5).
enum class TpType { vehicle, cyclist, pedestrian };
const char* to_string(TpType type);

/// Risk parameters of one candidate, as computed by the belief engine (libs/belief), mirrored
/// here so that the planner does not depend on it.
///  - beta: required probability that the EV is collision-free w.r.t. this candidate, in [0, 1].
///    Values above PlannerConfig::beta_cap are capped (beta -> 1 makes the problem infeasible).
///  - scale: ellipse-matrix factor A' = scale * A of the constraint-tightening (CT) method
///    (docs/maths.md §4), > 0 and finite; 1 for every other method. scale < 1 grows the keep-out ellipse.
///  - active: false drops the candidate (e.g. "most likely" method, or CT with mu -> 0).
struct CandidateRisk {
  double beta = 0.85;
  double scale = 1.0;
  bool active = true;
};

/// Nominal prediction of one candidate trajectory of a TP for k = 1..N.
///  - positions_m[k-1]: predicted centre (x, y) at step k. At least N entries (extra ones ignored).
///  - position_covariance_m2[k-1]: 2x2 covariance of (x, y) at step k, symmetric positive
///    semi-definite. At least N entries. Use predict_along_reference() (prediction.hpp) to make both.
struct CandidatePrediction {
  std::vector<Eigen::Vector2d> positions_m;
  std::vector<Eigen::Matrix2d> position_covariance_m2;
};

/// One candidate trajectory with its risk parameters.
struct TpCandidate {
  CandidatePrediction prediction;
  CandidateRisk risk;
};

/// One traffic participant as the planner sees it. length_m is along x, width_m along y (the
/// footprint is treated as axis-aligned, as in the paper's ellipse constraints).
struct TrafficParticipant {
  int id = 0;
  TpType type = TpType::vehicle;
  double length_m = 5.0;
  double width_m = 2.0;
  std::vector<TpCandidate> candidates;
};

/// What the planner tracks this step (cost (10): xi_ref = [0, v_ref, y_lane, 0]) and where the
/// lanes are (used for the "swing into an adjacent lane" initial guesses).
struct PlanReference {
  double v_ref_mps = 30.0;
  double lane_centre_y_m = 1.75;
  /// Lane centres of the road [m], any order; may be empty (then no swing guesses).
  std::vector<double> lane_centres_m;
};

/// Outcome class of one planning step. Every status comes with a finite command.
enum class PlanStatus {
  optimal,              ///< Ipopt converged, every collision constraint met to tolerance.
  degraded_acceptable,  ///< Only Ipopt's "acceptable" level or an iteration/CPU limit was reached,
                        ///< or the step deadline stopped a solve (PlanResult::deadline_hit), but
                        ///< the plan satisfies all constraints to tolerance.
  degraded_soft,        ///< A constraint could not be met: the slack of a soft collision
                        ///< constraint is > 0, or the state bounds had to be relaxed because the
                        ///< initial state is outside them. See reason.
  fallback_brake,       ///< No usable solution (solver failure, non-finite numbers, invalid input):
                        ///< emergency braking along the lane centre.
};
const char* to_string(PlanStatus status);

/// Initial guesses of the multistart (docs/maths.md §5: local minima decide the comparison).
enum class InitialGuess {
  shifted,       ///< previous solution shifted by one step (skipped on the first step / after reset)
  lane_keeping,  ///< track v_ref in the reference lane
  braking,       ///< strong braking in the reference lane
  swing_left,    ///< change into the adjacent lane with the next larger y (if the road has one)
  swing_right,   ///< change into the adjacent lane with the next smaller y (if the road has one)
};
const char* to_string(InitialGuess guess);

/// Result of Planner::plan(). All numbers are finite whatever the status.
struct PlanResult {
  /// Command to apply now: u_0 = (a_x, a_y) [m/s^2], within the configured input bounds.
  Eigen::Vector2d u0 = Eigen::Vector2d::Zero();
  /// Planned states xi_0..xi_N (xi_0 = the given ego state), N+1 entries.
  std::vector<EgoState> states;
  /// Planned inputs u_0..u_{N-1}, N entries.
  std::vector<Eigen::Vector2d> inputs;
  PlanStatus status = PlanStatus::fallback_brake;
  /// Empty when optimal; otherwise why the step is degraded, naming the values involved.
  std::string reason;
  /// Ipopt iterations of the winning solve, and summed over all initial guesses.
  int iterations = 0;
  int iterations_total = 0;
  /// Wall time of the whole step (all guesses, incl. waiting for the process-wide solver lock) [ms].
  double solve_ms = 0.0;
  /// Value of cost (10) of the plan (without slack penalty).
  double cost = 0.0;
  /// Largest collision-constraint violation of the plan in ellipse-function units (0 if all met).
  double max_violation = 0.0;
  /// Which initial guess gave the plan (meaningless for fallback_brake), how many Ipopt solves
  /// ran, and how many guesses went through the cheap basin probe (MultistartMode).
  InitialGuess winning_guess = InitialGuess::lane_keeping;
  int guesses_solved = 0;
  int guesses_probed = 0;
  /// Collision-constraint rows in the problem after dropping inactive/unreachable ones.
  int constraint_rows = 0;
  /// The step deadline (PlannerConfig::step_time_budget_s with deadline_in_solver) stopped an
  /// Ipopt solve of this step. Then no further solve ran, the status is not optimal, and reason
  /// starts with "step deadline hit" (docs/planner.md, "Step deadline").
  bool deadline_hit = false;
};

}  // namespace bftsmpc::planner
