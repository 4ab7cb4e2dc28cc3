// World stepper: EV dynamics, J_sim hand-computed on a short run, collision / safety metrics,
// determinism, behaviour switching, scripted profiles, candidate anchoring and covariances.

#include <gtest/gtest.h>

#include <cmath>

#include "bftsmpc/scenario/world.hpp"

using namespace bftsmpc::scenario;

namespace {

Scenario minimal() {
  auto r = load_scenario(std::string(BFTSMPC_SCENARIO_TEST_DATA) + "/minimal.yaml");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.value();
}

CostWeights weights_of(const Scenario& sc) {
  CostWeights w;  // the paper's Q, R, S
  w.v_ref_mps = sc.ego.v_ref_mps;
  w.y_lane_m = sc.road.lanes[sc.ego.reference_lane].centre_y_m;
  return w;
}

}  // namespace

TEST(ScenarioEgoDynamics, DoubleIntegratorExact) {
  EgoState n = ego_dynamics({0.0, 10.0, 1.0, 0.0}, {1.0, -2.0}, 0.2);
  EXPECT_NEAR(n.x_m, 2.02, 1e-12);
  EXPECT_NEAR(n.vx_mps, 10.2, 1e-12);
  EXPECT_NEAR(n.y_m, 0.96, 1e-12);
  EXPECT_NEAR(n.vy_mps, -0.4, 1e-12);
}

TEST(ScenarioMetrics, JSimHandComputedOnThreeSteps) {
  Scenario sc = minimal();
  World w(sc, 7, weights_of(sc));
  // ξ0 = (0, 20, 1.75, 0), v_ref 25, y_lane 1.75, Q = diag(0,1,1,1), R = diag(.1,.1), S = diag(.1,10), u_{-1} = 0.
  // k=0, u=(1,0):   ξ1 = (4.02, 20.2, 1.75, 0):  c = 4.8² + 0.1·1 + 0.1·1                       = 23.24
  // k=1, u=(1,.5):  ξ2 = (8.08, 20.4, 1.76, .1): c = 4.6² + .01² + .1² + .1·1.25 + 10·.25      = 23.7951
  // k=2, u=(0,0):   ξ3 = (., 20.4, 1.78, .1):    c = 4.6² + .03² + .1² + .1·1 + 10·.25           = 23.7709
  StepMetrics m0 = w.step({1.0, 0.0});
  EXPECT_NEAR(m0.stage_cost, 23.24, 1e-9);
  StepMetrics m1 = w.step({1.0, 0.5});
  EXPECT_NEAR(m1.stage_cost, 23.7951, 1e-9);
  EXPECT_NEAR(w.ego().y_m, 1.76, 1e-12);
  StepMetrics m2 = w.step({0.0, 0.0});
  EXPECT_NEAR(m2.stage_cost, 23.7709, 1e-9);
  EXPECT_NEAR(m2.cumulative_cost, 70.806, 1e-9);
  MetricsSummary s = w.metrics().summary();
  EXPECT_EQ(s.steps, 3);
  EXPECT_NEAR(s.j_sim, 70.806, 1e-9);
  EXPECT_NEAR(s.mean_speed_mps, (20.2 + 20.4 + 20.4) / 3.0, 1e-12);
  EXPECT_NEAR(s.progress_m, w.ego().x_m, 1e-12);
  EXPECT_NEAR(s.min_speed_mps, 20.2, 1e-12);
}

TEST(ScenarioMetrics, StageCostFormula) {
  CostWeights w;
  w.v_ref_mps = 30.0;
  w.y_lane_m = 1.75;
  // Δξ = (·, -2, 1, 0.5): 4 + 1 + 0.25; R: 0.1·(4 + 1); S: 0.1·(2-1)² + 10·(1-0)²
  EXPECT_NEAR(stage_cost(w, {0.0, 28.0, 2.75, 0.5}, {2.0, 1.0}, {1.0, 0.0}), 5.25 + 0.5 + 0.1 + 10.0, 1e-12);
}

TEST(ScenarioMetrics, SafetyValue) {
  EXPECT_NEAR(safety_value({0, 0}, {7.0, 0}, 7.0, 2.0), 1.0, 1e-12);
  EXPECT_NEAR(safety_value({0, 0}, {3.5, 1.0}, 7.0, 2.0), 0.5, 1e-12);
}

TEST(ScenarioMetrics, CollisionAndSafetyViolationCounted) {
  Scenario sc = minimal();
  sc.tps[0].initial_position = {4.5, 2.5};  // overlapping the EV after one step at equal speed
  World w(sc, 7, weights_of(sc));
  StepMetrics m = w.step({0.0, 0.0});  // EV to x=4, TP to x=8.5 (both 20 m/s)
  ASSERT_EQ(m.tps.size(), 1u);
  EXPECT_TRUE(m.collision);
  EXPECT_TRUE(m.tps[0].collision);
  EXPECT_DOUBLE_EQ(m.tps[0].distance_m, 0.0);
  EXPECT_TRUE(m.safety_violation);
  EXPECT_LT(m.min_safety_value, 1.0);
  auto s = w.metrics().summary();
  EXPECT_EQ(s.collisions, 1);
  EXPECT_EQ(s.safety_violations, 1);
  EXPECT_EQ(s.tp_collisions.at(0), 1);
  EXPECT_FALSE(m.ev_standing);  // EV at 20 m/s
  EXPECT_EQ(s.collisions_ev_moving, 1);
  EXPECT_EQ(s.collisions_ev_standing, 0);
}

// A standing EV struck from behind by a TP that never reacts: the collision is EV-standing.
TEST(ScenarioMetrics, CollisionWithTheEvStoppedCountsAsEvStanding) {
  Scenario sc = minimal();
  sc.ego.initial = {0.0, 0.0, 1.75, 0.0};   // standing at x = 0
  sc.tps[0].initial_position = {-8.0, 1.75};  // 20 m/s from behind: at x = -4 after one step
  World w(sc, 7, weights_of(sc));
  StepMetrics m0 = w.step({0.0, 0.0});  // EV stays at x = 0: |dx| = 4 < 5, overlap
  ASSERT_TRUE(m0.collision);
  EXPECT_TRUE(m0.ev_standing);
  StepMetrics m1 = w.step({1.0, 0.0});  // EV at v_x = 0.2 m/s, TP overlapping it still
  ASSERT_TRUE(m1.collision);
  EXPECT_FALSE(m1.ev_standing);
  auto s = w.metrics().summary();
  EXPECT_EQ(s.collisions, 2);
  EXPECT_EQ(s.collisions_ev_standing, 1);
  EXPECT_EQ(s.collisions_ev_moving, 1);
}

TEST(ScenarioMetrics, EvStandingBelowOneTenthMetrePerSecondLongitudinally) {
  EXPECT_TRUE(ev_standing({0.0, 0.0, 1.75, 0.0}));
  EXPECT_TRUE(ev_standing({0.0, 0.099, 1.75, 0.0}));
  EXPECT_TRUE(ev_standing({0.0, -0.05, 1.75, 0.0}));
  EXPECT_TRUE(ev_standing({0.0, 0.0, 1.75, -2.0}));  // stopped, sliding sideways: standing (see metrics.hpp)
  EXPECT_FALSE(ev_standing({0.0, 0.1, 1.75, 0.0}));
  EXPECT_FALSE(ev_standing({0.0, 1.0, 1.75, 0.0}));
}

TEST(ScenarioMetrics, FarTpNoCollisionDistanceBetweenFootprints) {
  Scenario sc = minimal();
  World w(sc, 7, weights_of(sc));
  StepMetrics m = w.step({0.0, 0.0});  // EV x=4, TP x=64, same lane: bumper gap 60 − 5 = 55
  EXPECT_FALSE(m.collision);
  EXPECT_FALSE(m.safety_violation);
  EXPECT_NEAR(m.tps[0].distance_m, 55.0, 1e-9);
  const double a0 = 1.41421356 * (5.0 + 5.0) / 2.0;  // f (l_EV + l_TP) / 2
  EXPECT_NEAR(m.tps[0].safety_value, (60.0 / a0) * (60.0 / a0), 1e-6);
}

