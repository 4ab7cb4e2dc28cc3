#pragma once
// Whether the EV reaches its goal (Scenario::goals, from an imported planning problem).
//
// Thread-safety: GoalMonitor is a single-run accumulator; goal_met is pure.

#include <cstddef>
#include <optional>
#include <vector>

#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// True if the EV state at time t meets the region (GoalRegion's rule). The EV's heading is that
/// of its velocity (0 when it stands, |v| < 0.1 m/s), in the scenario frame.
bool goal_met(const GoalRegion& goal, double t_s, const EgoState& ego);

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
  explicit GoalMonitor(std::vector<GoalRegion> goals) : goals_(std::move(goals)) {}
  /// The EV state at time t (call for every state of the run, the initial one included).
  void observe(double t_s, const EgoState& ego);
  /// nullopt when the scenario has no goal.
  std::optional<GoalOutcome> outcome() const;

 private:
  std::vector<GoalRegion> goals_;
  GoalOutcome outcome_;
};

}  // namespace bftsmpc::scenario
