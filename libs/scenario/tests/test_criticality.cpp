// Criticality measures, risk audit and campaign statistics on hand-computed cases (the hand
// computation is written beside each expectation).

#include <gtest/gtest.h>

#include <cmath>

#include "bftsmpc/scenario/campaign_stats.hpp"
#include "bftsmpc/scenario/criticality.hpp"
#include "bftsmpc/scenario/risk_audit.hpp"

using namespace bftsmpc;
using namespace bftsmpc::scenario;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

MovingRect car(double x, double y, double heading, double len, double wid, double vx, double vy) {
  return {{{x, y}, heading, len, wid}, {vx, vy}};
}

}  // namespace

TEST(Criticality, TtcAndDracOfCarFollowing) {
  // EV 4 m x 2 m at x = 0 at 20 m/s, TP 4 m x 2 m at x = 30 at 10 m/s, same lane. Gap between the
  // footprints 30 − 2 − 2 = 26 m, closing at 10 m/s: TTC = 2.6 s. DRAC = |Δv| / (2 TTC)
  // = 10 / 5.2 = 1.923 m/s² = Δv² / (2 gap) = 100 / 52.
  const auto ev = car(0, 0, 0, 4, 2, 20, 0), tp = car(30, 0, 0, 4, 2, 10, 0);
  EXPECT_NEAR(time_to_collision_s(ev, tp), 2.6, 1e-12);
  EXPECT_NEAR(required_deceleration_mps2(ev, tp), 100.0 / 52.0, 1e-12);
  // Symmetric in the two participants.
  EXPECT_NEAR(time_to_collision_s(tp, ev), 2.6, 1e-12);
}

TEST(Criticality, TtcOfACrossingAndOfANearMiss) {
  // EV 4 x 2 at the origin, 10 m/s along x: occupies x in [−2 + 10t, 2 + 10t], y in [−1, 1].
  // Cyclist 2 m long (along y, heading 90°), 1 m wide, at (20, −10), 5 m/s along y: occupies
  // x in [19.5, 20.5], y in [−11 + 5t, −9 + 5t]. Overlap in x for t in [1.75, 2.25], in y for
  // t in [1.6, 2.4]: first contact at 1.75 s.
  const auto ev = car(0, 0, 0, 4, 2, 10, 0);
  EXPECT_NEAR(time_to_collision_s(ev, car(20, -10, M_PI / 2, 2, 1, 0, 5)), 1.75, 1e-9);
  // From (20, −20): y overlaps for t in [3.6, 4.4], after the EV has passed (x until 2.25): none.
  EXPECT_EQ(time_to_collision_s(ev, car(20, -20, M_PI / 2, 2, 1, 0, 5)), kInf);
  EXPECT_EQ(required_deceleration_mps2(ev, car(20, -20, M_PI / 2, 2, 1, 0, 5)), 0.0);
  // Side by side in the next lane at the same speed: never; overlapping now: 0, DRAC infinite.
  EXPECT_EQ(time_to_collision_s(ev, car(0, 3.5, 0, 4, 2, 10, 0)), kInf);
  EXPECT_EQ(time_to_collision_s(ev, car(1, 0.5, 0, 4, 2, 0, 0)), 0.0);
  EXPECT_EQ(required_deceleration_mps2(ev, car(1, 0.5, 0, 4, 2, 0, 0)), kInf);
}

TEST(Criticality, PostEncroachmentTimeAtACrossingNotWhenFollowing) {
  // Sampled every 0.5 s. EV 4 x 2 at x = −20 + 10t on y = 0; pedestrian-sized TP 2 x 1 heading
  // 90° at x = 0, y = −12 + 4t. The EV covers the crossing (|x| <= 2.5) only at t = 2.0; the TP
  // covers it (|y| <= 2) at t = 2.5, 3.0, 3.5. PET = min |2.0 − t_j| = 0.5 s.
  std::vector<TimedRect> ev, tp, follower;
  for (int i = 0; i <= 12; ++i) {
    const double t = 0.5 * i;
    ev.push_back({t, {{-20 + 10 * t, 0}, 0.0, 4, 2}});
    tp.push_back({t, {{0, -12 + 4 * t}, M_PI / 2, 2, 1}});
    follower.push_back({t, {{-35 + 10 * t, 0}, 0.0, 4, 2}});  // 1.5 s behind the EV on its path
  }
  EXPECT_NEAR(post_encroachment_time_s(ev, tp), 0.5, 1e-12);
  // Following the same path is no crossing: no PET although the footprints overlap 1.5 s apart.
  EXPECT_EQ(post_encroachment_time_s(ev, follower), kInf);
  // The same instant is a collision: PET 0 whatever the headings.
  std::vector<TimedRect> hit = {{2.0, {{0.5, 0.0}, 0.0, 4, 2}}};
  EXPECT_EQ(post_encroachment_time_s(ev, hit), 0.0);
}

TEST(Criticality, EgoFootprintFollowsTheVelocityAndIsLevelWhenStanding) {
  EgoSpec spec;
  spec.length_m = 5;
  spec.width_m = 2;
  EXPECT_NEAR(ego_footprint(spec, {0, 10, 0, 10}).heading_rad, M_PI / 4, 1e-12);
  EXPECT_EQ(ego_footprint(spec, {0, 0.05, 0, 0.05}).heading_rad, 0.0);
}

