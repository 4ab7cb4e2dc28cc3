#pragma once
// Replayed TP motion (TpSpec::recorded, from imported recordings such as CommonRoad trajectories):
// the true state of such a TP at any time, and which of its candidates it is following.
//
// Thread-safety: pure functions.

#include <vector>

#include "bftsmpc/scenario/geometry.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// The recorded state at time t: linear interpolation between the two recorded states around t
/// (position, velocity and heading, the heading along the shorter arc); before the first state,
/// the first; after the last, the last moved on at its velocity (constant-velocity
/// extrapolation: a recording that ends early, e.g. a vehicle leaving the map, goes on straight).
/// Precondition: `states` not empty, sorted by t_s.
RecordedState replay_at(const std::vector<RecordedState>& states, double t_s);

/// Index of the candidate path nearest to p (smallest |lateral offset|): what a replayed TP is
/// "following". Precondition: `paths` not empty.
std::size_t nearest_candidate(const std::vector<Path>& paths, Vec2 p);

}  // namespace bftsmpc::scenario
