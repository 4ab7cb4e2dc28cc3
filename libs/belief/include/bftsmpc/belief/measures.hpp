#pragma once
// Measures and constructions from the conformance suites (docs/maths.md §7): information measures,
// distances, and mass functions built from likelihoods / possibilities / probabilities.
//
// Thread-safety: pure functions.

#include <span>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// Σ_{A≠∅} m(A)/|A|.
double specificity(const MassFunction& m);
/// Hartley nonspecificity Σ_{A≠∅} m(A) log2|A|.
double nonspecificity(const MassFunction& m);
/// −Σ_{A≠∅, m(A)>0} m(A) log2 BetP(A) with THEGAME's unnormalised BetP.
double discrepancy(const MassFunction& m);
/// Jousselme distance sqrt(½ (m1−m2)ᵀ D (m1−m2)), D(A,B) = |A∩B|/|A∪B|, D(∅,∅) = 1.
/// Errors: mismatched frames.
Result<double> jousselme_distance(const MassFunction& m1, const MassFunction& m2);
/// (Σ_A |m1(A) − m2(A)|^p)^(1/p). Errors: mismatched frames, p non-finite or < 1.
Result<double> mass_norm(const MassFunction& m1, const MassFunction& m2, double p);

/// Generalised Bayesian theorem (Smets) from per-candidate likelihoods l_i ∈ [0, 1]:
/// m(A) ∝ Π_{i∈A} l_i Π_{i∉A} (1 − l_i), A ≠ ∅. Errors: wrong count, value outside [0,1], all 0.
Result<MassFunction> gbt(std::span<const double> likelihoods);
/// Consonant mass function of a possibility distribution (max must be 1).
/// Errors: empty / too long, value outside [0, 1], max ≠ 1 within 1e-9.
Result<MassFunction> from_possibility(std::span<const double> possibility);
/// Least-committed consonant mass function whose pignistic transform is `probabilities`.
/// Errors: empty / too long, negative / non-finite, Σ ≠ 1 within 1e-9.
Result<MassFunction> pignistic_inverse(std::span<const double> probabilities);

}  // namespace bftsmpc::belief
