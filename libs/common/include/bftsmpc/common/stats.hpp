#pragma once
// Order statistics used by benchmarks and run summaries.

#include <algorithm>
#include <cmath>
#include <vector>

namespace bftsmpc {

struct Summary {
  double median = 0, p99 = 0, max = 0, mean = 0;
  size_t count = 0;
};

/// Nearest-rank quantile q in [0,1] of a copy of xs; 0 for an empty input.
inline double quantile(std::vector<double> xs, double q) {
  if (xs.empty()) return 0.0;
  std::sort(xs.begin(), xs.end());
  double pos = q * static_cast<double>(xs.size() - 1);
  size_t lo = static_cast<size_t>(std::floor(pos));
  size_t hi = std::min(lo + 1, xs.size() - 1);
  double frac = pos - static_cast<double>(lo);
  return xs[lo] * (1.0 - frac) + xs[hi] * frac;
}

inline Summary summarize(const std::vector<double>& xs) {
  Summary s;
  s.count = xs.size();
  if (xs.empty()) return s;
  s.median = quantile(xs, 0.5);
  s.p99 = quantile(xs, 0.99);
  s.max = *std::max_element(xs.begin(), xs.end());
  double sum = 0;
  for (double x : xs) sum += x;
  s.mean = sum / static_cast<double>(xs.size());
  return s;
}

}  // namespace bftsmpc
