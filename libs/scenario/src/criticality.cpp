#include "bftsmpc/scenario/criticality.hpp"

#include <algorithm>
#include <cmath>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::scenario {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Interval {
  double lo, hi;
};

Interval project(const std::vector<Vec2>& pts, Vec2 axis) {
  Interval iv{kInf, -kInf};
  for (const Vec2& p : pts) {
    const double s = dot(p, axis);
    iv.lo = std::min(iv.lo, s);
    iv.hi = std::max(iv.hi, s);
  }
  return iv;
}

double angle_between(double a_rad, double b_rad) {
  double d = std::fmod(std::abs(a_rad - b_rad), 2.0 * M_PI);
  if (d > M_PI) d = 2.0 * M_PI - d;
  return d;
}

}  // namespace

double time_to_collision_s(const MovingRect& a, const MovingRect& b) {
  // Swept separating-axis test: b moves relative to a with v = v_b − v_a. On every axis (the edge
  // normals of both rectangles) the projections overlap during one time interval; the rectangles
  // overlap while all the intervals do, so the first contact is the latest interval start.
  const std::vector<Vec2> ca = corners(a.rect), cb = corners(b.rect);
  const Vec2 v = b.velocity_mps - a.velocity_mps;
  double t_in = 0.0, t_out = kInf;
  for (double h : {a.rect.heading_rad, a.rect.heading_rad + M_PI / 2, b.rect.heading_rad, b.rect.heading_rad + M_PI / 2}) {
    const Vec2 axis{std::cos(h), std::sin(h)};
    const Interval ia = project(ca, axis), ib = project(cb, axis);
    const double s = dot(v, axis);
    if (std::abs(s) < 1e-12) {
      if (ib.lo > ia.hi || ib.hi < ia.lo) return kInf;  // separated on this axis for ever
      continue;
    }
    double t0 = (ia.lo - ib.hi) / s, t1 = (ia.hi - ib.lo) / s;
    if (t0 > t1) std::swap(t0, t1);
    t_in = std::max(t_in, t0);
    t_out = std::min(t_out, t1);
    if (t_in > t_out) return kInf;
  }
  return t_in;
}

double required_deceleration_mps2(const MovingRect& a, const MovingRect& b) {
  const double ttc = time_to_collision_s(a, b);
  if (!std::isfinite(ttc)) return 0.0;
  if (ttc <= 0.0) return kInf;
  return norm(b.velocity_mps - a.velocity_mps) / (2.0 * ttc);
}

double post_encroachment_time_s(const std::vector<TimedRect>& a, const std::vector<TimedRect>& b) {
  double pet = kInf;
  for (const TimedRect& ra : a) {
    const double reach_a = 0.5 * std::hypot(ra.rect.length_m, ra.rect.width_m);
    for (const TimedRect& rb : b) {
      const double gap = std::abs(ra.time_s - rb.time_s);
      if (gap >= pet) continue;
      const double reach = reach_a + 0.5 * std::hypot(rb.rect.length_m, rb.rect.width_m);
      if (norm(ra.rect.centre - rb.rect.centre) > reach) continue;  // bounding circles apart
      // Footprints are symmetric under a half turn: a heading difference of 170° is a 10° one.
      double ang = angle_between(ra.rect.heading_rad, rb.rect.heading_rad);
      ang = std::min(ang, M_PI - ang);
      if (gap > 0.0 && ang <= kCrossingAngleRad) continue;  // following the same path, not crossing it
      if (overlap(ra.rect, rb.rect)) pet = gap;
    }
  }
  return pet;
}

OrientedRect ego_footprint(const EgoSpec& ev, const EgoState& s) {
  // As World::step: heading along the velocity (v_x floored at 1 mm/s), 0 when standing.
  OrientedRect r{{s.x_m, s.y_m}, std::atan2(s.vy_mps, std::max(s.vx_mps, 1e-3)), ev.length_m, ev.width_m};
  if (std::abs(s.vx_mps) < 0.1 && std::abs(s.vy_mps) < 0.1) r.heading_rad = 0.0;
  return r;
}

void CriticalityAccumulator::add(double time_s, const EgoState& ego, const std::vector<Vec2>& pos,
                                 const std::vector<Vec2>& vel, const std::vector<double>& heading) {
  const auto& tps = scenario_->tps;
  BFTSMPC_CHECK(pos.size() == tps.size() && vel.size() == tps.size() && heading.size() == tps.size(),
                "TPs " << tps.size() << ", states " << pos.size() << "/" << vel.size() << "/" << heading.size());
  if (tp_tracks_.empty()) {
    tp_tracks_.resize(tps.size());
    r_.tps.resize(tps.size());
  }
  const MovingRect ev{ego_footprint(scenario_->ego, ego), {ego.vx_mps, ego.vy_mps}};
  ego_track_.push_back({time_s, ev.rect});
  for (std::size_t t = 0; t < tps.size(); ++t) {
    const MovingRect tp{{pos[t], heading[t], tps[t].length_m, tps[t].width_m}, vel[t]};
    tp_tracks_[t].push_back({time_s, tp.rect});
    const double ttc = time_to_collision_s(ev, tp);
    TpCriticality& c = r_.tps[t];
    c.min_ttc_s = std::min(c.min_ttc_s, ttc);
    const double drac = required_deceleration_mps2(ev, tp);
    if (std::isfinite(drac)) c.max_drac_mps2 = std::max(c.max_drac_mps2, drac);
  }
}

RunCriticality CriticalityAccumulator::result() const {
  RunCriticality out = r_;
  for (std::size_t t = 0; t < out.tps.size(); ++t) {
    out.tps[t].pet_s = post_encroachment_time_s(ego_track_, tp_tracks_[t]);
    out.min_ttc_s = std::min(out.min_ttc_s, out.tps[t].min_ttc_s);
    out.max_drac_mps2 = std::max(out.max_drac_mps2, out.tps[t].max_drac_mps2);
    out.min_pet_s = std::min(out.min_pet_s, out.tps[t].pet_s);
  }
  return out;
}

}  // namespace bftsmpc::scenario
