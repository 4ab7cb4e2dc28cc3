#pragma once
// Criticality measures of traffic-safety research, per run and per TP (docs/scenarios.md,
// "Criticality measures"), from the true states after every step:
//
//  - TTC, time to collision: the earliest t >= 0 at which the EV's and the TP's footprints
//    (oriented rectangles) overlap if both keep their current velocity and heading; 0 while they
//    overlap, +inf if never. Exact for translating convex polygons (swept separating-axis test).
//  - DRAC, deceleration rate to avoid the crash (the "required deceleration"): for a finite TTC > 0
//    the constant deceleration of the relative motion that brings it to rest exactly at contact,
//    DRAC = |v_rel| / (2 TTC) (m/s²; relative distance |v_rel| TTC = stopping distance
//    |v_rel|² / (2 DRAC)). For car following this is the usual Δv² / (2 gap).
//  - PET, post-encroachment time at a path crossing: the smallest |t_i − t_j| over the recorded
//    times t_i of the EV and t_j of the TP whose footprints overlap (the one occupies, at t_i, area
//    the other occupies at t_j), counted only where the two headings differ by more than
//    kCrossingAngleRad (a crossing, not a car following the same lane). Resolution: the step T.
//    0 in a collision; +inf if the paths never cross.
// Thread-safety: pure functions and value types.

#include <limits>
#include <vector>

#include "bftsmpc/scenario/geometry.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// Minimum angle between the EV's and a TP's headings for an overlap to count as a path crossing
/// in PET [rad]: 30°, well above a lane change (the shipped highway's ≈ 5°) and below the
/// intersection's 90° crossings.
inline constexpr double kCrossingAngleRad = 0.5235987755982988;

struct MovingRect {
  OrientedRect rect;
  Vec2 velocity_mps;
};

/// TTC of the header comment [s].
double time_to_collision_s(const MovingRect& a, const MovingRect& b);

/// DRAC of the header comment [m/s²]; 0 if the TTC is infinite, +inf if they overlap now.
double required_deceleration_mps2(const MovingRect& a, const MovingRect& b);

/// One recorded instant of a footprint.
struct TimedRect {
  double time_s = 0.0;
  OrientedRect rect;
};

/// PET of the header comment [s] between two recorded tracks (any lengths).
double post_encroachment_time_s(const std::vector<TimedRect>& a, const std::vector<TimedRect>& b);

/// The EV's footprint as World scores collisions (heading along its velocity, 0 when standing).
OrientedRect ego_footprint(const EgoSpec& ego, const EgoState& state);

/// Per TP over a run: minimum TTC, maximum DRAC (over the steps where it is finite), PET.
struct TpCriticality {
  double min_ttc_s = std::numeric_limits<double>::infinity();
  double max_drac_mps2 = 0.0;
  double pet_s = std::numeric_limits<double>::infinity();
};

struct RunCriticality {
  std::vector<TpCriticality> tps;
  double min_ttc_s = std::numeric_limits<double>::infinity();  ///< min over TPs
  double max_drac_mps2 = 0.0;                                  ///< max over TPs
  double min_pet_s = std::numeric_limits<double>::infinity();  ///< min over TPs
};

/// Collects the true states after every step (and the initial ones) and computes RunCriticality.
class CriticalityAccumulator {
 public:
  CriticalityAccumulator(const Scenario& scenario) : scenario_(&scenario) {}
  /// The state at time_s (the initial state at 0, then after every step).
  void add(double time_s, const EgoState& ego, const std::vector<Vec2>& tp_positions_m,
           const std::vector<Vec2>& tp_velocities_mps, const std::vector<double>& tp_headings_rad);
  RunCriticality result() const;

 private:
  const Scenario* scenario_;
  std::vector<TimedRect> ego_track_;
  std::vector<std::vector<TimedRect>> tp_tracks_;
  RunCriticality r_;
};

}  // namespace bftsmpc::scenario
