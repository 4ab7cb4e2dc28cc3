// Point-in-polygon test shared by the CommonRoad lanelet lookup and the goal regions.
#pragma once

#include <cstddef>
#include <vector>

namespace bftsmpc {

/// Whether p lies inside the simple polygon `poly` (vertices in order, closed implicitly), by the
/// even-odd crossing rule. P is any point type with double members x and y. Points exactly on an
/// edge may count either way. An empty polygon contains nothing. Thread-safety: pure function.
template <typename P>
bool point_in_polygon(const std::vector<P>& poly, const P& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i].y > p.y) != (poly[j].y > p.y) &&
        p.x < (poly[j].x - poly[i].x) * (p.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
      in = !in;
  }
  return in;
}

}  // namespace bftsmpc
