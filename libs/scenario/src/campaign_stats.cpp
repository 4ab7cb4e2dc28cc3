#include "bftsmpc/scenario/campaign_stats.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::scenario {

double mean(const std::vector<double>& xs) {
  if (xs.empty()) return 0.0;
  double s = 0.0;
  for (double x : xs) s += x;
  return s / static_cast<double>(xs.size());
}

double quantile_of(std::vector<double> xs, double q) {
  if (xs.empty()) return 0.0;
  std::sort(xs.begin(), xs.end());
  const double pos = q * static_cast<double>(xs.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, xs.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return xs[lo] + frac * (xs[hi] - xs[lo]);
}

double median(std::vector<double> xs) { return quantile_of(std::move(xs), 0.5); }

Interval bootstrap_mean_ci95(const std::vector<double>& xs, int resamples, std::uint64_t seed) {
  if (xs.empty()) return {};
  if (xs.size() == 1) return {xs[0], xs[0]};
  std::mt19937_64 rng(seed);
  const std::uint64_t n = xs.size();
  std::vector<double> means(static_cast<std::size_t>(resamples));
  for (double& m : means) {
    double s = 0.0;
    for (std::uint64_t i = 0; i < n; ++i) s += xs[rng() % n];
    m = s / static_cast<double>(n);
  }
  return {quantile_of(means, 0.025), quantile_of(means, 0.975)};
}

Interval wilson_ci95(long k, long n) {
  BFTSMPC_CHECK(k >= 0 && k <= n, "k=" << k << " n=" << n);
  if (n == 0) return {0.0, 1.0};
  const double z2 = kZ95 * kZ95, nn = static_cast<double>(n), kk = static_cast<double>(k);
  const double centre = (kk + z2 / 2) / (nn + z2);
  const double half = kZ95 * std::sqrt(kk * (nn - kk) / nn + z2 / 4) / (nn + z2);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace bftsmpc::scenario
