#include "bftsmpc/scenario/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::scenario {

double norm(Vec2 a) { return std::hypot(a.x, a.y); }

Path::Path(std::vector<Vec2> points) : points_(std::move(points)) {
  BFTSMPC_CHECK(points_.size() >= 2, "a path needs >= 2 points, got " << points_.size());
  cumulative_.assign(points_.size(), 0.0);
  for (std::size_t i = 1; i < points_.size(); ++i) {
    double len = norm(points_[i] - points_[i - 1]);
    BFTSMPC_CHECK(len > 1e-9, "path points " << i - 1 << " and " << i << " coincide");
    cumulative_[i] = cumulative_[i - 1] + len;
  }
}

std::size_t Path::segment_of(double s_m) const {
  // Segment i spans [cumulative_[i], cumulative_[i+1]]; s outside [0, L] maps to the end segments.
  auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s_m);
  std::size_t idx = it == cumulative_.begin() ? 0 : static_cast<std::size_t>(it - cumulative_.begin()) - 1;
  return std::min(idx, points_.size() - 2);
}

Vec2 Path::tangent_at(double s_m) const {
  std::size_t i = segment_of(s_m);
  Vec2 d = points_[i + 1] - points_[i];
  return (1.0 / norm(d)) * d;
}

Vec2 Path::point_at(double s_m) const {
  std::size_t i = segment_of(s_m);
  return points_[i] + (s_m - cumulative_[i]) * tangent_at(s_m);
}

Vec2 Path::to_world(double s_m, double d_m) const {
  Vec2 t = tangent_at(s_m);
  return point_at(s_m) + d_m * Vec2{-t.y, t.x};
}

FrenetPoint Path::project(Vec2 p) const {
  FrenetPoint best;
  double best_dist = std::numeric_limits<double>::infinity();
  const std::size_t n_seg = points_.size() - 1;
  for (std::size_t i = 0; i < n_seg; ++i) {
    Vec2 a = points_[i];
    Vec2 seg = points_[i + 1] - a;
    double len = norm(seg);
    Vec2 t = (1.0 / len) * seg;
    double u = dot(p - a, t);
    // The first and last segments extend to infinity; inner segments are clamped.
    double lo = i == 0 ? -std::numeric_limits<double>::infinity() : 0.0;
    double hi = i + 1 == n_seg ? std::numeric_limits<double>::infinity() : len;
    u = std::clamp(u, lo, hi);
    Vec2 q = a + u * t;
    double dist = norm(p - q);
    if (dist < best_dist - 1e-12) {
      best_dist = dist;
      best.s_m = cumulative_[i] + u;
      best.tangent = t;
      best.normal = {-t.y, t.x};
      best.d_m = dot(p - q, best.normal);
    }
  }
  return best;
}

std::vector<Vec2> corners(const OrientedRect& r) {
  Vec2 t{std::cos(r.heading_rad), std::sin(r.heading_rad)};
  Vec2 n{-t.y, t.x};
  double hl = 0.5 * r.length_m, hw = 0.5 * r.width_m;
  return {r.centre + hl * t + (-hw) * n, r.centre + hl * t + hw * n, r.centre + (-hl) * t + hw * n,
          r.centre + (-hl) * t + (-hw) * n};
}

namespace {

bool separated_on_axes_of(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    Vec2 e = a[(i + 1) % a.size()] - a[i];
    Vec2 axis{-e.y, e.x};
    double amin = std::numeric_limits<double>::infinity(), amax = -amin;
    double bmin = amin, bmax = -amin;
    for (const Vec2& p : a) {
      double v = dot(p, axis);
      amin = std::min(amin, v);
      amax = std::max(amax, v);
    }
    for (const Vec2& p : b) {
      double v = dot(p, axis);
      bmin = std::min(bmin, v);
      bmax = std::max(bmax, v);
    }
    if (amax < bmin || bmax < amin) return true;
  }
  return false;
}

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  Vec2 ab = b - a;
  double u = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return norm(p - (a + u * ab));
}

}  // namespace

bool overlap(const OrientedRect& a, const OrientedRect& b) {
  auto ca = corners(a), cb = corners(b);
  return !separated_on_axes_of(ca, cb) && !separated_on_axes_of(cb, ca);
}

double distance(const OrientedRect& a, const OrientedRect& b) {
  if (overlap(a, b)) return 0.0;
  auto ca = corners(a), cb = corners(b);
  double best = std::numeric_limits<double>::infinity();
  // For disjoint convex polygons the distance is attained at a vertex of one and an edge of the other.
  for (int pass = 0; pass < 2; ++pass) {
    const auto& p = pass == 0 ? ca : cb;
    const auto& q = pass == 0 ? cb : ca;
    for (const Vec2& v : p)
      for (std::size_t i = 0; i < q.size(); ++i)
        best = std::min(best, point_segment_distance(v, q[i], q[(i + 1) % q.size()]));
  }
  return best;
}

Vec2 axis_aligned_extent(const OrientedRect& r) {
  double c = std::abs(std::cos(r.heading_rad)), s = std::abs(std::sin(r.heading_rad));
  return {r.length_m * c + r.width_m * s, r.length_m * s + r.width_m * c};
}

}  // namespace bftsmpc::scenario
