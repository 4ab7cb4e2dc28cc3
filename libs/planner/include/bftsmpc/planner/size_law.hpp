#pragma once
// Keep-out ellipse sizing of the collision-avoidance chance constraints (docs/maths.md §5).
// Pure functions, thread-safe.

#include <Eigen/Core>

namespace bftsmpc::planner {

/// kappa(beta) = -2 ln(1 - beta), the 2-D chi-square quantile. Precondition 0 <= beta < 1 (checked).
/// beta 0.5 -> 1.386294, 0.85 -> 3.79424, 0.9 -> 4.60517, 0.99 -> 9.21034.
double kappa(double beta);

/// Phi^-1(p), the standard normal quantile (Acklam's rational approximation refined by one
/// Halley step, |error| < 1e-12). Precondition 0 < p < 1 (checked).
double normal_quantile(double p);

/// Footprint semi-axes (a0, b0) = factor * ((l_EV + l_TP)/2, (w_EV + w_TP)/2).
Eigen::Vector2d footprint_semi_axes(double ev_length_m, double ev_width_m, double tp_length_m, double tp_width_m,
                                    double enclosing_factor);

/// Confidence-region law (a): (a0 + sqrt(kappa(beta) Sigma_xx), b0 + sqrt(kappa(beta) Sigma_yy)).
Eigen::Vector2d confidence_region_semi_axes(const Eigen::Vector2d& footprint_semi_axes, double beta,
                                            const Eigen::Matrix2d& position_covariance);

/// Linearised Gaussian law (b), evaluated at EV position p for a TP at mu:
///  g = (p - mu)^T A0 (p - mu) - 1, spread = sqrt(grad g^T Sigma grad g) with grad g = 2 A0 (p - mu),
///  margin = c * spread with c = linearized_quantile(beta, keep_footprint); the constraint is g >= margin.
struct LinearizedGaussianTerms {
  double g = 0.0;
  double spread = 0.0;
  double margin = 0.0;
};
LinearizedGaussianTerms linearized_gaussian_terms(const Eigen::Matrix2d& a0, const Eigen::Vector2d& p_minus_mu,
                                                  const Eigen::Matrix2d& position_covariance, double beta,
                                                  bool keep_footprint);

/// The factor c of the linearised law's margin c * spread for a candidate with risk beta:
///  keep_footprint: max(Phi^-1(beta), 0), 0 for beta <= 0 (the constraint g >= c * spread never
///    admits g < 0, the inside of the nominal footprint ellipse; PlannerConfig::linearized_keep_footprint);
///  else Phi^-1(beta), -1e3 for beta <= 0 (docs/maths.md §5 as written; negative below beta = 0.5).
/// Precondition beta < 1 (checked). beta 0.2 -> 0 (keep) / -0.841621; 0.85 -> 1.036433 either way.
double linearized_quantile(double beta, bool keep_footprint);

}  // namespace bftsmpc::planner
