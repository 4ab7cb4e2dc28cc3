#pragma once
// Whether the EV reaches its goal (Scenario::goals, from an imported planning problem).
//
// Thread-safety: GoalMonitor is a single-run accumulator; goal_met is pure.

#include <cstddef>
#include <optional>
#include <vector>

#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// True if the EV state at time t meets the region (GoalRegion's rule), t counting as inside the
/// time interval when within `time_tolerance_s` of it (half the control period: a goal at one
/// CommonRoad step of 0.1 s falls between two steps of 0.2 s). The EV's heading is that of its
/// velocity (0 when it stands, |v| < 0.1 m/s), in the scenario frame.
bool goal_met(const GoalRegion& goal, double t_s, const EgoState& ego, double time_tolerance_s = 0.0);

/// The first time the goal was met, or the state at the end when it never was.
struct GoalOutcome {
  bool reached = false;
  double time_s = -1.0;   ///< time of reaching; -1 if not reached
  Vec2 position_m;        ///< EV centre then (at the end of the run if not reached)
  double speed_mps = 0.0; ///< EV speed then
  std::size_t region = 0; ///< index of the region met
};

class GoalMonitor {
 public:
  GoalMonitor(std::vector<GoalRegion> goals, double time_tolerance_s)
      : goals_(std::move(goals)), time_tolerance_s_(time_tolerance_s) {}
  /// The EV state at time t (call for every state of the run, the initial one included).
  void observe(double t_s, const EgoState& ego);
  /// nullopt when the scenario has no goal.
  std::optional<GoalOutcome> outcome() const;

 private:
  std::vector<GoalRegion> goals_;
  double time_tolerance_s_ = 0.0;
  GoalOutcome outcome_;
};

}  // namespace bftsmpc::scenario
