// CommonRoad files as scenarios: the import's known answers (frame, lanes, TPs, candidates, goal),
// replayed TP motion, goal detection, and every shared file with dynamic obstacles run end to end
// in process with all five methods.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/commonroad/document.hpp"
#include "bftsmpc/scenario/commonroad_import.hpp"
#include "bftsmpc/scenario/goal.hpp"
#include "bftsmpc/scenario/replay.hpp"
#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/scenario/world.hpp"

using namespace bftsmpc;
using namespace bftsmpc::scenario;

namespace {

const std::string kDir = std::string(BFTSMPC_SCENARIOS_DIR) + "/commonroad";

Scenario load(const std::string& file) {
  auto sc = load_scenario(kDir + "/" + file);
  if (!sc) {
    ADD_FAILURE() << sc.error().message;
    return {};
  }
  return sc.value();
}

const TpSpec* tp_named(const Scenario& sc, const std::string& id) {
  for (const auto& t : sc.tps)
    if (t.id == id) return &t;
  return nullptr;
}

}  // namespace

TEST(CommonRoadImport, DeuTestKnownAnswers) {
  Scenario sc = load("DEU_Test-1_1_T-1.xml");
  ASSERT_EQ(sc.name, "DEU_Test-1_1_T-1");
  // 70 steps of 0.1 s = 6.9 s → 34 steps of 0.2 s.
  EXPECT_EQ(sc.simulation.steps, 34);
  EXPECT_DOUBLE_EQ(sc.simulation.step_s, 0.2);
  // The planning problem starts at (35.1, 2.1) heading 0 on lanelet 1 (y 0..4 in the map, along +x):
  // the frame is the map shifted by the start.
  ASSERT_TRUE(sc.road.map_frame.has_value());
  EXPECT_NEAR(sc.road.map_frame->origin_m.x, 35.1, 1e-9);
  EXPECT_NEAR(sc.road.map_frame->origin_m.y, 2.1, 1e-9);
  EXPECT_NEAR(sc.road.map_frame->heading_rad, 0.0, 1e-9);
  ASSERT_EQ(sc.road.lanes.size(), 2u);
  EXPECT_EQ(sc.road.lanes[0].name, "lanelet_1");
  EXPECT_NEAR(sc.road.lanes[0].centre_y_m, -0.1, 1e-9);
  EXPECT_EQ(sc.road.lanes[1].name, "lanelet_2");
  EXPECT_NEAR(sc.road.lanes[1].centre_y_m, 3.9, 1e-9);
  EXPECT_EQ(sc.ego.reference_lane, 0u);  // goal lanelet 3 is lanelet 1's successor
  EXPECT_NEAR(sc.ego.initial.vx_mps, 12.0, 1e-9);
  // Road edges y = -2.1 and 5.9 minus half the EV's width (1.61 m).
  EXPECT_NEAR(sc.ego.limits.y_m.lo, -2.1 + 0.805, 1e-9);
  EXPECT_NEAR(sc.ego.limits.y_m.hi, 5.9 - 0.805, 1e-9);
  EXPECT_EQ(sc.road.lanelets.size(), 4u);
  EXPECT_EQ(sc.road.markings.size(), 8u);
  ASSERT_EQ(sc.tps.size(), 2u);
  const TpSpec* car = tp_named(sc, "car_6");
  ASSERT_NE(car, nullptr);
  EXPECT_EQ(car->recorded.size(), 70u);
  EXPECT_NEAR(car->initial_speed_mps, 10.0, 1e-9);
  ASSERT_EQ(car->candidates.size(), 2u);
  EXPECT_EQ(car->candidates[0].name, "follow");
  EXPECT_EQ(car->candidates[0].anchor, Anchor::path);
  EXPECT_EQ(car->candidates[1].name, "left");
  EXPECT_EQ(car->candidates[1].anchor, Anchor::measured);
  EXPECT_NEAR(car->candidates[1].path.front().y, 3.9, 1e-9);
  const TpSpec* parked = tp_named(sc, "parkedVehicle_7");
  ASSERT_NE(parked, nullptr);
  ASSERT_EQ(parked->candidates.size(), 1u);
  EXPECT_EQ(parked->candidates[0].name, "standing");
  EXPECT_EQ(parked->recorded.size(), 1u);
  // Goal: lanelet 3 during steps 35..40.
  ASSERT_EQ(sc.goals.size(), 1u);
  EXPECT_NEAR(sc.goals[0].time_s.lo, 3.5, 1e-9);
  EXPECT_NEAR(sc.goals[0].time_s.hi, 4.0, 1e-9);
  ASSERT_EQ(sc.goals[0].polygons.size(), 1u);
  // Two measurement sources report on every TP.
  ASSERT_EQ(sc.evidence.size(), 2u);
  for (const auto& e : sc.evidence) {
    EXPECT_EQ(e.kind, EvidenceKind::measurement);
    EXPECT_EQ(e.tps, (std::vector<std::size_t>{0, 1}));
  }
}

