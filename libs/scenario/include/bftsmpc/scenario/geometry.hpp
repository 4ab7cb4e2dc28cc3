#pragma once
// Planar geometry of the scenario world: points, polyline paths with a Frenet frame, oriented
// rectangles (footprints) with overlap and distance tests.
//
// Coordinates: x longitudinal (metres, along the EV's road), y lateral (metres, to the left).
// Thread-safety: value types and pure functions.

#include <vector>

namespace bftsmpc::scenario {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
double norm(Vec2 a);

/// A point of a path in its Frenet frame: arc length s (m) from the first point, signed lateral
/// offset d (m, positive to the left of the direction of travel), the unit tangent and the unit
/// normal (tangent rotated +90°) at s.
struct FrenetPoint {
  double s_m = 0.0;
  double d_m = 0.0;
  Vec2 tangent{1.0, 0.0};
  Vec2 normal{0.0, 1.0};
};

/// A polyline path, travelled from the first point to the last. Beyond the ends it is extended
/// along the first / last segment, so every s in (−∞, ∞) has a point.
class Path {
 public:
  /// Precondition (BFTSMPC_CHECK): at least two points, consecutive points distinct (> 1e-9 m).
  explicit Path(std::vector<Vec2> points);
  const std::vector<Vec2>& points() const { return points_; }
  double length_m() const { return cumulative_.back(); }
  /// Position at arc length s (clamped segments extended linearly beyond the ends).
  Vec2 point_at(double s_m) const;
  /// Unit tangent at arc length s (that of the segment holding s).
  Vec2 tangent_at(double s_m) const;
  /// Closest-point projection of p: arc length, signed offset, tangent and normal there.
  /// Points beyond the ends project onto the extensions.
  FrenetPoint project(Vec2 p) const;
  /// The world point with Frenet coordinates (s, d).
  Vec2 to_world(double s_m, double d_m) const;

 private:
  std::size_t segment_of(double s_m) const;
  std::vector<Vec2> points_;
  std::vector<double> cumulative_;  // arc length at each point
};

/// A rectangle of length (along heading) × width centred at `centre`, rotated by `heading_rad`.
struct OrientedRect {
  Vec2 centre;
  double heading_rad = 0.0;
  double length_m = 0.0;
  double width_m = 0.0;
};

/// Corners in counter-clockwise order.
std::vector<Vec2> corners(const OrientedRect& r);
/// True if the closed rectangles share at least one point (separating-axis test).
bool overlap(const OrientedRect& a, const OrientedRect& b);
/// Euclidean distance between the rectangles' boundaries (m); 0 when they overlap.
double distance(const OrientedRect& a, const OrientedRect& b);
/// Extents (m) of the rectangle's axis-aligned bounding box: {along x, along y}.
Vec2 axis_aligned_extent(const OrientedRect& r);

}  // namespace bftsmpc::scenario
