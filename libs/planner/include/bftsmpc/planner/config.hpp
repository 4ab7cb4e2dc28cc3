#pragma once
// Configuration of the SMPC planner (paper eq. (6), cost (10), docs/maths.md §5). Defaults are the
// paper's numbers where it gives them; the others are marked "not in the paper".

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/planner/types.hpp"

namespace bftsmpc::planner {

/// How the chance constraint Pr[collision-free w.r.t. candidate i] >= beta_i sizes the keep-out
/// region (docs/maths.md §5):
///  - confidence_region: semi-axes a = a0 + sqrt(kappa(beta) Sigma_xx), b = b0 + sqrt(kappa Sigma_yy),
///    kappa(beta) = -2 ln(1 - beta); constraint (p - mu)^T (scale * diag(1/a^2, 1/b^2)) (p - mu) >= 1.
///  - linearized_gaussian: g(p) = (p - mu)^T (scale * A0) (p - mu) - 1 with A0 = diag(1/a0^2, 1/b0^2),
///    constraint g(p) >= Phi^-1(beta) * sqrt(grad g^T Sigma grad g); with
///    PlannerConfig::linearized_keep_footprint (default) Phi^-1(beta) is floored at 0.
enum class SizeLaw { confidence_region, linearized_gaussian };
const char* to_string(SizeLaw law);

/// Decision variables handed to Ipopt. Both give the same optimum; see docs/planner.md for the
/// measurement that chose the default.
///  - single_shooting: the 2N inputs (states eliminated through the linear dynamics), as the paper.
///  - multiple_shooting: inputs and states, dynamics as equality constraints.
///  - automatic: single_shooting for horizon_steps <= 12, multiple_shooting above (measured:
///    single shooting is ~30% cheaper at N = 8, multiple shooting ~2.5x cheaper at N = 20 with
///    many TPs, where the dense single-shooting Jacobian/Hessian make the KKT system dense).
enum class Formulation { single_shooting, multiple_shooting, automatic };
const char* to_string(Formulation formulation);

/// How the multistart spends Ipopt solves (see docs/planner.md for the measurements):
///  - ipopt_every_guess: Ipopt from every (screened) initial guess, best feasible wins.
///  - probe_then_ipopt: Ipopt from the shifted plan (warm: multipliers shifted too); every other
///    guess first goes through a cheap penalty Gauss-Newton probe that finds its basin, and Ipopt
///    polishes the best probed basin(s) when they beat the shifted solution. If no Ipopt solution
///    meets the constraints, Ipopt is run from every remaining guess.
/// Choice of the plan in a degraded step (no plan meets the collision constraints;
/// docs/planner.md, "Degraded steps"), among the Ipopt plans, the probed basins, emergency
/// braking and braking with a swerve to each side:
///  - fail_safe (default): the fail-safe check (after Pek & Althoff, T-RO 2020). A plan is safe
///    when its own trajectory, or its first step followed by a fail-safe continuation (full
///    braking; full braking with a swerve to each adjacent lane), keeps out of every active
///    candidate's collision rectangle (grown by failsafe_margin_m + failsafe_sigma std devs) over
///    the whole horizon. Among safe plans: those that do not slide sideways (|v_y| above
///    v_x + 0.2 m/s; the braking swerves keep to that), then the least ellipse violation, then
///    the lowest soft cost. With no safe plan, the one
///    with the lowest contact risk (sum over the candidates it touches of beta x impact speed),
///    then the fewest TPs touched, the latest first contact, the most distance gained in step 1.
///  - soft_optimum: the Ipopt plan with the lowest cost (10) + slack_penalty * violation. Known
///    to accelerate past an obstacle ahead when that shrinks the ellipse deficit fastest.
///  - collision_outcome: as soft_optimum unless that plan touches a TP's predicted path within
///    contact_horizon_s; then the contact-free plan with the lowest soft cost, or, if every plan
///    touches, the one with the lowest relative speed at contact. Brakes inside crossing
///    conflicts, where non-reacting TPs then run into the standing EV.
/// soft_optimum and collision_outcome are kept for A/B measurements.
enum class DegradedChoice { soft_optimum, collision_outcome, fail_safe };
const char* to_string(DegradedChoice choice);

enum class MultistartMode { ipopt_every_guess, probe_then_ipopt };
const char* to_string(MultistartMode mode);

/// Sparse linear solver of Ipopt's KKT systems (docs/planner.md, "Linear solver"):
///  - mumps: MUMPS 5.5, Ipopt 3.11's only built-in solver here (pivoting LDL^T; its per-call
///    overhead dominates on these small systems).
///  - eigen_ldlt: this project's libpardiso.so (libs/planner/kkt/): Eigen's sparse LDL^T with
///    AMD ordering and no pivoting, behind the PARDISO interface Ipopt 3.11 loads at run time;
///    with multiple shooting (dynamics equalities with zero diagonal) as a regularised
///    quasi-definite LDL^T refined against the unregularised matrix.
///  - automatic (default): eigen_ldlt with both formulations, mumps if this project's
///    libpardiso.so is not the one loaded. Measured in docs/BENCHMARKS.md ("Linear solver").
enum class LinearSolver { mumps, eigen_ldlt, automatic };
const char* to_string(LinearSolver solver);
/// "mumps" | "eigen_ldlt" | "automatic"; the error names the value.
Result<LinearSolver> parse_linear_solver(const std::string& name);

/// Every value of each option enum, for parsing by name and listing the valid names.
inline constexpr std::array kSizeLaws = {SizeLaw::confidence_region, SizeLaw::linearized_gaussian};
inline constexpr std::array kFormulations = {Formulation::single_shooting, Formulation::multiple_shooting,
                                             Formulation::automatic};
inline constexpr std::array kMultistarts = {MultistartMode::ipopt_every_guess, MultistartMode::probe_then_ipopt};
inline constexpr std::array kDegradedChoices = {DegradedChoice::soft_optimum, DegradedChoice::collision_outcome,
                                                 DegradedChoice::fail_safe};
inline constexpr std::array kLinearSolvers = {LinearSolver::mumps, LinearSolver::eigen_ldlt, LinearSolver::automatic};
inline constexpr std::array kTpTypes = {TpType::vehicle, TpType::cyclist, TpType::pedestrian};
inline constexpr std::array kInitialGuesses = {InitialGuess::shifted, InitialGuess::lane_keeping, InitialGuess::braking,
                                               InitialGuess::swing_left, InitialGuess::swing_right};

/// The value among `values` whose to_string() is `name`. Error: "WHAT 'NAME' unknown (valid: a,
/// b, ...)".
template <typename Enum, std::size_t N>
Result<Enum> parse_name(const std::array<Enum, N>& values, const std::string& name, const std::string& what) {
  std::string valid;
  for (Enum v : values) {
    if (name == to_string(v)) return v;
    valid += (valid.empty() ? "" : ", ") + std::string(to_string(v));
  }
  return make_error(what + " '" + name + "' unknown (valid: " + valid + ")");
}

struct PlannerConfig {
  // --- model and horizon (paper §IV) ---
  double sample_time_s = 0.2;  ///< T, > 0
  int horizon_steps = 8;       ///< N, in [1, 100]

  // --- cost (10): J = |dxi_N|_P^2 + sum_k |dxi_k|_Q^2 + |u_k|_R^2 + |u_k - u_{k-1}|_S^2 ---
  std::array<double, 4> q_diag = {0.0, 1.0, 1.0, 1.0};  ///< Q on [x, v_x, y, v_y], each >= 0
  std::array<double, 4> p_diag = {0.0, 1.0, 1.0, 1.0};  ///< P (terminal), each >= 0
  std::array<double, 2> r_diag = {0.1, 0.1};            ///< R on [a_x, a_y], each > 0
  std::array<double, 2> s_diag = {0.1, 10.0};           ///< S on input changes, each >= 0

  // --- reference (default PlanReference; not in the paper: highway defaults of docs/maths.md §6) ---
  double v_ref_mps = 30.0;                                 ///< reference longitudinal speed
  double lane_centre_y_m = 1.75;                           ///< y_lane of the reference lane
  std::vector<double> lane_centres_m = {1.75, 5.25, 8.75}; ///< lanes of the road (3.5 m lanes)

  // --- state bounds on the EV centre, k = 1..N (not in the paper) ---
  double y_min_m = 1.0;    ///< road edge + half EV width
  double y_max_m = 9.5;
  double vx_min_mps = 0.0;
  double vx_max_mps = 40.0;
  double vy_min_mps = -3.0;
  double vy_max_mps = 3.0;

