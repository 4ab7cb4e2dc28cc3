#include "bftsmpc/scenario/replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::scenario {

RecordedState replay_at(const std::vector<RecordedState>& states, double t) {
  BFTSMPC_CHECK(!states.empty(), "no recorded states");
  if (t <= states.front().t_s) return states.front();
  if (t >= states.back().t_s) {
    RecordedState s = states.back();
    s.position_m = s.position_m + (t - s.t_s) * s.velocity_mps;
    s.t_s = t;
    return s;
  }
  auto hi = std::upper_bound(states.begin(), states.end(), t, [](double v, const RecordedState& s) { return v < s.t_s; });
  const RecordedState& b = *hi;
  const RecordedState& a = *(hi - 1);
  const double w = (t - a.t_s) / (b.t_s - a.t_s);
  RecordedState s;
  s.t_s = t;
  s.position_m = a.position_m + w * (b.position_m - a.position_m);
  s.velocity_mps = a.velocity_mps + w * (b.velocity_mps - a.velocity_mps);
  const double dh = std::remainder(b.heading_rad - a.heading_rad, 2.0 * 3.14159265358979323846);
  s.heading_rad = a.heading_rad + w * dh;
  return s;
}

std::size_t nearest_candidate(const std::vector<Path>& paths, Vec2 p) {
  BFTSMPC_CHECK(!paths.empty(), "no candidate paths");
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < paths.size(); ++c) {
    double d = std::abs(paths[c].project(p).d_m);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

}  // namespace bftsmpc::scenario
