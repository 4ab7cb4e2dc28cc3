#include "bftsmpc/planner/size_law.hpp"

#include <cmath>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::planner {

double kappa(double beta) {
  BFTSMPC_CHECK(beta >= 0.0 && beta < 1.0, "beta=" << beta);
  return -2.0 * std::log1p(-beta);
}

double normal_quantile(double p) {
  BFTSMPC_CHECK(p > 0.0 && p < 1.0, "p=" << p);
  // Acklam's algorithm.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double p_low = 0.02425;
  double x;
  if (p < p_low) {
    double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - p_low) {
    double q = p - 0.5;
    double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // One Halley refinement with the exact CDF.
  double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  double u = e * std::sqrt(2.0 * M_PI) * std::exp(x * x / 2.0);
  x = x - u / (1.0 + x * u / 2.0);
  return x;
}

Eigen::Vector2d footprint_semi_axes(double ev_length_m, double ev_width_m, double tp_length_m, double tp_width_m,
                                    double enclosing_factor) {
  return {enclosing_factor * 0.5 * (ev_length_m + tp_length_m), enclosing_factor * 0.5 * (ev_width_m + tp_width_m)};
}

Eigen::Vector2d confidence_region_semi_axes(const Eigen::Vector2d& footprint, double beta,
                                            const Eigen::Matrix2d& cov) {
  const double k = kappa(beta);
  return {footprint(0) + std::sqrt(k * std::max(0.0, cov(0, 0))), footprint(1) + std::sqrt(k * std::max(0.0, cov(1, 1)))};
}

double linearized_quantile(double beta, bool keep_footprint) {
  BFTSMPC_CHECK(beta < 1.0, "beta=" << beta);
  // Without the floor, beta < 0.5 gives a negative margin: g >= -|c| spread lets the plan enter the
  // nominal footprint (g < 0) by up to |c| spread, a plan to hit the candidate if it materialises.
  if (keep_footprint) return beta <= 0.5 ? 0.0 : normal_quantile(beta);
  return beta <= 0.0 ? -1e3 : normal_quantile(beta);
}

LinearizedGaussianTerms linearized_gaussian_terms(const Eigen::Matrix2d& a0, const Eigen::Vector2d& d,
                                                  const Eigen::Matrix2d& cov, double beta, bool keep_footprint) {
  LinearizedGaussianTerms t;
  t.g = d.dot(a0 * d) - 1.0;
  const Eigen::Vector2d grad = 2.0 * a0 * d;
  t.spread = std::sqrt(std::max(0.0, grad.dot(cov * grad)));
  t.margin = linearized_quantile(beta, keep_footprint) * t.spread;
  return t;
}

}  // namespace bftsmpc::planner