  // --- input bounds (a_x from the group's code; a_y not in the paper) ---
  double ax_min_mps2 = -9.0;
  double ax_max_mps2 = 5.0;
  double ay_min_mps2 = -4.0;
  double ay_max_mps2 = 4.0;

  // --- collision avoidance (docs/maths.md §5) ---
  double ev_length_m = 5.0;
  double ev_width_m = 2.0;
  SizeLaw size_law = SizeLaw::confidence_region;
  /// Footprint semi-axes a0 = f (l_EV + l_TP)/2, b0 = f (w_EV + w_TP)/2; f = sqrt(2) makes the
  /// ellipse enclose the collision rectangle. >= 1.
  double footprint_enclosing_factor = std::sqrt(2.0);
  /// beta is capped to this value, in (0, 1).
  double beta_cap = 0.99;
  /// linearized_gaussian only, with linearized_keep_footprint false: a candidate with beta below
  /// this is dropped (Phi^-1(0) = -inf, the candidate stops constraining). In (0, 0.5).
  double beta_min_linearized = 1e-3;
  /// linearized_gaussian only (not in the paper): the margin of candidate i is
  /// max(Phi^-1(beta_i), 0) * spread instead of Phi^-1(beta_i) * spread, and no active candidate is
  /// dropped for a small beta. Phi^-1(beta) < 0 for beta < 0.5 would admit plans that enter the
  /// candidate's nominal footprint ellipse (g < 0: a plan to hit it if it materialises); with the
  /// floor every active candidate keeps the EV out of its footprint at least, as the
  /// confidence-region law does at beta = 0 (kappa(0) = 0). false: the law as docs/maths.md §5 writes it
  /// (kept for A/B measurements; docs/planner.md, "No plan through a candidate's footprint").
  bool linearized_keep_footprint = true;
  /// Penalty rho of the L1 slack s >= 0 of every soft collision row h(p) + s >= 0 (exact penalty:
  /// s = 0 whenever the hard problem is feasible and rho exceeds its multipliers). > 0.
  double slack_penalty = 1e4;
  /// A plan counts as meeting the collision constraints if every slack is <= this. > 0.
  double violation_tolerance = 1e-3;
  /// Drop collision rows whose keep-out region the EV cannot reach at step k (reachable box
  /// from the input bounds, intersected with the lateral bounds). Exact: a dropped row can
  /// never be violated. See docs/planner.md.
  bool prune_unreachable = true;

  // --- degraded steps (docs/planner.md, "Degraded steps") ---
  /// Which plan a step takes when no plan meets the collision constraints (see DegradedChoice).
  DegradedChoice degraded_choice = DegradedChoice::fail_safe;
  /// fail_safe: the contact check's growth of the collision rectangle (l_EV + l_TP)/2 x
  /// (w_EV + w_TP)/2, by failsafe_margin_m [m] plus failsafe_sigma standard deviations of the
  /// prediction, over the whole horizon, contact_substeps samples per interval.
  /// failsafe_margin_m >= 0, failsafe_sigma >= 0.
  double failsafe_margin_m = 0.3;
  double failsafe_sigma = 0.0;
  /// collision_outcome: the plans are checked for contact with each active candidate's predicted
  /// centre path up to contact_horizon_s: the axis-aligned collision rectangle
  /// (l_EV + l_TP)/2 x (w_EV + w_TP)/2, grown by contact_margin_m plus contact_sigma standard
  /// deviations of the prediction. contact_margin_m >= 0, contact_sigma >= 0,
  /// contact_horizon_s in (0, 60].
  double contact_margin_m = 0.3;
  double contact_sigma = 0.5;
  double contact_horizon_s = 0.8;
  /// Contact-check samples per control interval (the EV covers up to ~8 m per 0.2 s), >= 1.
  int contact_substeps = 4;
  /// Contact speeds closer than this count as equal [m/s], >= 0. collision_outcome: the tie goes
  /// to the milder sum over the TP candidates, then to the lower soft cost; fail_safe (impact
  /// risks, sum of beta x impact speed, when no plan is safe): to the fewest TPs in contact, the
  /// latest first contact, then the largest distance gained in the first step.
  double contact_speed_tie_mps = 0.5;

  // --- multistart (docs/maths.md §5) ---
  /// Guesses solved each step (duplicates rejected); the best plan meeting the constraints wins.
  std::vector<InitialGuess> initial_guesses = {InitialGuess::shifted, InitialGuess::lane_keeping,
                                               InitialGuess::braking, InitialGuess::swing_left,
                                               InitialGuess::swing_right};
  /// braking guess: deceleration [m/s^2] (negative), >= ax_min_mps2.
  double braking_guess_ax_mps2 = -6.0;
  /// Screening of the guesses after the first: a guess is solved only if the cost (10) of its
  /// rollout plus slack_penalty * its constraint violation is below this factor times the cost of
  /// the best plan found so far this step (or no plan meets the constraints yet). +infinity
  /// solves every guess every step. Without collision rows the problem is convex and only the
  /// first guess is solved. > 0.
  double guess_screening_factor = std::numeric_limits<double>::infinity();
  MultistartMode multistart = MultistartMode::probe_then_ipopt;
  /// probe_then_ipopt: how many of the best probed basins Ipopt polishes, >= 1.
  int probe_polish_count = 1;
  /// probe_then_ipopt: a probed basin is polished only if its score is below
  /// (1 - probe_improvement) * cost of the shifted solution. In [0, 1).
  double probe_improvement = 1e-3;
  /// probe_then_ipopt: a polish solve starts from the probed inputs with the multipliers of this
  /// step's shifted solve and this barrier parameter (monotone). 1e-2 measured: the p99 of a cold
  /// start (mu 0.1) drops by ~25% with the same closed-loop results; 1e-5 lost overtakes. (0, 1].
  double probe_polish_mu_init = 1e-2;

  // --- solver ---
  Formulation formulation = Formulation::automatic;
  LinearSolver linear_solver = LinearSolver::automatic;
  int max_iterations = 60;          ///< Ipopt max_iter per guess, >= 1
  /// Ipopt's max_cpu_time per guess, > 0. Ipopt's clock is the steady wall clock in this library
  /// (src/ipopt_adapter.cpp: Ipopt::CpuTime), so this is a wall-time limit per solve.
  double max_cpu_time_s = 0.05;
  /// Wall-time budget of one plan() step [s]: no further guess is solved once it is used up,
  /// and each solve's CPU limit is cut to the rest (the first solve always starts). > 0.
  /// Measured on the planner's Clock (Planner::create) from the start of plan(); with
  /// deadline_in_solver, a solve still running when it is used up is stopped there.
  double step_time_budget_s = 0.1;
  /// Enforce step_time_budget_s inside Ipopt (docs/planner.md, "Step deadline"): every Ipopt
  /// iteration reads the planner's Clock in Ipopt's intermediate_callback and stops the solve at
  /// the deadline (step start + step_time_budget_s); the step then takes the best plan so far and
  /// sets PlanResult::deadline_hit. false: the budget is only checked between solves and through
  /// Ipopt's own max_cpu_time on the steady clock (the behaviour before; kept for A/B
  /// measurements). Either way the plans are the same whenever the deadline is not reached.
  bool deadline_in_solver = true;
  double tolerance = 1e-6;          ///< Ipopt tol, > 0
};

/// Checks every field; the error message names each offending key and value, all at once
/// (e.g. "planner config: horizon_steps=0 must be in [1, 100]; beta_cap=1 must be in (0, 1)").
Status validate(const PlannerConfig& config);

/// The formulation and linear solver a config resolves to ("automatic": single shooting for
/// N <= 12; eigen_ldlt with single shooting, else mumps). Whether eigen_ldlt is actually loadable
/// is decided when the planner is created.
Formulation effective_formulation(const PlannerConfig& config);
LinearSolver effective_linear_solver(const PlannerConfig& config);

/// The default reference of a config: {v_ref_mps, lane_centre_y_m, lane_centres_m}.
PlanReference default_reference(const PlannerConfig& config);

}  // namespace bftsmpc::planner
