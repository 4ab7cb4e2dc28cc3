#include "bftsmpc/belief/combination.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "bftsmpc/belief/fusion.hpp"
#include "bftsmpc/common/check.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

using detail::check_same_frame;
using detail::fmt;
using detail::format_set;
using detail::MassAccumulator;

namespace {

constexpr std::array<std::pair<CombinationRule, std::string_view>, 7> kRuleNames{{
    {CombinationRule::conjunctive, "conjunctive"},
    {CombinationRule::dempster, "dempster"},
    {CombinationRule::yager, "yager"},
    {CombinationRule::dubois_prade, "dubois_prade"},
    {CombinationRule::disjunctive, "disjunctive"},
    {CombinationRule::cumulative, "cumulative"},
    {CombinationRule::weighted, "weighted"},
}};

// Normalisation threshold below which Dempster's rule reports total conflict.
constexpr double kTotalConflict = 1e-12;

template <typename SetOp>
MassFunction combine_pair(const MassFunction& a, const MassFunction& b, SetOp op) {
  MassAccumulator acc(a.frame_size());
  for (const auto& x : a.focal()) {
    for (const auto& y : b.focal()) acc.add(op(x.set, y.set), x.mass * y.mass);
  }
  return acc.finish();
}

MassFunction conjunctive_unchecked(std::span<const MassFunction> inputs) {
  MassFunction m = inputs[0];
  for (size_t i = 1; i < inputs.size(); ++i) {
    m = combine_pair(m, inputs[i], [](FocalSet x, FocalSet y) { return x & y; });
  }
  return m;
}

Result<MassFunction> normalize_non_empty(const MassFunction& m, double conflict) {
  double z = 0;
  for (const auto& e : m.focal()) {
    if (e.set != kEmptySet) z += e.mass;
  }
  if (z <= kTotalConflict) {
    return make_error("total conflict: K=" + fmt(conflict) + ", the non-empty masses sum to " + fmt(z) +
                      ", nothing to normalise");
  }
  std::vector<FocalEntry> out;
  for (const auto& e : m.focal()) {
    if (e.set != kEmptySet) out.push_back({e.set, e.mass / z});
  }
  return MassFunction::from_trusted(m.frame_size(), std::move(out));
}

Status check_rate(double rate, const char* name) {
  if (!std::isfinite(rate) || rate < 0 || rate > 1) {
    return make_error(std::string(name) + "=" + fmt(rate) + " must be in [0, 1]");
  }
  return Ok{};
}

}  // namespace

std::string_view to_string(CombinationRule rule) {
  for (const auto& [r, n] : kRuleNames) {
    if (r == rule) return n;
  }
  BFTSMPC_CHECK(false, "rule=" << static_cast<int>(rule));
  return {};
}

Result<CombinationRule> parse_combination_rule(std::string_view name) {
  std::string valid;
  for (const auto& [r, n] : kRuleNames) {
    if (n == name) return r;
    if (!valid.empty()) valid += ", ";
    valid += std::string(n);
  }
  return make_error("unknown combination rule '" + std::string(name) + "' (valid: " + valid + ")");
}

Result<Combination> conjunctive(std::span<const MassFunction> inputs) {
  if (auto s = check_same_frame(inputs, "conjunctive"); !s) return s.error();
  MassFunction m = conjunctive_unchecked(inputs);
  double k = m.empty_mass();
  return Combination{std::move(m), k};
}

Result<Combination> dempster(std::span<const MassFunction> inputs) {
  if (auto s = check_same_frame(inputs, "dempster"); !s) return s.error();
  MassFunction c = conjunctive_unchecked(inputs);
  double k = c.empty_mass();
  auto n = normalize_non_empty(c, k);
  if (!n) return n.error();
  return Combination{std::move(n).value(), k};
}

Result<Combination> yager(std::span<const MassFunction> inputs) {
  if (auto s = check_same_frame(inputs, "yager"); !s) return s.error();
  MassFunction c = conjunctive_unchecked(inputs);
  double k = c.empty_mass();
  std::vector<FocalEntry> out;
  for (const auto& e : c.focal()) out.push_back({e.set == kEmptySet ? c.frame() : e.set, e.mass});
  return Combination{MassFunction::from_trusted(c.frame_size(), std::move(out)), k};
}

