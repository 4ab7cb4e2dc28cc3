#pragma once
// The constraint-tightening factor γ^λ of the paper's section III-B (docs/maths.md §4).
//
//   λ = sgn(Pl_i − α) · (μ / Pl_i)^{sgn(Pl_i − α)},  A' = γ^λ A,  0 < γ < 1, 0 < α < 1.
//
//  - Pl > α: λ = μ/Pl ∈ [0, 1], γ <= γ^λ <= 1 (tightened; 1 when μ = 0, γ when μ = Pl).
//  - Pl < α: λ = −Pl/μ <= −1, γ^λ >= 1/γ (relaxed). μ = 0 (or γ^λ beyond 1e300) means A' → ∞:
//    the candidate is IGNORED, returned explicitly as `ignore = true`, never as γ^(−∞).
//  - |Pl − α| <= 1e-12: sgn = 0, λ = 0, factor 1.
// Scaling A by f scales the ellipse semi-axes by 1/√f.
// Test vectors (γ = .5, α = .2), (Pl, μ) → factor: (.9,.5) → .680395; (.6,.5) → .561231;
// (.6,.6) → .5; (.9,.1) → .925875; (.9,0) → 1; (.15,.1) → 2.828427; (.15,.01) → 32768.
//
// Thread-safety: pure function.

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

struct Tightening {
  /// True: drop the candidate's constraint (factor and lambda are then meaningless: 1 and 0).
  bool ignore = false;
  /// γ^λ, the factor on the ellipse matrix A (> 0, finite).
  double factor = 1.0;
  /// λ.
  double lambda = 0.0;
};

/// γ^λ for a candidate with plausibility `plausibility` = Pl({θi}) and uncertainty
/// `uncertainty` = μ = m(Θ).
/// Errors (naming the value): γ or α non-finite or outside (0, 1); Pl or μ non-finite or outside
/// [0, 1]; μ > Pl + 1e-9 (impossible for an opinion: m(Θ) <= Pl({θi})).
Result<Tightening> tightening_factor(double plausibility, double uncertainty, double gamma, double alpha);

}  // namespace bftsmpc::belief
