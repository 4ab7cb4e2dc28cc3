#include "bftsmpc/belief/measures.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "bftsmpc/belief/transforms.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

using detail::fmt;

double specificity(const MassFunction& m) {
  double s = 0;
  for (const auto& e : m.focal()) {
    if (e.set != kEmptySet) s += e.mass / cardinality(e.set);
  }
  return s;
}

double nonspecificity(const MassFunction& m) {
  double s = 0;
  for (const auto& e : m.focal()) {
    if (e.set != kEmptySet) s += e.mass * std::log2(static_cast<double>(cardinality(e.set)));
  }
  return s;
}

double discrepancy(const MassFunction& m) {
  double s = 0;
  for (const auto& e : m.focal()) {
    if (e.set != kEmptySet && e.mass > 0) s -= e.mass * std::log2(pignistic_unnormalized_set(m, e.set));
  }
  return s;
}

namespace {
Status same_frame(const MassFunction& a, const MassFunction& b, const char* what) {
  if (a.frame_size() != b.frame_size()) {
    return make_error(std::string(what) + ": frames of " + std::to_string(a.frame_size()) + " and " +
                      std::to_string(b.frame_size()) + " candidates differ");
  }
  return Ok{};
}
// Differences m1(A) − m2(A) over the union of focal sets.
std::vector<FocalEntry> differences(const MassFunction& a, const MassFunction& b) {
  std::vector<FocalEntry> d;
  for (const auto& e : a.focal()) d.push_back({e.set, e.mass - b.mass(e.set)});
  for (const auto& e : b.focal()) {
    if (a.mass(e.set) == 0.0) d.push_back({e.set, -e.mass});
  }
  return d;
}
}  // namespace

Result<double> jousselme_distance(const MassFunction& m1, const MassFunction& m2) {
  if (auto s = same_frame(m1, m2, "jousselme_distance"); !s) return s.error();
  const auto d = differences(m1, m2);
  double tot = 0;
  for (const auto& x : d) {
    for (const auto& y : d) {
      const FocalSet u = x.set | y.set;
      const double jac =
          u == kEmptySet ? 1.0 : static_cast<double>(cardinality(x.set & y.set)) / cardinality(u);
      tot += x.mass * y.mass * jac;
    }
  }
  return std::sqrt(std::max(0.0, 0.5 * tot));
}

Result<double> mass_norm(const MassFunction& m1, const MassFunction& m2, double p) {
  if (auto s = same_frame(m1, m2, "mass_norm"); !s) return s.error();
  if (!std::isfinite(p) || p < 1) return make_error("mass_norm: p=" + fmt(p) + " must be finite and >= 1");
  double s = 0;
  for (const auto& x : differences(m1, m2)) s += std::pow(std::abs(x.mass), p);
  return std::pow(s, 1.0 / p);
}

namespace {
Status check_distribution(std::span<const double> v, const char* what, double lo, double hi) {
  if (auto s = validate_frame_size(static_cast<int>(v.size())); !s)
    return make_error(std::string(what) + ": " + s.error().message);
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]) || v[i] < lo || v[i] > hi) {
      return make_error(std::string(what) + ": value " + fmt(v[i]) + " of candidate " + std::to_string(i) +
                        " must be in [" + fmt(lo) + ", " + fmt(hi) + "]");
    }
  }
  return Ok{};
}

// Indices sorted by decreasing value (stable, so ties keep frame order).
std::vector<size_t> by_decreasing(std::span<const double> v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] > v[b]; });
  return order;
}

// Consonant mass function: the i-th nested set (top i+1 values) gets weight(i) · (v_i − v_{i+1}).
template <typename Weight>
MassFunction consonant(std::span<const double> v, Weight weight) {
  const auto order = by_decreasing(v);
  std::vector<FocalEntry> out;
  FocalSet s = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    s |= singleton(static_cast<int>(order[i]));
    const double next = i + 1 < order.size() ? v[order[i + 1]] : 0.0;
    out.push_back({s, weight(i) * (v[order[i]] - next)});
  }
  return MassFunction::from_trusted(static_cast<int>(v.size()), std::move(out));
}
}  // namespace

Result<MassFunction> gbt(std::span<const double> likelihoods) {
  if (auto s = check_distribution(likelihoods, "gbt", 0.0, 1.0); !s) return s.error();
  const int m = static_cast<int>(likelihoods.size());
  double none = 1;
  for (double l : likelihoods) none *= 1.0 - l;
  const double z = 1.0 - none;
  if (z <= 0) return make_error("gbt: every likelihood is 0, nothing supports any candidate");
  std::vector<FocalEntry> out;
  for (FocalSet a = 1; a <= full_set(m); ++a) {
    double v = 1;
    for (int i = 0; i < m; ++i)
      v *= (a & singleton(i)) ? likelihoods[static_cast<size_t>(i)]
                              : 1.0 - likelihoods[static_cast<size_t>(i)];
    if (v > 0) out.push_back({a, v / z});
  }
  return MassFunction::from_trusted(m, std::move(out));
}

Result<MassFunction> from_possibility(std::span<const double> possibility) {
  if (auto s = check_distribution(possibility, "from_possibility", 0.0, 1.0); !s) return s.error();
  const double mx = *std::max_element(possibility.begin(), possibility.end());
  if (std::abs(mx - 1.0) > 1e-9)
    return make_error("from_possibility: maximum possibility " + fmt(mx) + " must be 1");
  return consonant(possibility, [](size_t) { return 1.0; });
}

Result<MassFunction> pignistic_inverse(std::span<const double> probabilities) {
  if (auto s = check_distribution(probabilities, "pignistic_inverse", 0.0, 1.0); !s) return s.error();
  const double sum = std::accumulate(probabilities.begin(), probabilities.end(), 0.0);
  if (std::abs(sum - 1.0) > 1e-9)
    return make_error("pignistic_inverse: probabilities sum to " + fmt(sum) + ", not 1");
  return consonant(probabilities, [](size_t i) { return static_cast<double>(i + 1); });
}

}  // namespace bftsmpc::belief
