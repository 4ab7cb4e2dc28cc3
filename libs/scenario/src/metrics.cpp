#include "bftsmpc/scenario/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace bftsmpc::scenario {

CostTerms& CostTerms::operator+=(const CostTerms& o) {
  speed += o.speed;
  lateral += o.lateral;
  lateral_speed += o.lateral_speed;
  input += o.input;
  input_rate += o.input_rate;
  return *this;
}

CostTerms stage_cost_terms(const CostWeights& w, const EgoState& next, const Command& u, const Command& u_prev) {
  // Paper eq. (11): ||Δξ||²_Q + ||u||²_R + ||u − u_prev||²_S with diagonal weights; x has no
  // reference (Q(0,0) = 0 in the paper).
  const double dv = next.vx_mps - w.v_ref_mps, dy = next.y_m - w.y_lane_m;
  CostTerms c;
  c.speed = w.q[1] * dv * dv;
  c.lateral = w.q[2] * dy * dy;
  c.lateral_speed = w.q[3] * next.vy_mps * next.vy_mps;
  c.input = w.r[0] * u.ax_mps2 * u.ax_mps2 + w.r[1] * u.ay_mps2 * u.ay_mps2;
  const double dax = u.ax_mps2 - u_prev.ax_mps2, day = u.ay_mps2 - u_prev.ay_mps2;
  c.input_rate = w.s[0] * dax * dax + w.s[1] * day * day;
  return c;
}

double stage_cost(const CostWeights& w, const EgoState& next, const Command& u, const Command& u_prev) {
  return stage_cost_terms(w, next, u, u_prev).total();
}

double safety_value(Vec2 ego, Vec2 tp, double a0_m, double b0_m) {
  double dx = (ego.x - tp.x) / a0_m, dy = (ego.y - tp.y) / b0_m;
  return dx * dx + dy * dy;
}

bool ev_standing(const EgoState& ev) { return std::abs(ev.vx_mps) < kEvStandingSpeedMps; }

void MetricsAccumulator::add(const StepMetrics& m, const EgoState& ego_after) {
  s_.steps += 1;
  s_.j_sim += m.stage_cost;
  s_.collisions += m.collision ? 1 : 0;
  s_.collisions_ev_moving += m.collision && !m.ev_standing ? 1 : 0;
  s_.collisions_ev_standing += m.collision && m.ev_standing ? 1 : 0;
  s_.safety_violations += m.safety_violation ? 1 : 0;
  s_.min_safety_value = std::min(s_.min_safety_value, m.min_safety_value);
  s_.min_distance_m = std::min(s_.min_distance_m, m.min_distance_m);
  speed_sum_ += ego_after.vx_mps;
  s_.min_speed_mps = std::min(s_.min_speed_mps, ego_after.vx_mps);
  if (s_.tp_collisions.size() < m.tps.size()) {
    s_.tp_collisions.resize(m.tps.size(), 0);
    s_.tp_safety_violations.resize(m.tps.size(), 0);
  }
  for (std::size_t i = 0; i < m.tps.size(); ++i) {
    s_.tp_collisions[i] += m.tps[i].collision ? 1 : 0;
    s_.tp_safety_violations[i] += m.tps[i].safety_value < 1.0 ? 1 : 0;
  }
  last_x_m_ = ego_after.x_m;
}

MetricsSummary MetricsAccumulator::summary() const {
  MetricsSummary out = s_;
  out.mean_speed_mps = s_.steps > 0 ? speed_sum_ / s_.steps : 0.0;
  out.progress_m = last_x_m_ - initial_x_m_;
  return out;
}

}  // namespace bftsmpc::scenario
