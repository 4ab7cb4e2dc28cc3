#include "bftsmpc/belief/tightening.hpp"

#include <cmath>
#include <string>

#include "internal.hpp"

namespace bftsmpc::belief {

using detail::fmt;

namespace {
// |Pl − α| at or below this counts as sgn = 0.
constexpr double kSignTolerance = 1e-12;
// ln of the largest factor returned; beyond it A' → ∞ numerically and the candidate is ignored.
const double kMaxLogFactor = std::log(1e300);
}  // namespace

Result<Tightening> tightening_factor(double plausibility, double uncertainty, double gamma, double alpha) {
  if (!std::isfinite(gamma) || gamma <= 0 || gamma >= 1)
    return make_error("gamma=" + fmt(gamma) + " must be in (0, 1)");
  if (!std::isfinite(alpha) || alpha <= 0 || alpha >= 1)
    return make_error("alpha=" + fmt(alpha) + " must be in (0, 1)");
  if (!std::isfinite(plausibility) || plausibility < 0 || plausibility > 1) {
    return make_error("pl=" + fmt(plausibility) + " must be in [0, 1]");
  }
  if (!std::isfinite(uncertainty) || uncertainty < 0 || uncertainty > 1) {
    return make_error("mu=" + fmt(uncertainty) + " must be in [0, 1]");
  }
  if (uncertainty > plausibility + 1e-9) {
    return make_error("mu=" + fmt(uncertainty) + " exceeds pl=" + fmt(plausibility) +
                      ": the uncertainty m(Theta) can never exceed a candidate's plausibility");
  }
  const double diff = plausibility - alpha;
  if (std::abs(diff) <= kSignTolerance) return Tightening{false, 1.0, 0.0};  // sgn = 0
  if (diff > 0) {
    // λ = μ/Pl ∈ [0, 1]: tightened, γ <= γ^λ <= 1.
    const double lambda = uncertainty / plausibility;
    return Tightening{false, std::pow(gamma, lambda), lambda};
  }
  // Pl < α: λ = −Pl/μ. μ → 0 sends γ^λ → ∞ (A' → ∞): drop the candidate explicitly.
  if (uncertainty <= 0) return Tightening{true, 1.0, 0.0};
  const double lambda = -plausibility / uncertainty;
  const double log_factor = lambda * std::log(gamma);
  if (log_factor > kMaxLogFactor) return Tightening{true, 1.0, 0.0};
  return Tightening{false, std::exp(log_factor), lambda};
}

}  // namespace bftsmpc::belief