TEST(CommonRoadImport, Us101IsRotatedOntoTheEgoLane) {
  Scenario sc = load("USA_US101-3_3_T-1.xml");
  // 12 cars, 32 steps of 0.1 s → 15 steps of 0.2 s.
  EXPECT_EQ(sc.tps.size(), 12u);
  EXPECT_EQ(sc.simulation.steps, 15);
  // The EV drives on lanelet 31 heading −0.72 rad: the frame turns by the lanelet's direction there.
  ASSERT_TRUE(sc.road.map_frame.has_value());
  EXPECT_NEAR(sc.road.map_frame->heading_rad, -0.72, 0.05);
  EXPECT_NEAR(sc.ego.initial.vx_mps, 9.65, 0.05);
  EXPECT_NEAR(sc.ego.initial.vy_mps, 0.0, 0.5);
  // Six same-direction lanes, the goal lanelet 31 is the EV's own; v_ref = middle of [0, 8.6007].
  ASSERT_EQ(sc.road.lanes.size(), 6u);
  EXPECT_EQ(sc.road.lanes[sc.ego.reference_lane].name, "lanelet_31");
  EXPECT_NEAR(sc.ego.v_ref_mps, 8.6007 / 2, 1e-9);
  // Lane centres about one lane width (3.4-3.7 m) apart.
  for (std::size_t i = 1; i < sc.road.lanes.size(); ++i) {
    double w = sc.road.lanes[i].centre_y_m - sc.road.lanes[i - 1].centre_y_m;
    EXPECT_GT(w, 3.0);
    EXPECT_LT(w, 4.0);
  }
  // Every TP starts on its follow candidate's path (within half a lane).
  for (const auto& tp : sc.tps) {
    Path p(tp.candidates[0].path);
    EXPECT_LT(std::abs(p.project(tp.initial_position).d_m), 1.75) << tp.id;
  }
}

TEST(CommonRoadImport, EgoRecordingIsNotATp) {
  // OSC_PedestrianCollision: dynamicObstacle 34 is the planning problem 34's own recording.
  Scenario sc = load("OSC_PedestrianCollision-1_1_T-1.xml");
  ASSERT_EQ(sc.tps.size(), 1u);
  EXPECT_EQ(sc.tps[0].id, "pedestrian_35");
  EXPECT_EQ(sc.tps[0].type, TpType::pedestrian);
  EXPECT_NEAR(sc.tps[0].length_m, 0.6, 1e-6);  // circle r = 0.3 m (0.30000001 in the file)
  EXPECT_NE(sc.description.find("ego's own recording"), std::string::npos) << sc.description;
}

TEST(CommonRoadImport, MoellnCyclistsAndTruck) {
  Scenario sc = load("DEU_Moelln-10_2_T-1.xml");
  ASSERT_EQ(sc.tps.size(), 10u);
  int cyclists = 0;
  for (const auto& t : sc.tps) cyclists += t.type == TpType::cyclist;
  EXPECT_EQ(cyclists, 2);
  const TpSpec* truck = tp_named(sc, "truck_30");
  ASSERT_NE(truck, nullptr);
  EXPECT_DOUBLE_EQ(truck->length_m, 7.5);
  EXPECT_DOUBLE_EQ(truck->width_m, 2.6);
  // Goal: time only, step 33.
  ASSERT_EQ(sc.goals.size(), 1u);
  EXPECT_TRUE(sc.goals[0].polygons.empty());
  EXPECT_NEAR(sc.goals[0].time_s.lo, 3.3, 1e-9);
}

TEST(CommonRoadImport, ErrorsNameTheFile) {
  auto sc = load_scenario(std::string(BFTSMPC_COMMONROAD_TEST_DATA) + "/malformed.xml");
  ASSERT_FALSE(sc.ok());
  EXPECT_NE(sc.error().message.find("malformed.xml:6: lanelet[1].leftBound.point[2].x: expected a finite number"), std::string::npos)
      << sc.error().message;
}

TEST(Replay, InterpolatesAndExtrapolatesAtConstantVelocity) {
  std::vector<RecordedState> rs = {{0.0, {0, 0}, {10, 0}, 0.0}, {0.1, {1, 0}, {10, 0}, 0.2}, {0.2, {2, 0.5}, {10, 5}, 0.4}};
  RecordedState a = replay_at(rs, 0.05);
  EXPECT_NEAR(a.position_m.x, 0.5, 1e-12);
  EXPECT_NEAR(a.heading_rad, 0.1, 1e-12);
  RecordedState b = replay_at(rs, 0.2);
  EXPECT_NEAR(b.position_m.y, 0.5, 1e-12);
  RecordedState c = replay_at(rs, 0.4);  // 0.2 s past the end at (10, 5) m/s
  EXPECT_NEAR(c.position_m.x, 4.0, 1e-12);
  EXPECT_NEAR(c.position_m.y, 1.5, 1e-12);
  EXPECT_NEAR(replay_at(rs, -1.0).position_m.x, 0.0, 1e-12);
}