TEST(RiskAudit, HandMadeCaseCountsInsideAndOutsideByBetaBin) {
  // One TP, two candidates predicted at (10, 0) then (20, 0), covariance diag(1, 1) at both steps.
  // Candidate 0 has β = 0.5: κ = −2 ln 0.5 = 1.3863, radius √κ = 1.1774 m. Candidate 1 has
  // β = 0.9: κ = 4.6052, radius 2.1460 m. Candidate 2 is inactive (not audited).
  // The TP truly is at (11, 0) at time index 1 (distance 1.0: inside both) and at (21.5, 0) at
  // time index 2 (distance 1.5: outside the β = 0.5 region, inside the β = 0.9 one).
  // Step 1 predicts (21.5, 0) for time index 2 (distance 0: inside both) and (30, 0) for index 3,
  // which the run never reaches (not audited). Expected: bin [0.5, 0.6): 3 constraints, 1 outside,
  // Σ(1 − β) = 1.5; bin [0.9, 1.0): 3 constraints, 0 outside, Σ(1 − β) = 0.3, Σ scale = 2.1.
  planner::CandidatePrediction p;
  p.positions_m = {{10, 0}, {20, 0}};
  p.position_covariance_m2 = {Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity()};
  std::vector<std::vector<planner::CandidatePrediction>> pred = {{p, p, p}};
  std::vector<std::vector<belief::CandidateRisk>> risk = {{{0.5, 1.0, true}, {0.9, 0.7, true}, {0.3, 1.0, false}}};
  RiskAuditAccumulator a(0.99);
  a.add_truth(0, {{0, 0}});
  a.add_step(0, pred, risk);
  a.add_truth(1, {{11, 0}});
  planner::CandidatePrediction q;  // step 1: predicted (21.5, 0) for time index 2, then index 3
  q.positions_m = {{21.5, 0}, {30, 0}};
  q.position_covariance_m2 = p.position_covariance_m2;
  a.add_step(1, {{q, q, q}}, risk);
  a.add_truth(2, {{21.5, 0}});
  const RiskAudit r = a.result();
  EXPECT_EQ(r[5].constraints, 3);  // 2 from step 0, 1 from step 1 (exactly at its centre: inside)
  EXPECT_EQ(r[5].outside, 1);
  EXPECT_NEAR(r[5].sum_allotted_outside, 1.5, 1e-12);
  EXPECT_EQ(r[9].constraints, 3);
  EXPECT_EQ(r[9].outside, 0);
  EXPECT_NEAR(r[9].sum_allotted_outside, 0.3, 1e-12);
  EXPECT_NEAR(r[9].sum_scale, 2.1, 1e-12);
  long total = 0;
  for (const auto& b : r) total += b.constraints;
  EXPECT_EQ(total, 6);
  EXPECT_DOUBLE_EQ(r[5].beta_lo, 0.5);
  // A step whose decision carries no risk for the TP (over DDS, no fresh assessment) adds nothing.
  RiskAuditAccumulator b(0.99);
  b.add_truth(0, {{0, 0}});
  b.add_step(0, pred, {{}});
  b.add_truth(1, {{11, 0}});
  long none = 0;
  for (const auto& x : b.result()) none += x.constraints;
  EXPECT_EQ(none, 0);
  EXPECT_DOUBLE_EQ(r[5].beta_hi, 0.6);
  // The region itself: 1.17 m from the centre is inside at β = 0.5, 1.18 m is not.
  EXPECT_TRUE(inside_beta_region({1.17, 0}, {0, 0}, 1, 1, 0.5));
  EXPECT_FALSE(inside_beta_region({1.18, 0}, {0, 0}, 1, 1, 0.5));
  EXPECT_FALSE(inside_beta_region({0.01, 0}, {0, 0}, 1, 1, 0.0));  // β = 0: a point
}

TEST(CampaignStats, WilsonIntervalKnownAnswers) {
  // k = 8, n = 10, z = 1.96: centre (8 + 1.9208)/13.8415 = 0.71674, half-width
  // 1.96 √(1.6 + 0.9604)/13.8415 = 0.22659: [0.4902, 0.9433].
  Interval w = wilson_ci95(8, 10);
  EXPECT_NEAR(w.lo, 0.4902, 1e-4);
  EXPECT_NEAR(w.hi, 0.9433, 1e-4);
  // k = 0, n = 10: [0, z²/(n + z²)] = [0, 3.8415/13.8415] = [0, 0.2775].
  w = wilson_ci95(0, 10);
  EXPECT_NEAR(w.lo, 0.0, 1e-12);
  EXPECT_NEAR(w.hi, 0.2775, 1e-4);
  w = wilson_ci95(0, 0);
  EXPECT_EQ(w.lo, 0.0);
  EXPECT_EQ(w.hi, 1.0);
}

TEST(CampaignStats, BootstrapIsReproducibleAndContainsTheMean) {
  std::vector<double> xs;
  std::uint64_t s = 12345;
  for (int i = 0; i < 50; ++i) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    xs.push_back(static_cast<double>(s >> 40) / 1e5);
  }
  const Interval a = bootstrap_mean_ci95(xs), b = bootstrap_mean_ci95(xs);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, mean(xs));
  EXPECT_GT(a.hi, mean(xs));
  // Width close to the normal approximation 2 · 1.96 · sd/√n (within 20 %).
  double v = 0;
  for (double x : xs) v += (x - mean(xs)) * (x - mean(xs));
  const double sd = std::sqrt(v / (xs.size() - 1));
  EXPECT_NEAR(a.hi - a.lo, 2 * 1.96 * sd / std::sqrt(50.0), 0.2 * 2 * 1.96 * sd / std::sqrt(50.0));
  const Interval c = bootstrap_mean_ci95({3.0, 3.0, 3.0});
  EXPECT_EQ(c.lo, 3.0);
  EXPECT_EQ(c.hi, 3.0);
  EXPECT_DOUBLE_EQ(median({1, 5, 2, 4}), 3.0);
  EXPECT_DOUBLE_EQ(quantile_of({1, 2, 3, 4, 5}, 0.25), 2.0);
}
