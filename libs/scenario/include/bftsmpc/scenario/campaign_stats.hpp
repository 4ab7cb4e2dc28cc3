#pragma once
// The statistics of a campaign (docs/campaign.md, "Intervals"): means, medians, percentile
// bootstrap intervals of a mean, Wilson score intervals of a proportion.
// Thread-safety: pure functions.

#include <cstdint>
#include <vector>

namespace bftsmpc::scenario {

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};

/// Resamples of every bootstrap interval of a campaign.
inline constexpr int kBootstrapResamples = 2000;
/// Seed of the bootstrap's generator (std::mt19937_64), fixed so campaign.json is reproducible.
inline constexpr std::uint64_t kBootstrapSeed = 20240710;
/// z of a two-sided 95 % interval.
inline constexpr double kZ95 = 1.959963984540054;

/// Arithmetic mean; 0 for an empty input.
double mean(const std::vector<double>& xs);
/// Median (mean of the two middle values for an even count); 0 for an empty input.
double median(std::vector<double> xs);
/// Quantile q in [0, 1] by linear interpolation between order statistics (R's type 7); 0 if empty.
double quantile_of(std::vector<double> xs, double q);

/// Percentile bootstrap 95 % interval of the mean: `resamples` resamples with replacement, drawn
/// with std::mt19937_64(seed) (index = the generator's output mod n), the 2.5 % and 97.5 % quantiles
/// (quantile_of) of their means. Empty input: {0, 0}; one value: {x, x}.
Interval bootstrap_mean_ci95(const std::vector<double>& xs, int resamples = kBootstrapResamples,
                             std::uint64_t seed = kBootstrapSeed);

/// Wilson score 95 % interval of k successes in n trials: centre (k + z²/2)/(n + z²), half-width
/// z √(k(n−k)/n + z²/4) / (n + z²). n = 0: {0, 1}. Precondition 0 <= k <= n (checked).
Interval wilson_ci95(long k, long n);

}  // namespace bftsmpc::scenario
