#pragma once
// Closed-loop metrics of docs/maths.md §6: J_sim (paper eq. 11), collisions by footprint (rectangle)
// overlap, steps violating the nominal safety ellipse and its minimum value, minimum distance,
// mean speed, progress.
//
// Indexing of J_sim (eq. 11): at step k = 0..N_sim−1 the EV is in ξ_k, the command u_k is applied
// and the EV reaches ξ_{k+1}. The stage cost of step k is
//   c_k = ||ξ_{k+1} − ξ_ref||²_Q + ||u_k||²_R + ||u_k − u_{k−1}||²_S,
// with ξ_ref = [0, v_ref, y_lane, 0] and u_{−1} = 0 (the EV starts unaccelerated); J_sim = Σ c_k.
// The initial state ξ_0, which no method influences, is not counted (eq. 11 starts at t = 1).
//
// The nominal safety ellipse between the EV and a TP is
//   h = (Δx / a0)² + (Δy / b0)²,  a0 = f (l_EV + e_x)/2,  b0 = f (w_EV + e_y)/2,
// where e_x, e_y are the TP footprint's world-axis extents, f the footprint factor of the
// planner (√2): the ellipse the planner keeps the nominal TP out of with β = 0. h < 1 is a
// violation. Collisions are overlaps of the true footprint rectangles (oriented by heading).
//
// Every collision step is also classified by the EV's own state at that step (the evaluated state
// ξ_{k+1}): EV-standing if its longitudinal speed |v_x| < kEvStandingSpeedMps, else EV-moving.
// The split tells a braking EV that stopped and was then struck by a TP that never reacts (the
// TPs of the shipped scenarios follow their paths whatever the EV does) from one that drove into
// a TP. Longitudinal, not |v|: the point-mass EV can still slide sideways at v_x = 0 (|v_y| up to
// its v_y bound), which a car cannot; measured, every collision step of the intersection with
// degraded_choice collision_outcome has v_x = 0 and |v_y| 0.16–2 m/s (the EV stopped in the
// junction, its swerve still running), and |v| would call all of them "moving" (docs/scenarios.md).
// Thread-safety: value types.

#include <array>
#include <limits>
#include <vector>

#include "bftsmpc/scenario/geometry.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// Longitudinal speed below which the EV counts as standing at a collision step [m/s]. 0.1 m/s
/// moves the EV 2 cm per 0.2 s step (far below any footprint) and is the speed below which World
/// already treats the EV as stopped (heading frozen); a planner that brakes to v_x = 0 (the lower
/// bound) ends well below it, an EV still rolling into a TP at walking pace (≥ 1 m/s) well above.
inline constexpr double kEvStandingSpeedMps = 0.1;

/// True if the EV counts as standing: |v_x| < kEvStandingSpeedMps (v_y is not looked at, see above).
bool ev_standing(const EgoState& ev);

/// Weights of cost (10)/(11) and the reference. Defaults: the paper's Q, R, S.
struct CostWeights {
  std::array<double, 4> q = {0.0, 1.0, 1.0, 1.0};
  std::array<double, 2> r = {0.1, 0.1};
  std::array<double, 2> s = {0.1, 10.0};
  double v_ref_mps = 30.0;
  double y_lane_m = 0.0;
};

/// The terms of c_k: ||v_x − v_ref||² q1, (y − y_lane)² q2, v_y² q3, ||u||²_R, ||u − u_prev||²_S.
struct CostTerms {
  double speed = 0.0;
  double lateral = 0.0;
  double lateral_speed = 0.0;
  double input = 0.0;
  double input_rate = 0.0;
  double total() const { return speed + lateral + lateral_speed + input + input_rate; }
  CostTerms& operator+=(const CostTerms& o);
};

/// The terms of c_k; stage_cost is their sum.
CostTerms stage_cost_terms(const CostWeights& w, const EgoState& next, const Command& u, const Command& u_prev);

/// c_k of the header comment.
double stage_cost(const CostWeights& w, const EgoState& next, const Command& u, const Command& u_prev);

/// h of the header comment (dimensionless; >= 1 is outside the ellipse).
double safety_value(Vec2 ego, Vec2 tp, double a0_m, double b0_m);

struct TpStepMetrics {
  bool collision = false;
  double safety_value = std::numeric_limits<double>::infinity();
  double distance_m = std::numeric_limits<double>::infinity();  ///< between footprints, 0 on overlap
};

/// Metrics of one step, evaluated at time (step + 1) T after applying u_step.
struct StepMetrics {
  int step = 0;
  double time_s = 0.0;  ///< time of the evaluated state, (step + 1) T
  double stage_cost = 0.0;
  double cumulative_cost = 0.0;
  bool collision = false;
  bool ev_standing = false;  ///< ev_standing() of the evaluated state
  bool safety_violation = false;
  double min_safety_value = std::numeric_limits<double>::infinity();
  double min_distance_m = std::numeric_limits<double>::infinity();
  std::vector<TpStepMetrics> tps;
};

struct MetricsSummary {
  int steps = 0;
  double j_sim = 0.0;
  int collisions = 0;          ///< steps with any footprint overlap
  int collisions_ev_moving = 0;    ///< collision steps with the EV moving (not ev_standing)
  int collisions_ev_standing = 0;  ///< collision steps with the EV standing; the two sum to collisions
  int safety_violations = 0;   ///< steps with any h < 1
  double min_safety_value = std::numeric_limits<double>::infinity();
  double min_distance_m = std::numeric_limits<double>::infinity();
  double mean_speed_mps = 0.0; ///< mean of v_x over ξ_1..ξ_N
  double progress_m = 0.0;     ///< x_N − x_0
  double min_speed_mps = std::numeric_limits<double>::infinity();  ///< min of v_x over ξ_1..ξ_N
  std::vector<int> tp_collisions;         ///< per TP: steps with overlap
  std::vector<int> tp_safety_violations;  ///< per TP: steps with h < 1
};

class MetricsAccumulator {
 public:
  void start(const EgoState& initial) { initial_x_m_ = initial.x_m; last_x_m_ = initial.x_m; }
  void add(const StepMetrics& m, const EgoState& ego_after);
  MetricsSummary summary() const;

 private:
  MetricsSummary s_;
  double speed_sum_ = 0.0;
  double initial_x_m_ = 0.0;
  double last_x_m_ = 0.0;
};

}  // namespace bftsmpc::scenario