Result<Combination> dubois_prade(std::span<const MassFunction> inputs) {
  if (auto s = check_same_frame(inputs, "dubois_prade"); !s) return s.error();
  const int m = inputs[0].frame_size();
  MassAccumulator acc(m);
  double conflict = 0;
  // Depth-first over every tuple of focal sets, one per input (the n-ary rule).
  auto rec = [&](auto&& self, size_t depth, FocalSet inter, FocalSet uni, double w) -> void {
    if (w == 0.0) return;
    if (depth == inputs.size()) {
      if (inter != kEmptySet) {
        acc.add(inter, w);
      } else {
        conflict += w;
        acc.add(uni, w);
      }
      return;
    }
    for (const auto& e : inputs[depth].focal()) self(self, depth + 1, inter & e.set, uni | e.set, w * e.mass);
  };
  rec(rec, 0, full_set(m), kEmptySet, 1.0);
  return Combination{acc.finish(), conflict};
}

Result<Combination> disjunctive(std::span<const MassFunction> inputs) {
  if (auto s = check_same_frame(inputs, "disjunctive"); !s) return s.error();
  MassFunction d = inputs[0];
  for (size_t i = 1; i < inputs.size(); ++i) {
    d = combine_pair(d, inputs[i], [](FocalSet x, FocalSet y) { return x | y; });
  }
  double k = conjunctive_unchecked(inputs).empty_mass();
  return Combination{std::move(d), k};
}

Result<Combination> combine(std::span<const MassFunction> inputs, CombinationRule rule) {
  switch (rule) {
    case CombinationRule::conjunctive:
      return conjunctive(inputs);
    case CombinationRule::dempster:
      return dempster(inputs);
    case CombinationRule::yager:
      return yager(inputs);
    case CombinationRule::dubois_prade:
      return dubois_prade(inputs);
    case CombinationRule::disjunctive:
      return disjunctive(inputs);
    case CombinationRule::cumulative:
    case CombinationRule::weighted: {
      auto f = rule == CombinationRule::cumulative ? cumulative_fusion(inputs) : weighted_fusion(inputs);
      if (!f) return f.error();
      double k = conjunctive_unchecked(inputs).empty_mass();
      return Combination{std::move(f).value(), k};
    }
  }
  BFTSMPC_CHECK(false, "rule=" << static_cast<int>(rule));
  return make_error("unreachable");
}

Result<MassFunction> discount(const MassFunction& m, double discount_rate) {
  if (auto s = check_rate(discount_rate, "discount_rate"); !s) return s.error();
  std::vector<FocalEntry> out;
  for (const auto& e : m.focal()) out.push_back({e.set, (1.0 - discount_rate) * e.mass});
  out.push_back({m.frame(), discount_rate});
  return MassFunction::from_trusted(m.frame_size(), std::move(out));
}

Result<MassFunction> weaken(const MassFunction& m, double weakening_rate) {
  if (auto s = check_rate(weakening_rate, "weakening_rate"); !s) return s.error();
  std::vector<FocalEntry> out;
  for (const auto& e : m.focal()) out.push_back({e.set, (1.0 - weakening_rate) * e.mass});
  out.push_back({kEmptySet, weakening_rate});
  return MassFunction::from_trusted(m.frame_size(), std::move(out));
}

Result<MassFunction> condition(const MassFunction& m, FocalSet given, bool normalize) {
  if (given == kEmptySet) return make_error("condition: the conditioning set is empty");
  if (!is_within_frame(given, m.frame_size())) {
    return make_error("condition: set " + format_set(given) + " is outside the frame of " +
                      std::to_string(m.frame_size()) + " candidates");
  }
  MassFunction c = combine_pair(m, MassFunction::from_trusted(m.frame_size(), {{given, 1.0}}),
                                [](FocalSet x, FocalSet y) { return x & y; });
  if (!normalize) return c;
  return normalize_non_empty(c, c.empty_mass());
}

Result<MassFunction> normalize_dempster(const MassFunction& m) {
  return normalize_non_empty(m, m.empty_mass());
}

Result<MassFunction> normalize_sum(const MassFunction& m) {
  double t = m.total();
  if (!(t > 0)) return make_error("normalize_sum: total mass " + fmt(t) + " is not positive");
  std::vector<FocalEntry> out;
  for (const auto& e : m.focal()) out.push_back({e.set, e.mass / t});
  return MassFunction::from_trusted(m.frame_size(), std::move(out));
}

