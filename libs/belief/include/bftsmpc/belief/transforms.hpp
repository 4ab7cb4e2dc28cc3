#pragma once
// From opinions to probabilities over the candidates (docs/maths.md §3, paper eq. (7)–(9)).
//
// Every function returns p in candidate (bit) order, Σ p = 1.
// Thread-safety: pure functions.

#include <span>
#include <string_view>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// String names (CLI "method" of op "transform"): "inverse_plausibility", "normalized_singletons",
/// "pignistic", "plausibility".
enum class TransformMethod { inverse_plausibility, normalized_singletons, pignistic, plausibility };

std::string_view to_string(TransformMethod method);
/// Error for an unknown name lists the valid ones.
Result<TransformMethod> parse_transform_method(std::string_view name);

/// Inverse plausibility transform, eq. (7)–(8):
///   p_θi = b_θi + Σ_{S ⊋ {θi}} b_S · δ(θi, S),  δ(θi, S) = Pl(θi)⁻¹ / Σ_{θj∈S} Pl(θj)⁻¹,
/// over focal sets with b_S > 0. Theorem 1: b_θi <= p_θi <= Pl(θi), Σ p = 1.
/// Errors: `m` is not an opinion (m(∅) > 1e-9 or Σ m ≠ 1 beyond 1e-9; names the value).
Result<std::vector<double>> inverse_plausibility(const MassFunction& m);

/// Normalised singletons, eq. (9): p_i = b_θi / Σ_j b_θj (neglects μ and unions).
/// Under total ignorance (Σ_j b_θj = 0) the answer is the uniform 1/M.
/// Errors: `m` is not an opinion.
Result<std::vector<double>> normalized_singletons(const MassFunction& m);

/// Pignistic BetP(θ) = Σ_{A∋θ} m(A)/|A| / (1 − m(∅)).
/// Errors: m(∅) >= 1 − 1e-12 (nothing left to distribute); Σ m ≠ 1 beyond 1e-9.
Result<std::vector<double>> pignistic(const MassFunction& m);

/// THEGAME's unnormalised BetP of a set: Σ_{B≠∅} m(B)|A∩B|/|B| (no 1 − m(∅) division).
/// Precondition: `a` inside the frame.
double pignistic_unnormalized_set(const MassFunction& m, FocalSet a);

/// Plausibility transform P(θ) = Pl(θ) / Σ_y Pl(y). Errors: Σ Pl = 0 (all mass on ∅).
Result<std::vector<double>> plausibility_transform(const MassFunction& m);

/// Subjective-logic projected probability with base rates a (Σ a = 1):
///   P(x) = Σ_{A∋x} m(A) · a(x)/a(A),  a(A) = Σ_{y∈A} a(y)
/// (singletons keep their mass, Θ is split by a). A focal set with a(A) = 0 is split uniformly.
/// Errors: `m` not an opinion; `base_rates` of the wrong length, negative / non-finite, or not
/// summing to 1 within 1e-9 (names the value).
Result<std::vector<double>> projected_probability(const MassFunction& m, std::span<const double> base_rates);

/// Dispatch on `method`. Errors: those of the transform called.
Result<std::vector<double>> transform(const MassFunction& m, TransformMethod method);

}  // namespace bftsmpc::belief