TEST(ScenarioWorld, DeterministicForASeedAndSeedMatters) {
  Scenario sc = minimal();
  sc.observation = {0.2, 0.2};
  sc.tps[0].noise_along_mps2 = 0.3;
  sc.tps[0].noise_across_mps2 = 0.1;
  sc.evidence[0].mass_noise_std = 0.05;
  auto run = [&](std::uint64_t seed) {
    World w(sc, seed, weights_of(sc));
    std::vector<double> trace;
    while (!w.done()) {
      Observation o = w.observe();
      trace.push_back(o.tps[0].position_m.x);
      trace.push_back(o.tps[0].position_m.y);
      trace.push_back(o.evidence[0].masses[0]);
      w.step({0.1, 0.0});
      trace.push_back(w.tps()[0].position_m.y);
    }
    return trace;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(ScenarioWorld, TpMotionDoesNotDependOnEgoCommands) {
  Scenario sc = minimal();
  sc.tps[0].noise_along_mps2 = 0.3;
  sc.tps[0].noise_across_mps2 = 0.1;
  World a(sc, 5, weights_of(sc)), b(sc, 5, weights_of(sc));
  for (int k = 0; k < 10; ++k) {
    a.observe();
    b.observe();
    a.step({1.0, 0.5});
    b.step({-3.0, -0.5});
    EXPECT_EQ(a.tps()[0].position_m.x, b.tps()[0].position_m.x);
    EXPECT_EQ(a.tps()[0].position_m.y, b.tps()[0].position_m.y);
  }
}

TEST(ScenarioWorld, BehaviourSwitchStartsTheLaneChange) {
  Scenario sc = minimal();
  sc.simulation.steps = 20;
  sc.tps[0].behaviour.push_back({1.0, 1});  // keep, then change from t = 1 s
  World w(sc, 1, weights_of(sc));
  for (int k = 0; k < 5; ++k) w.step({0, 0});  // t = 1.0
  EXPECT_NEAR(w.tps()[0].position_m.y, 1.75, 1e-9);
  EXPECT_EQ(w.tps()[0].followed_candidate, 1u);
  for (int k = 0; k < 10; ++k) w.step({0, 0});  // t = 3.0: 2 s into the change
  double y = w.tps()[0].position_m.y;
  EXPECT_GT(y, 1.75 + 1.5);  // the tracking model covers > 1.5 m of the 3.5 m in 2 s
  EXPECT_LT(y, 5.25);
  EXPECT_GT(w.tps()[0].velocity_mps.y, 0.0);
  EXPECT_NEAR(w.tps()[0].velocity_mps.x, 20.0, 1e-9);
}

TEST(ScenarioWorld, ScriptedProfileInterpolatedAndHeld) {
  Scenario sc = minimal();
  World w(sc, 1, weights_of(sc));
  std::vector<std::array<double, 3>> seen;
  while (!w.done()) {
    Observation o = w.observe();
    ASSERT_EQ(o.evidence.size(), 1u);
    seen.push_back({o.evidence[0].masses[0], o.evidence[0].masses[1], o.evidence[0].uncertainty});
    w.step({0, 0});
  }
  EXPECT_NEAR(seen[0][0], 0.4, 1e-12);
  EXPECT_NEAR(seen[0][2], 0.5, 1e-12);
  EXPECT_NEAR(seen[2][0], 0.56, 1e-12);  // t = 0.4: 40 % of the way to (0.8, 0.1, 0.1)
  EXPECT_NEAR(seen[2][1], 0.1, 1e-12);
  EXPECT_NEAR(seen[2][2], 0.34, 1e-12);
  EXPECT_NEAR(seen[7][0], 0.8, 1e-12);  // t = 1.4: held after the last keyframe
  EXPECT_NEAR(seen[7][2], 0.1, 1e-12);
}

TEST(ScenarioWorld, NoisyProfileStaysAnOpinion) {
  Scenario sc = minimal();
  sc.evidence[0].mass_noise_std = 0.3;
  sc.simulation.steps = 200;
  World w(sc, 9, weights_of(sc));
  while (!w.done()) {
    Observation o = w.observe();
    double sum = o.evidence[0].uncertainty;
    for (double m : o.evidence[0].masses) {
      EXPECT_GE(m, 0.0);
      sum += m;
    }
    EXPECT_GE(o.evidence[0].uncertainty, 0.0);
    EXPECT_NEAR(sum, 1.0, 1e-12);
    w.step({0, 0});
  }
}

TEST(ScenarioAnchoring, KeepLaneOnLaneCentreChangeFromMeasuredState) {
  Scenario sc = minimal();
  const TpSpec& tp = sc.tps[0];
  std::vector<Path> paths;
  for (const auto& c : tp.candidates) paths.emplace_back(c.path);
  // A TP already 1 m into a lane change, moving left at 0.5 m/s.
  auto pred = predict_candidates(tp, paths, sc.tp_model, {50.0, 2.75}, {20.0, 0.5}, 0.2, 8);
  ASSERT_EQ(pred.size(), 2u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(pred[0].positions_m[k](1), 1.75, 1e-12) << k;  // keep: on the lane centre
    // moving at the measured speed 20.006 m/s, tracking the candidate speed 20 m/s
    EXPECT_NEAR(pred[0].positions_m[k](0), 50.0 + 20.0 * 0.2 * (k + 1), 0.01);
  }
  EXPECT_GT(pred[1].positions_m[0](1), 2.75);  // change: from the measured offset, moving on
  for (int k = 1; k < 8; ++k) EXPECT_GT(pred[1].positions_m[k](1), pred[1].positions_m[k - 1](1));
  EXPECT_LT(pred[1].positions_m[7](1), 5.25);
  // Along a straight path the world covariance is the planner's propagation (docs/maths.md §5 numbers).
  EXPECT_NEAR(pred[0].position_covariance_m2[7](0, 0), 0.59184, 1e-4);
  EXPECT_NEAR(pred[0].position_covariance_m2[7](1, 1), 0.02255, 1e-4);
  EXPECT_NEAR(pred[0].position_covariance_m2[0](0, 0), 0.25911, 1e-4);
}

TEST(ScenarioAnchoring, ProgressAnchorPutsUntakenBranchWhereTheTpWouldBe) {
  TpSpec tp;
  tp.type = TpType::cyclist;
  tp.candidates = {{"straight", Anchor::progress, 4.0, {{0, -20}, {0, 20}}},
                   {"right", Anchor::progress, 4.0, {{0, -20}, {0, 0}, {20, 0}}}};
  std::vector<Path> paths{Path(tp.candidates[0].path), Path(tp.candidates[1].path)};
  TpModelSpec model;
  // After the turn: 30 m along the right-turn path, moving east at 4 m/s.
  auto pred = predict_candidates(tp, paths, model, {10.0, 0.0}, {4.0, 0.0}, 0.2, 8);
  EXPECT_NEAR(pred[1].positions_m[0](0), 10.8, 1e-9);
  EXPECT_NEAR(pred[1].positions_m[0](1), 0.0, 1e-9);
  EXPECT_NEAR(pred[0].positions_m[0](0), 0.0, 1e-9);  // straight: 30.8 m along it
  EXPECT_NEAR(pred[0].positions_m[0](1), 10.8, 1e-9);
  // A northbound path: along-path variance lands on world y.
  EXPECT_GT(pred[0].position_covariance_m2[7](1, 1), pred[0].position_covariance_m2[7](0, 0));
}
