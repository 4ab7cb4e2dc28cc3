#include "bftsmpc/commonroad/lanelet_graph.hpp"

#include "bftsmpc/common/polygon.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>

namespace bftsmpc::commonroad {

const char* to_string(Manoeuvre m) {
  switch (m) {
    case Manoeuvre::follow: return "follow";
    case Manoeuvre::left: return "left";
    case Manoeuvre::right: return "right";
  }
  return "?";
}

namespace {

double dist(Point a, Point b) { return std::hypot(a.x - b.x, a.y - b.y); }

double wrap(double a) {
  constexpr double pi = 3.14159265358979323846;
  while (a > pi) a -= 2 * pi;
  while (a < -pi) a += 2 * pi;
  return a;
}

/// Closest point of a polyline to p: distance and the segment's direction there.
struct Nearest {
  double distance = std::numeric_limits<double>::infinity();
  double heading_rad = 0.0;
};
Nearest nearest(const std::vector<Point>& line, Point p) {
  Nearest best;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    Point a = line[i], b = line[i + 1];
    double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
    if (l2 < 1e-18) continue;
    double t = std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0);
    double d = dist(p, {a.x + t * dx, a.y + t * dy});
    if (d < best.distance) best = {d, std::atan2(dy, dx)};
  }
  return best;
}

}  // namespace

bool contains(const Lanelet& l, Point p) {
  std::vector<Point> poly = l.left;
  poly.insert(poly.end(), l.right.rbegin(), l.right.rend());
  return point_in_polygon(poly, p);
}

double centre_length(const Lanelet& l) {
  auto c = l.centre();
  double s = 0.0;
  for (std::size_t i = 0; i + 1 < c.size(); ++i) s += dist(c[i], c[i + 1]);
  return s;
}

std::optional<int> locate(const Document& doc, Point p, double heading, double max_heading_error, double max_offset) {
  std::optional<int> inside, near;
  double inside_err = std::numeric_limits<double>::infinity(), near_d = max_offset;
  for (const auto& l : doc.lanelets) {
    Nearest n = nearest(l.centre(), p);
    double err = std::abs(wrap(n.heading_rad - heading));
    if (err > max_heading_error) continue;
    if (contains(l, p)) {
      // Overlapping lanelets (intersections): the best-aligned, then the nearest centre line.
      double score = err + 0.01 * n.distance;
      if (score < inside_err) {
        inside_err = score;
        inside = l.id;
      }
    } else if (n.distance <= near_d) {
      near_d = n.distance;
      near = l.id;
    }
  }
  return inside ? inside : near;
}

std::vector<std::vector<int>> routes_from(const Document& doc, int start, double min_length_m, std::size_t max_routes) {
  std::vector<std::vector<int>> out;
  std::vector<int> route;
  std::function<void(int, double)> walk = [&](int id, double length) {
    if (out.size() >= max_routes) return;
    const Lanelet* l = doc.lanelet(id);
    route.push_back(id);
    length += l ? centre_length(*l) : 0.0;
    std::vector<int> next;
    if (l && length < min_length_m)
      for (int s : l->successors)
        if (std::find(route.begin(), route.end(), s) == route.end()) next.push_back(s);
    if (next.empty()) out.push_back(route);
    for (int s : next) walk(s, length);
    route.pop_back();
  };
  walk(start, 0.0);
  return out;
}

std::vector<Point> route_centre(const Document& doc, const std::vector<int>& route) {
  std::vector<Point> out;
  for (int id : route) {
    const Lanelet* l = doc.lanelet(id);
    if (!l) continue;
    for (Point p : l->centre())
      if (out.empty() || dist(out.back(), p) > 1e-6) out.push_back(p);
  }
  return out;
}

std::vector<LaneCandidate> lane_candidates(const Document& doc, int start, double min_length_m, std::size_t max_candidates) {
  std::vector<LaneCandidate> out;
  const Lanelet* l = doc.lanelet(start);
  if (!l) return out;
  auto add = [&](Manoeuvre m, int from) {
    auto routes = routes_from(doc, from, min_length_m, max_candidates);
    for (const auto& r : routes) {
      if (out.size() >= max_candidates) return;
      LaneCandidate c;
      c.manoeuvre = m;
      c.route = r;
      c.name = to_string(m);
      if (routes.size() > 1) {
        // The lanelets this route chose at each fork: unique among the manoeuvre's routes.
        for (std::size_t i = 1; i < r.size(); ++i) {
          const Lanelet* prev = doc.lanelet(r[i - 1]);
          if (prev && prev->successors.size() > 1) c.name += "_" + std::to_string(r[i]);
        }
      }
      c.path = route_centre(doc, r);
      out.push_back(std::move(c));
    }
  };
  add(Manoeuvre::follow, start);
  if (l->adjacent_left && l->adjacent_left->dir == DrivingDir::same) add(Manoeuvre::left, l->adjacent_left->lanelet);
  if (l->adjacent_right && l->adjacent_right->dir == DrivingDir::same) add(Manoeuvre::right, l->adjacent_right->lanelet);
  return out;
}

}  // namespace bftsmpc::commonroad