Result<MassFunction> average(std::span<const MassFunction> inputs) {
  if (auto s = check_same_frame(inputs, "average"); !s) return s.error();
  MassAccumulator acc(inputs[0].frame_size());
  const double n = static_cast<double>(inputs.size());
  for (const auto& m : inputs) {
    for (const auto& e : m.focal()) acc.add(e.set, e.mass / n);
  }
  return acc.finish();
}

Result<MassFunction> murphy(std::span<const MassFunction> inputs) {
  auto avg = average(inputs);
  if (!avg) return avg.error();
  std::vector<MassFunction> copies(inputs.size(), *avg);
  auto d = dempster(copies);
  if (!d) return d.error();
  return std::move(d).value().masses;
}

namespace {
// q for every subset (index = bitmask).
std::vector<double> all_commonalities(const MassFunction& m) {
  const size_t n = size_t{1} << m.frame_size();
  std::vector<double> q(n, 0.0);
  for (const auto& e : m.focal()) {
    // Every subset of e.set gets e.mass.
    for (FocalSet s = e.set;; s = (s - 1) & e.set) {
      q[s] += e.mass;
      if (s == 0) break;
    }
  }
  return q;
}
constexpr int kMaxWeightFrame = 12;
}  // namespace

Result<std::vector<double>> weight_function(const MassFunction& m) {
  if (m.frame_size() > kMaxWeightFrame) {
    return make_error("weight_function: frame of " + std::to_string(m.frame_size()) + " candidates exceeds " +
                      std::to_string(kMaxWeightFrame) + " (cost 3^M)");
  }
  if (m.uncertainty() <= 0) return make_error("weight_function: m(Theta)=0, the mass function is dogmatic");
  const FocalSet full = m.frame();
  auto q = all_commonalities(m);
  std::vector<double> w(full, 1.0);  // index = A, A != full
  for (FocalSet a = 0; a < full; ++a) {
    // ln w(A) = -Σ_{B⊇A} (-1)^{|B|-|A|} ln q(B)
    double lw = 0;
    const FocalSet rest = full & ~a;
    for (FocalSet extra = rest;; extra = (extra - 1) & rest) {
      const FocalSet b = a | extra;
      const int parity = cardinality(extra) % 2;
      lw += (parity == 1 ? 1.0 : -1.0) * std::log(q[b]);
      if (extra == 0) break;
    }
    w[a] = std::exp(lw);
  }
  return w;
}

Result<MassFunction> cautious(const MassFunction& m1, const MassFunction& m2) {
  if (m1.frame_size() != m2.frame_size()) {
    return make_error("cautious: frames of " + std::to_string(m1.frame_size()) + " and " +
                      std::to_string(m2.frame_size()) + " candidates differ");
  }
  auto w1 = weight_function(m1);
  if (!w1) return w1.error();
  auto w2 = weight_function(m2);
  if (!w2) return w2.error();
  const FocalSet full = m1.frame();
  // q(B) = Π_{A≠Θ, B⊄A} w(A); then Möbius inversion m(A) = Σ_{B⊇A} (-1)^{|B|-|A|} q(B).
  std::vector<double> q(size_t{full} + 1, 1.0);
  for (FocalSet a = 0; a < full; ++a) {
    const double w = std::min((*w1)[a], (*w2)[a]);
    for (FocalSet b = 0; b <= full; ++b) {
      if ((b & ~a) != 0) q[b] *= w;
    }
  }
  std::vector<FocalEntry> out;
  for (FocalSet a = 0; a <= full; ++a) {
    double v = 0;
    const FocalSet rest = full & ~a;
    for (FocalSet extra = rest;; extra = (extra - 1) & rest) {
      v += (cardinality(extra) % 2 ? -1.0 : 1.0) * q[a | extra];
      if (extra == 0) break;
    }
    if (std::abs(v) < 1e-14) v = 0;
    BFTSMPC_CHECK(v >= -1e-9, "cautious produced negative mass " << v);
    if (v > 0) out.push_back({a, v});
  }
  return MassFunction::from_trusted(m1.frame_size(), std::move(out));
}

}  // namespace bftsmpc::belief
