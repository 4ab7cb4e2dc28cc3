#pragma once
// Combination rules and discounting (docs/maths.md §2, Shafer / Smets / Yager / Dubois–Prade).
//
// Every rule takes mass functions over the same frame. Inputs may carry mass on ∅ and need not
// sum to 1 (the rules are the textbook formulas applied to whatever is given); combining a normal
// opinion with a normal opinion gives a normal result for every rule except `conjunctive`, whose
// m(∅) is the conflict K.
//
// N-ary forms: conjunctive, Dempster, disjunctive and Yager combine ALL inputs at once (Yager moves
// the conflict of the n-ary conjunctive combination to Θ, which differs from folding Yager
// pairwise); Dubois–Prade is the n-ary rule (for each tuple of focal sets: intersection if
// non-empty, else union). Cumulative and weighted fusion fold pairwise from the left (see
// fusion.hpp).
//
// Thread-safety: pure functions.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// String names (CLI "rule"): "conjunctive", "dempster", "yager", "dubois_prade", "disjunctive",
/// "cumulative", "weighted".
enum class CombinationRule { conjunctive, dempster, yager, dubois_prade, disjunctive, cumulative, weighted };

std::string_view to_string(CombinationRule rule);
/// Error for an unknown name lists the valid ones.
Result<CombinationRule> parse_combination_rule(std::string_view name);

/// A combined mass function and the conflict between the inputs.
struct Combination {
  MassFunction masses;
  /// K = Σ over tuples of focal sets (one per input) with empty intersection of the product of
  /// their masses, i.e. m(∅) of the n-ary conjunctive combination (inputs' own m(∅) included).
  /// Reported for every rule as a measure of disagreement between the inputs.
  double conflict = 0.0;
};

/// Unnormalised conjunctive rule (TBM): m(A) = Σ_{B∩C=A} m1(B) m2(C); m(∅) = K is kept.
/// Errors: empty input list, frames of different sizes (names both).
Result<Combination> conjunctive(std::span<const MassFunction> inputs);

/// Dempster's rule: conjunctive, then drop m(∅) and divide by the sum of the non-empty masses
/// (= 1 − K for normal inputs). Errors: as conjunctive, and total conflict — the non-empty
/// masses sum to <= 1e-12 — ("total conflict: K=1").
Result<Combination> dempster(std::span<const MassFunction> inputs);

/// Yager's rule: conjunctive, then move m(∅) onto Θ. Errors: as conjunctive.
Result<Combination> yager(std::span<const MassFunction> inputs);

/// Dubois–Prade: each product goes to the intersection of its sets, or to their union if the
/// intersection is empty. Errors: as conjunctive.
Result<Combination> dubois_prade(std::span<const MassFunction> inputs);

/// Disjunctive rule: m(A) = Σ_{B∪C=A} m1(B) m2(C). Errors: as conjunctive.
Result<Combination> disjunctive(std::span<const MassFunction> inputs);

/// Dispatch on `rule` (cumulative / weighted call fusion.hpp's folds).
/// Errors: those of the rule called.
Result<Combination> combine(std::span<const MassFunction> inputs, CombinationRule rule);

/// Shafer discounting with DISCOUNT RATE `discount_rate` (not the reliability 1 − rate):
/// m'(A) = (1 − rate) m(A) for A ≠ Θ, m'(Θ) = (1 − rate) m(Θ) + rate.
/// Errors: rate non-finite or outside [0, 1] (names it).
Result<MassFunction> discount(const MassFunction& m, double discount_rate);

/// Weakening: like discounting but the `weakening_rate` mass goes to ∅.
/// Errors: rate non-finite or outside [0, 1].
Result<MassFunction> weaken(const MassFunction& m, double weakening_rate);

/// Dempster conditioning on `given`: conjunctive with the categorical m(given) = 1, then
/// Dempster-normalised if `normalize`. Errors: given = ∅ or outside the frame; total conflict.
Result<MassFunction> condition(const MassFunction& m, FocalSet given, bool normalize);

/// Drop m(∅) and rescale the rest to sum 1. Errors: non-empty masses sum to <= 1e-12.
Result<MassFunction> normalize_dempster(const MassFunction& m);

/// Divide every mass (∅ included) by the total. Errors: total <= 0.
Result<MassFunction> normalize_sum(const MassFunction& m);

/// Arithmetic mean of the masses. Errors: empty list, mismatched frames.
Result<MassFunction> average(std::span<const MassFunction> inputs);

/// Murphy (2000): average the n inputs, then Dempster-combine n copies of the average.
/// Errors: as average and dempster.
Result<MassFunction> murphy(std::span<const MassFunction> inputs);

/// Denœux's canonical conjunctive weights w(A), A ≠ Θ, in the order of the 2^M − 1 subsets by
/// bitmask value (index = bitmask). Errors: m(Θ) = 0 (dogmatic: some q(B) = 0) ; M > 12 (cost).
Result<std::vector<double>> weight_function(const MassFunction& m);

/// Denœux's cautious rule: w12(A) = min(w1(A), w2(A)), then the mass function with those weights.
/// The result may carry m(∅). Errors: as weight_function, mismatched frames.
Result<MassFunction> cautious(const MassFunction& m1, const MassFunction& m2);

}  // namespace bftsmpc::belief
