#include "bftsmpc/scenario/goal.hpp"

#include <cmath>

#include "bftsmpc/common/polygon.hpp"

namespace bftsmpc::scenario {

namespace {

bool within(const Bounds& b, double v) { return v >= b.lo - 1e-9 && v <= b.hi + 1e-9; }

}  // namespace

bool goal_met(const GoalRegion& g, double t, const EgoState& ego, double time_tolerance_s) {
  if (t < g.time_s.lo - time_tolerance_s - 1e-9 || t > g.time_s.hi + time_tolerance_s + 1e-9) return false;
  const Vec2 p{ego.x_m, ego.y_m};
  const double speed = std::hypot(ego.vx_mps, ego.vy_mps);
  if (g.speed_mps && !within(*g.speed_mps, speed)) return false;
  if (g.heading_rad) {
    const double h = speed < 0.1 ? 0.0 : std::atan2(ego.vy_mps, ego.vx_mps);
    // The interval may be written in any 2π window: compare against its midpoint.
    const double mid = 0.5 * (g.heading_rad->lo + g.heading_rad->hi);
    const double half = 0.5 * (g.heading_rad->hi - g.heading_rad->lo);
    if (std::abs(std::remainder(h - mid, 2.0 * 3.14159265358979323846)) > half + 1e-9) return false;
  }
  if (g.polygons.empty() && g.circles.empty()) return true;
  for (const auto& poly : g.polygons)
    if (point_in_polygon(poly, p)) return true;
  for (const auto& c : g.circles)
    if (norm(p - c.centre_m) <= c.radius_m) return true;
  return false;
}

void GoalMonitor::observe(double t, const EgoState& ego) {
  if (outcome_.reached) return;
  outcome_.position_m = {ego.x_m, ego.y_m};
  outcome_.speed_mps = std::hypot(ego.vx_mps, ego.vy_mps);
  for (std::size_t i = 0; i < goals_.size(); ++i) {
    if (goal_met(goals_[i], t, ego, time_tolerance_s_)) {
      outcome_.reached = true;
      outcome_.time_s = t;
      outcome_.region = i;
      return;
    }
  }
}

std::optional<GoalOutcome> GoalMonitor::outcome() const {
  if (goals_.empty()) return std::nullopt;
  return outcome_;
}

}  // namespace bftsmpc::scenario
