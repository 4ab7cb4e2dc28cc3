#include "bftsmpc/belief/transforms.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <string>

#include "bftsmpc/common/check.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

using detail::fmt;
using detail::format_set;

namespace {
constexpr double kOpinionTolerance = 1e-9;

constexpr std::array<std::pair<TransformMethod, std::string_view>, 4> kNames{{
    {TransformMethod::inverse_plausibility, "inverse_plausibility"},
    {TransformMethod::normalized_singletons, "normalized_singletons"},
    {TransformMethod::pignistic, "pignistic"},
    {TransformMethod::plausibility, "plausibility"},
}};

inline size_t idx(FocalSet s) { return static_cast<size_t>(std::countr_zero(s)); }
}  // namespace

std::string_view to_string(TransformMethod method) {
  for (const auto& [m, n] : kNames) {
    if (m == method) return n;
  }
  BFTSMPC_CHECK(false, "method=" << static_cast<int>(method));
  return {};
}

Result<TransformMethod> parse_transform_method(std::string_view name) {
  std::string valid;
  for (const auto& [m, n] : kNames) {
    if (n == name) return m;
    if (!valid.empty()) valid += ", ";
    valid += std::string(n);
  }
  return make_error("unknown transform method '" + std::string(name) + "' (valid: " + valid + ")");
}

Result<std::vector<double>> inverse_plausibility(const MassFunction& m) {
  if (auto s = validate_opinion(m, kOpinionTolerance); !s)
    return make_error("inverse_plausibility: " + s.error().message);
  const auto pl = singleton_plausibilities(m);
  std::vector<double> p(pl.size(), 0.0);
  for (const auto& e : m.focal()) {
    if (cardinality(e.set) == 1) {
      p[idx(e.set)] += e.mass;  // b_θi
      continue;
    }
    // eq. (8): δ(θi, S) = Pl(θi)⁻¹ / Σ_{θj∈S} Pl(θj)⁻¹; Pl(θj) >= m(S) > 0 for θj ∈ S.
    double inv_sum = 0;
    for (FocalSet s = e.set; s; s &= s - 1) inv_sum += 1.0 / pl[idx(s)];
    for (FocalSet s = e.set; s; s &= s - 1) p[idx(s)] += e.mass * (1.0 / pl[idx(s)]) / inv_sum;
  }
  return p;
}

Result<std::vector<double>> normalized_singletons(const MassFunction& m) {
  if (auto s = validate_opinion(m, kOpinionTolerance); !s)
    return make_error("normalized_singletons: " + s.error().message);
  auto b = m.singleton_masses();
  double sum = 0;
  for (double x : b) sum += x;
  if (sum <= 0) {
    // Total ignorance about the singletons: eq. (9) is 0/0; the defined answer is uniform.
    return std::vector<double>(b.size(), 1.0 / static_cast<double>(b.size()));
  }
  for (auto& x : b) x /= sum;
  return b;
}

Result<std::vector<double>> pignistic(const MassFunction& m) {
  const double k = m.empty_mass();
  if (k >= 1.0 - 1e-12)
    return make_error("pignistic: mass " + fmt(k) + " on the empty set leaves nothing to distribute");
  const double total = m.total();
  if (std::abs(total - 1.0) > kOpinionTolerance)
    return make_error("pignistic: masses sum to " + fmt(total) + ", not 1");
  std::vector<double> p(static_cast<size_t>(m.frame_size()), 0.0);
  for (const auto& e : m.focal()) {
    if (e.set == kEmptySet) continue;
    const double share = e.mass / cardinality(e.set);
    for (FocalSet s = e.set; s; s &= s - 1) p[idx(s)] += share;
  }
  for (auto& x : p) x /= (1.0 - k);
  return p;
}

double pignistic_unnormalized_set(const MassFunction& m, FocalSet a) {
  BFTSMPC_CHECK(is_within_frame(a, m.frame_size()), "set=" << a);
  double v = 0;
  for (const auto& e : m.focal()) {
    if (e.set == kEmptySet) continue;
    v += e.mass * cardinality(e.set & a) / cardinality(e.set);
  }
  return v;
}

Result<std::vector<double>> plausibility_transform(const MassFunction& m) {
  auto pl = singleton_plausibilities(m);
  double sum = 0;
  for (double x : pl) sum += x;
  if (sum <= 0)
    return make_error(
        "plausibility_transform: every singleton has plausibility 0 (all mass on the empty set)");
  for (auto& x : pl) x /= sum;
  return pl;
}

Result<std::vector<double>> projected_probability(const MassFunction& m, std::span<const double> base_rates) {
  if (auto s = validate_opinion(m, kOpinionTolerance); !s)
    return make_error("projected_probability: " + s.error().message);
  if (static_cast<int>(base_rates.size()) != m.frame_size()) {
    return make_error("projected_probability: " + std::to_string(base_rates.size()) +
                      " base rates for a frame of " + std::to_string(m.frame_size()) + " candidates");
  }
  double sum = 0;
  for (size_t i = 0; i < base_rates.size(); ++i) {
    if (!std::isfinite(base_rates[i]) || base_rates[i] < 0) {
      return make_error("projected_probability: base rate " + fmt(base_rates[i]) + " of candidate " +
                        std::to_string(i) + " must be finite and >= 0");
    }
    sum += base_rates[i];
  }
  if (std::abs(sum - 1.0) > 1e-9)
    return make_error("projected_probability: base rates sum to " + fmt(sum) + ", not 1");
  std::vector<double> p(base_rates.size(), 0.0);
  for (const auto& e : m.focal()) {
    double a_set = 0;
    for (FocalSet s = e.set; s; s &= s - 1) a_set += base_rates[idx(s)];
    for (FocalSet s = e.set; s; s &= s - 1) {
      p[idx(s)] += a_set > 0 ? e.mass * base_rates[idx(s)] / a_set : e.mass / cardinality(e.set);
    }
  }
  return p;
}

Result<std::vector<double>> transform(const MassFunction& m, TransformMethod method) {
  switch (method) {
    case TransformMethod::inverse_plausibility:
      return inverse_plausibility(m);
    case TransformMethod::normalized_singletons:
      return normalized_singletons(m);
    case TransformMethod::pignistic:
      return pignistic(m);
    case TransformMethod::plausibility:
      return plausibility_transform(m);
  }
  BFTSMPC_CHECK(false, "method=" << static_cast<int>(method));
  return make_error("unreachable");
}

}  // namespace bftsmpc::belief
