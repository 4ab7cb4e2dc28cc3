#pragma once
// Internal: the collision outcome of a degraded step's plans and the fail-safe choice among them
// (docs/planner.md, "Degraded steps"). Used only when no plan meets the collision constraints.
//
// Contact: the EV (constant acceleration within each control interval) and a candidate's centre
// (interpolated linearly between its predicted positions; step 0 extrapolated back from steps 1
// and 2) are sampled `substeps` times per interval up to `horizon_s`; they are in contact when
// |dx| < (l_EV + l_TP)/2 + margin + sigma·σ_x and |dy| < (w_EV + w_TP)/2 + margin + sigma·σ_y,
// σ the candidate's predicted standard deviations at the end of the interval. Every active
// candidate of every TP is checked.
//
// Fail-safe check (after Pek & Althoff, "Fail-safe motion planning of autonomous vehicles",
// T-RO 2020): a plan is *safe* when its own trajectory is contact-free over the horizon, or when
// its first step followed by one of the fail-safe continuations (full braking; full braking with
// a swerve to each adjacent lane) is. Among safe plans: first those that do not slide sideways
// (slides_sideways()), then the least ellipse violation (the largest max(0, -h) over the plan's
// collision rows, the chance-constraint ellipses), then the lowest soft cost. When no plan is
// safe, the plan whose own trajectory has the lowest contact risk, sum over the candidates in
// contact of beta x impact speed (ties within tie_mps), then the fewest TPs in contact, then the
// latest first contact (within one sample), then the largest distance to the impact's candidate
// after the first step (the command that gains the most room now). Weighting by beta is what
// tells a crossing conflict from an obstacle ahead: a standing EV is struck more gently than a
// moving one, so unweighted impact speeds always favour stopping, also in the path of a likely
// crossing TP to avoid an unlikely candidate (docs/planner.md, "Degraded steps").

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

#include "bftsmpc/planner/types.hpp"

namespace bftsmpc::planner::internal {

struct ContactCheck {
  double ev_length_m = 5.0, ev_width_m = 2.0;
  double margin_m = 0.0;  ///< added to the collision rectangle's half extents [m]
  double sigma = 0.0;     ///< plus this many standard deviations of the prediction
  double horizon_s = 1.6;
  int substeps = 4;       ///< samples per control interval
};

struct ContactOutcome {
  bool contact = false;
  double speed_mps = 0.0;      ///< largest EV-TP relative speed while in contact, over all candidates
  double speed_sum_mps = 0.0;  ///< the same summed over the TP candidates in contact
  int tp_id = -1, candidate_index = -1;  ///< of the largest relative speed
  double first_contact_s = std::numeric_limits<double>::infinity();  ///< with that candidate
  double earliest_contact_s = std::numeric_limits<double>::infinity();  ///< with any candidate
  /// Largest over the candidates in contact of the relative speed at their first contact sample
  /// (the impact speed; with a TP already overlapping, at the first sample).
  double impact_speed_mps = 0.0;
  /// Sum over the candidates in contact of beta (the risk method's level for the candidate,
  /// clamped to [0, 1]) x its impact speed: the contact risk the fail-safe choice minimises.
  double expected_impact_mps = 0.0;
  int tps_in_contact = 0;  ///< TPs with at least one candidate in contact
  int impact_tp_id = -1, impact_candidate_index = -1;  ///< of the largest impact speed
  /// Centre distance to that candidate's predicted position at the end of the first interval [m].
  double impact_distance_k1_m = 0.0;
};

/// Contact of the plan (inputs u_0..u_{n-1}, states xi_0..xi_n, control interval t) with the
/// predicted paths of every active candidate of `tps` (each with at least n positions).
ContactOutcome contact_outcome(const ContactCheck& check, double t, const std::vector<Eigen::Vector2d>& u,
                               const std::vector<Eigen::Vector4d>& xi, const std::vector<TrafficParticipant>& tps);

/// The lateral speed a car can have at a longitudinal speed: |v_y| <= per_vx * max(v_x, 0) +
/// at_standstill_mps. The planner's point-mass model has no such coupling (it can move sideways at
/// v_x = 0); the degraded choice and its evasive manoeuvres use it (docs/planner.md, "Degraded
/// steps"). per_vx = 1 is a heading of 45 degrees.
struct LateralCoupling {
  double per_vx = 1.0;
  double at_standstill_mps = 0.2;
  double limit_mps(double vx_mps) const { return per_vx * std::max(vx_mps, 0.0) + at_standstill_mps; }
};

/// True when the states xi_1..xi_N (xi_0 the current state) exceed the coupling's lateral speed
/// limit by more than 0.05 m/s at some step k while not shedding the current excess either: the
/// allowance at step k is max(limit(v_x,k), |v_y,0| - ay_max/2 · k·t) (half the lateral authority,
/// so that braking with lateral damping from a sliding state does not count as sliding).
bool slides_sideways(const LateralCoupling& coupling, const std::vector<Eigen::Vector4d>& xi, double ay_max_mps2,
                     double t);

/// One plan of a degraded step as the fail-safe choice sees it.
struct FailSafeJudgement {
  double soft_cost = 0.0;  ///< cost (10) + rho · violation
  /// Largest ellipse violation of the plan's own trajectory: max over its collision rows of
  /// max(0, -h) (ellipse units, ocp.hpp), i.e. how deep it enters the chance-constraint ellipses.
  double ellipse_violation = 0.0;
  bool slides = false;  ///< slides_sideways() of its own trajectory
  ContactOutcome own;      ///< of the plan's own trajectory
  std::vector<ContactOutcome> continuations;  ///< first step of the plan, then each fail-safe continuation
};

enum class FailSafeBasis { own_trajectory, continuation, least_severe };

struct FailSafeChoice {
  std::size_t index = 0;  ///< into the judged plans
  FailSafeBasis basis = FailSafeBasis::least_severe;
  int continuation = -1;  ///< the contact-free (basis continuation) or mildest continuation, -1: own trajectory
  ContactOutcome outcome;  ///< of that trajectory (contact-free unless basis least_severe)
};

/// The fail-safe choice (header comment). Precondition: plans is not empty (checked).
FailSafeChoice choose_fail_safe(const std::vector<FailSafeJudgement>& plans, double tie_mps, double sample_s);

}  // namespace bftsmpc::planner::internal
