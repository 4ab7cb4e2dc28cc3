#pragma once
// The SMPC planner (paper eq. (6)): EV double integrator, cost (10), state and input bounds, and
// one soft keep-out-ellipse chance constraint per TP x active candidate x step k = 1..N, solved
// with Ipopt (exact sparse derivatives) from several initial guesses per step.
//
// Thread-safety: a Planner object is NOT safe for concurrent use (it keeps warm-start state);
// use one per thread. Ipopt 3.11 with MUMPS keeps global Fortran state and crashes when two
// solves run at once, so EVERY solve of EVERY Planner in the process is serialised behind one
// process-wide mutex inside the library: different Planners on different threads are safe, but
// their solves do not run in parallel (PlanResult::solve_ms includes the wait). For parallel
// solves use processes.

#include <memory>
#include <vector>

#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/planner/config.hpp"
#include "bftsmpc/planner/types.hpp"

namespace bftsmpc::planner {

class Planner {
 public:
  /// Validates the config (errors as validate()) and sets up the solver. clock (not owned, must
  /// outlive the planner; nullptr = steady clock) measures solve_ms and the step deadline
  /// (step_time_budget_s; with deadline_in_solver it is read once per Ipopt iteration, from the
  /// thread calling plan()). Nothing else is timed on it; Ipopt's max_cpu_time_s runs on the
  /// steady clock.
  static Result<Planner> create(const PlannerConfig& config, const Clock* clock = nullptr);

  Planner(Planner&&) noexcept;
  Planner& operator=(Planner&&) noexcept;
  ~Planner();

  /// One control step. Never throws on bad data and never returns a non-finite command:
  ///  - invalid input (non-finite ego state, a candidate with fewer than N positions or
  ///    covariances, non-finite numbers, beta outside [0, 1], scale <= 0 or non-finite,
  ///    TP length/width <= 0) -> status fallback_brake, reason names the value;
  ///  - otherwise the best plan over the configured initial guesses (see PlanStatus);
  ///  - with deadline_in_solver, a solve still running at the step deadline is stopped at its
  ///    next iteration and the step takes the best plan so far (PlanResult::deadline_hit, never
  ///    optimal; docs/planner.md "Step deadline"): plan() returns about one Ipopt iteration plus
  ///    the plan's evaluation after the deadline.
  /// Updates the warm start and u_{-1} := the returned u0 (the planner assumes its command is
  /// applied; call set_last_applied_input() if something else was applied).
  PlanResult plan(const EgoState& ego, const std::vector<TrafficParticipant>& tps, const PlanReference& reference);
  /// Same with default_reference(config()).
  PlanResult plan(const EgoState& ego, const std::vector<TrafficParticipant>& tps);

  /// Overrides u_{-1} of cost (10) for the next step (must be finite; checked).
  void set_last_applied_input(const Eigen::Vector2d& u);
  /// Forgets the warm start and sets u_{-1} = 0 (e.g. after a scenario restart).
  void reset();

  const PlannerConfig& config() const;
  /// Ipopt's linear solver in use: config().linear_solver with automatic resolved (and mumps
  /// if automatic finds this project's libpardiso.so not loaded).
  LinearSolver linear_solver() const;

 private:
  struct Impl;
  explicit Planner(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The first input of the planner's emergency braking (the fallback_brake plan): decelerate at
/// up to ax_min_mps2 towards vx_min_mps (0 once there), damp the lateral velocity (a_y = -2 v_y),
/// both within the input bounds of `cfg`. Used by the planner's fallback and by the scenario
/// player when no command arrives in time. Non-finite state components count as 0.
Eigen::Vector2d emergency_brake_input(const PlannerConfig& cfg, const EgoState& ego);

}  // namespace bftsmpc::planner