TEST(Replay, WorldMovesRecordedTpsThroughTheirStates) {
  Scenario sc = load("DEU_Test-1_1_T-1.xml");
  World w(sc, 1, cost_weights(sc));
  const TpSpec& car = *tp_named(sc, "car_6");
  std::size_t ci = static_cast<std::size_t>(&car - sc.tps.data());
  for (int k = 0; k < 5; ++k) w.step({0.0, 0.0});
  // t = 1.0 s = CommonRoad step 10.
  const RecordedState& r10 = car.recorded[10];
  EXPECT_NEAR(r10.t_s, 1.0, 1e-9);
  EXPECT_NEAR(w.tps()[ci].position_m.x, r10.position_m.x, 1e-9);
  EXPECT_NEAR(w.tps()[ci].position_m.y, r10.position_m.y, 1e-9);
  EXPECT_EQ(w.tps()[ci].followed_candidate, 0u);  // keeps its lane
}

TEST(Goal, KnownAnswers) {
  GoalRegion g;
  g.time_s = {3.0, 3.1};
  g.polygons = {{{0, -2}, {10, -2}, {10, 2}, {0, 2}}};
  g.speed_mps = Bounds{0.0, 8.6};
  EXPECT_TRUE(goal_met(g, 3.0, {5, 8, 0, 0}));
  EXPECT_FALSE(goal_met(g, 2.8, {5, 8, 0, 0}));        // too early
  EXPECT_TRUE(goal_met(g, 2.9, {5, 8, 0, 0}, 0.1));    // within half a step
  EXPECT_FALSE(goal_met(g, 3.0, {5, 9, 0, 0}));        // too fast
  EXPECT_FALSE(goal_met(g, 3.0, {11, 8, 0, 0}));       // outside
  g.polygons.clear();
  g.circles = {{{20, 0}, 2.0}};
  EXPECT_TRUE(goal_met(g, 3.0, {21, 1, 1, 0}));
  EXPECT_FALSE(goal_met(g, 3.0, {23, 0, 1, 0}));
  g.circles.clear();
  g.heading_rad = Bounds{-0.1, 0.1};
  EXPECT_TRUE(goal_met(g, 3.0, {0, 5, 0, 0.2}));
  EXPECT_FALSE(goal_met(g, 3.0, {0, 5, 0, 3}));
  GoalMonitor m({g}, 0.0);
  m.observe(2.0, {0, 5, 0, 0});
  EXPECT_FALSE(m.outcome()->reached);
  m.observe(3.0, {1, 5, 0, 0});
  m.observe(3.1, {2, 5, 0, 0});
  EXPECT_TRUE(m.outcome()->reached);
  EXPECT_DOUBLE_EQ(m.outcome()->time_s, 3.0);
  EXPECT_DOUBLE_EQ(m.outcome()->position_m.x, 1.0);
  EXPECT_FALSE(GoalMonitor({}, 0.0).outcome().has_value());
}

TEST(Goal, SummaryRoundTrip) {
  RunSummary s;
  s.scenario = "x";
  s.method = "all";
  s.size_law = "confidence_region";
  s.goal = GoalOutcome{true, 3.0, {15.1, 0.2}, 4.3, 0};
  auto back = summary_from_json(to_json(s));
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_TRUE(back->goal.has_value());
  EXPECT_TRUE(back->goal->reached);
  EXPECT_DOUBLE_EQ(back->goal->time_s, 3.0);
  EXPECT_DOUBLE_EQ(back->goal->speed_mps, 4.3);
  EXPECT_EQ(describe_goal(*back->goal), "reached at t = 3.0 s, (15.1, 0.2) m, 4.30 m/s");
}

class SharedFileRun : public ::testing::TestWithParam<std::string> {};

// Every shared file with dynamic obstacles, all five methods, in process: runs to its last step
// and reports the goal; the header carries the lanelets.
TEST_P(SharedFileRun, AllFiveMethodsRunToTheEnd) {
  Scenario sc = load(GetParam());
  ASSERT_FALSE(sc.tps.empty());
  for (belief::RiskMethod m : belief::all_risk_methods()) {
    std::ostringstream rec;
    auto r = run_in_process(sc, {m, 1, sc.planner.size_law}, &rec);
    ASSERT_TRUE(r.ok()) << belief::to_string(m) << ": " << r.error().message;
    EXPECT_EQ(r->metrics.steps, sc.simulation.steps) << belief::to_string(m);
    EXPECT_TRUE(std::isfinite(r->metrics.j_sim)) << belief::to_string(m);
    ASSERT_TRUE(r->goal.has_value()) << belief::to_string(m);
    EXPECT_NE(rec.str().find("\"lanelets\""), std::string::npos);
    EXPECT_NE(rec.str().find("\"goals\""), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(CommonRoad, SharedFileRun,
                         ::testing::Values("USA_US101-3_3_T-1.xml", "USA_Peach-4_8_T-1.xml", "DEU_Moelln-10_2_T-1.xml",
                                           "OSC_PedestrianCollision-1_1_T-1.xml", "DEU_Test-1_1_T-1.xml",
                                           "test_reading_all.xml"),
                         [](const auto& info) {
                           std::string n = info.param.substr(0, info.param.find('.'));
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });
