// The fail-safe choice's ranking of safe plans and its sideways-slide check (src/failsafe.hpp;
// docs/planner.md, "Degraded steps"), on hand-made judgements and state sequences.
#include <gtest/gtest.h>

#include <vector>

#include "failsafe.hpp"

using namespace bftsmpc::planner::internal;

namespace {

constexpr double kT = 0.2, kAyMax = 3.0;

// States xi_0..xi_n with the given (v_x, v_y) per step; positions do not matter to the check.
std::vector<Eigen::Vector4d> states(const std::vector<std::pair<double, double>>& v) {
  std::vector<Eigen::Vector4d> xi;
  for (const auto& [vx, vy] : v) xi.emplace_back(0.0, vx, 0.0, vy);
  return xi;
}

FailSafeJudgement safe_plan(double soft_cost, double ellipse_violation, bool slides) {
  FailSafeJudgement j;
  j.soft_cost = soft_cost;
  j.ellipse_violation = ellipse_violation;
  j.slides = slides;
  return j;  // own.contact = false: safe by its own trajectory
}

}  // namespace

TEST(FailSafeSlide, SidewaysAtStandstillSlides) {
  // v_x = 0, |v_y| rising to 1 m/s: above the 0.2 m/s standstill allowance.
  EXPECT_TRUE(slides_sideways(LateralCoupling{}, states({{0, 0}, {0, 0.4}, {0, 0.8}, {0, 1.0}}), kAyMax, kT));
}

TEST(FailSafeSlide, LateralSpeedWithinHeadingLimitDoesNotSlide) {
  // v_x = 10 m/s allows |v_y| up to 10.2 m/s.
  EXPECT_FALSE(slides_sideways(LateralCoupling{}, states({{10, 0}, {10, 1}, {10, 2}, {10, 2}}), kAyMax, kT));
}

TEST(FailSafeSlide, SheddingAnExcessDoesNotSlideKeepingItDoes) {
  // Stopped with v_y = 1.5 m/s: the allowance falls by a_y,max/2 * T = 0.3 m/s per step.
  // Damped by a factor 0.6 per step (braking's lateral damping) it stays within; kept it does not.
  EXPECT_FALSE(slides_sideways(LateralCoupling{}, states({{0, 1.5}, {0, 0.9}, {0, 0.54}, {0, 0.32}}), kAyMax, kT));
  EXPECT_TRUE(slides_sideways(LateralCoupling{}, states({{0, 1.5}, {0, 1.5}, {0, 1.5}}), kAyMax, kT));
}

TEST(FailSafeChoice, SafePlansRankedBySlideThenEllipseThenCost) {
  const std::vector<FailSafeJudgement> plans = {
      safe_plan(/*soft_cost=*/1.0, /*ellipse_violation=*/0.3, /*slides=*/false),
      safe_plan(5.0, 0.1, false),  // deeper cost, shallower in the ellipse: wins
      safe_plan(0.0, 0.0, true),   // cheapest and outside the ellipse, but slides sideways
  };
  const FailSafeChoice c = choose_fail_safe(plans, 0.5, 0.05);
  EXPECT_EQ(c.index, 1u);
  EXPECT_EQ(c.basis, FailSafeBasis::own_trajectory);
}

TEST(FailSafeChoice, EqualEllipseViolationFallsBackToSoftCost) {
  const std::vector<FailSafeJudgement> plans = {safe_plan(3.0, 0.2, false), safe_plan(2.0, 0.2, false),
                                                safe_plan(4.0, 0.2, false)};
  EXPECT_EQ(choose_fail_safe(plans, 0.5, 0.05).index, 1u);
}

TEST(FailSafeChoice, UnsafePlanLosesToASafeOneWhateverItsEllipse) {
  FailSafeJudgement unsafe = safe_plan(0.0, 0.0, false);
  unsafe.own.contact = true;  // no continuations: not safe
  const std::vector<FailSafeJudgement> plans = {unsafe, safe_plan(9.0, 0.5, true)};
  const FailSafeChoice c = choose_fail_safe(plans, 0.5, 0.05);
  EXPECT_EQ(c.index, 1u);
  EXPECT_NE(c.basis, FailSafeBasis::least_severe);
}
