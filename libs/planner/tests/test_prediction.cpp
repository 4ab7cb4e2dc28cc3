#include <gtest/gtest.h>

#include "bftsmpc/planner/prediction.hpp"
#include "bftsmpc/planner/size_law.hpp"

using namespace bftsmpc::planner;

TEST(Covariance, ReproducesMathMdVehicleNumbers) {
  const NoiseModel noise = default_noise_model(TpType::vehicle);
  const auto s = propagate_covariance(noise.sigma_0, noise, default_feedback_gain(), 0.2, 8);
  ASSERT_EQ(s.size(), 8u);
  const int ks[] = {1, 2, 4, 8};
  const double xx[] = {0.25911, 0.28355, 0.36426, 0.59184};
  const double yy[] = {0.02821, 0.02843, 0.02778, 0.02255};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s[ks[i] - 1](0, 0), xx[i], 5e-6) << "k=" << ks[i];
    EXPECT_NEAR(s[ks[i] - 1](2, 2), yy[i], 5e-6) << "k=" << ks[i];
  }
}

TEST(Covariance, NoiseDefaultsPerType) {
  EXPECT_DOUBLE_EQ(default_noise_model(TpType::vehicle).sigma_w(0, 0), 0.44);
  EXPECT_DOUBLE_EQ(default_noise_model(TpType::cyclist).sigma_w(0, 0), 0.2);
  EXPECT_DOUBLE_EQ(default_noise_model(TpType::cyclist).sigma_w(1, 1), 0.09);
  EXPECT_DOUBLE_EQ(default_noise_model(TpType::pedestrian).sigma_w(0, 0), 0.05);
  EXPECT_DOUBLE_EQ(default_noise_model(TpType::pedestrian).sigma_w(1, 1), 0.05);
  // Less input noise -> smaller longitudinal spread at k = 8.
  auto spread = [](TpType t) {
    NoiseModel n = default_noise_model(t);
    return propagate_covariance(n.sigma_0, n, default_feedback_gain(), 0.2, 8).back()(0, 0);
  };
  EXPECT_GT(spread(TpType::vehicle), spread(TpType::cyclist));
  EXPECT_GT(spread(TpType::cyclist), spread(TpType::pedestrian));
}

TEST(Prediction, LaneCandidateConvergesToTargetLaneAndSpeed) {
  // TP at 25 m/s in the lane y = 1.75, candidate: change to y = 5.25 at 25 m/s.
  const auto p = predict_lane_candidate(Eigen::Vector4d(10.0, 25.0, 1.75, 0.0), TpType::vehicle, 5.25, 25.0, 0.2, 40);
  ASSERT_EQ(p.positions_m.size(), 40u);
  ASSERT_EQ(p.position_covariance_m2.size(), 40u);
  EXPECT_NEAR(p.positions_m[0](0), 10.0 + 25.0 * 0.2, 1e-9);
  EXPECT_GT(p.positions_m[3](1), 1.75);           // moving towards the target lane
  EXPECT_NEAR(p.positions_m.back()(1), 5.25, 0.05);  // arrived after 8 s
  EXPECT_NEAR(p.positions_m.back()(0), 10.0 + 25.0 * 8.0, 1e-6);
  // Covariance entries are those of the propagation.
  const NoiseModel noise = default_noise_model(TpType::vehicle);
  const auto s = propagate_covariance(noise.sigma_0, noise, default_feedback_gain(), 0.2, 40);
  EXPECT_DOUBLE_EQ(p.position_covariance_m2[7](0, 0), s[7](0, 0));
  EXPECT_DOUBLE_EQ(p.position_covariance_m2[7](1, 1), s[7](2, 2));
  EXPECT_DOUBLE_EQ(p.position_covariance_m2[7](0, 1), s[7](0, 2));
}

TEST(Prediction, ReferenceWithFeedForwardAccelerationIsTrackedExactly) {
  // Reference accelerating at 1 m/s^2 from the TP's own state: zero tracking error, so the mean
  // equals the reference motion.
  const int n = 10;
  const double t = 0.2;
  std::vector<Eigen::Vector4d> ref;
  std::vector<Eigen::Vector2d> acc(n, Eigen::Vector2d(1.0, 0.0));
  for (int k = 0; k < n; ++k) {
    const double tk = k * t;
    ref.emplace_back(5.0 * tk + 0.5 * tk * tk, 5.0 + tk, 0.0, 0.0);
  }
  const NoiseModel noise = default_noise_model(TpType::cyclist);
  const auto p = predict_along_reference(Eigen::Vector4d(0, 5, 0, 0), ref, acc, noise, default_feedback_gain(), t, n);
  for (int k = 1; k <= n; ++k) {
    const double tk = k * t;
    EXPECT_NEAR(p.positions_m[k - 1](0), 5.0 * tk + 0.5 * tk * tk, 1e-9);
  }
}

TEST(SizeLaw, KappaVectors) {
  EXPECT_NEAR(kappa(0.5), 1.386294, 1e-6);
  EXPECT_NEAR(kappa(0.85), 3.79424, 1e-5);
  EXPECT_NEAR(kappa(0.9), 4.60517, 1e-5);
  EXPECT_NEAR(kappa(0.99), 9.21034, 1e-5);
  EXPECT_DOUBLE_EQ(kappa(0.0), 0.0);
}

TEST(SizeLaw, NormalQuantile) {
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(normal_quantile(0.85), 1.0364333894937898, 1e-10);
  EXPECT_NEAR(normal_quantile(0.99), 2.3263478740408408, 1e-10);
  EXPECT_NEAR(normal_quantile(0.01), -2.3263478740408408, 1e-10);
  EXPECT_NEAR(normal_quantile(1e-6), -4.753424308822899, 1e-8);
}

TEST(SizeLaw, LinearizedGaussianTestVector) {
  const Eigen::Matrix2d a0 = Eigen::Vector2d(1.0 / 25.0, 1.0 / 4.0).asDiagonal();
  const Eigen::Matrix2d cov = Eigen::Vector2d(0.59184, 0.02255).asDiagonal();
  const auto t85 = linearized_gaussian_terms(a0, Eigen::Vector2d(8.0, 1.0), cov, 0.85, false);
  EXPECT_NEAR(t85.g, 1.81, 1e-12);
  EXPECT_NEAR(t85.spread, 0.498051, 1e-6);
  EXPECT_NEAR(t85.margin, 0.516197, 1e-6);
  const auto t99 = linearized_gaussian_terms(a0, Eigen::Vector2d(8.0, 1.0), cov, 0.99, false);
  EXPECT_NEAR(t99.margin, 1.158641, 1e-6);
  // beta < 0.5 loosens: negative margin.
  EXPECT_LT(linearized_gaussian_terms(a0, Eigen::Vector2d(8.0, 1.0), cov, 0.2, false).margin, 0.0);
  // ... unless the margin is floored at the footprint (PlannerConfig::linearized_keep_footprint).
  EXPECT_EQ(linearized_gaussian_terms(a0, Eigen::Vector2d(8.0, 1.0), cov, 0.2, true).margin, 0.0);
  EXPECT_NEAR(linearized_gaussian_terms(a0, Eigen::Vector2d(8.0, 1.0), cov, 0.85, true).margin, 0.516197, 1e-6);
}

TEST(SizeLaw, LinearizedQuantileFlooredAtTheFootprint) {
  EXPECT_NEAR(linearized_quantile(0.2, false), -0.8416212335729143, 1e-10);
  EXPECT_EQ(linearized_quantile(0.2, true), 0.0);
  EXPECT_EQ(linearized_quantile(0.0, true), 0.0);
  EXPECT_EQ(linearized_quantile(0.0, false), -1e3);
  EXPECT_EQ(linearized_quantile(0.5, true), 0.0);
  EXPECT_NEAR(linearized_quantile(0.85, true), 1.0364333894937898, 1e-10);
  EXPECT_NEAR(linearized_quantile(0.85, false), 1.0364333894937898, 1e-10);
}

TEST(SizeLaw, ConfidenceRegionAndFootprint) {
  const Eigen::Vector2d fp = footprint_semi_axes(5.0, 2.0, 5.0, 2.0, std::sqrt(2.0));
  EXPECT_NEAR(fp(0), 5.0 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(fp(1), 2.0 * std::sqrt(2.0), 1e-12);
  // The enclosing factor puts the rectangle's corner (5, 2) on/inside the ellipse.
  EXPECT_LE(std::pow(5.0 / fp(0), 2) + std::pow(2.0 / fp(1), 2), 1.0 + 1e-12);
  const Eigen::Matrix2d cov = Eigen::Vector2d(0.59184, 0.02255).asDiagonal();
  const Eigen::Vector2d ab = confidence_region_semi_axes(fp, 0.9, cov);
  EXPECT_NEAR(ab(0), fp(0) + std::sqrt(4.605170186 * 0.59184), 1e-8);
  EXPECT_NEAR(ab(1), fp(1) + std::sqrt(4.605170186 * 0.02255), 1e-8);
  // beta = 0 leaves the bare footprint.
  EXPECT_NEAR((confidence_region_semi_axes(fp, 0.0, cov) - fp).norm(), 0.0, 1e-15);
}
