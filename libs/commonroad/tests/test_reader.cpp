// The CommonRoad reader against the shared files. Expected counts were taken from the files by
// hand: lanelets = `grep -c '<lanelet id'`, obstacles by type from the <type> of each
// <dynamicObstacle>/<staticObstacle> (2018b: <obstacle> with <role>), trajectory states =
// `grep -c '<state>'`, time steps = the largest time step of any obstacle state or goal time
// interval + 1, planning problem id and goals from <planningProblem> (docs/commonroad.md, "Tests").
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "bftsmpc/commonroad/document.hpp"

using namespace bftsmpc::commonroad;

namespace {

const std::string kDir = BFTSMPC_COMMONROAD_SCENARIOS;
const std::string kData = BFTSMPC_COMMONROAD_TEST_DATA;

struct Expected {
  std::string file;
  std::string version;
  std::size_t lanelets;
  std::map<std::string, int> dynamic_types;
  std::size_t static_obstacles;
  std::size_t trajectory_states;
  int time_steps;
  int problem_id;
  std::size_t goals;
  std::vector<int> goal_lanelets;
};

std::map<std::string, int> types_of(const std::vector<Obstacle>& obs) {
  std::map<std::string, int> m;
  for (const auto& o : obs) m[o.type] += 1;
  return m;
}

std::size_t states_of(const Document& d) {
  std::size_t n = 0;
  for (const auto& o : d.dynamic_obstacles) n += o.trajectory.size();
  return n;
}

}  // namespace

class SharedFile : public ::testing::TestWithParam<Expected> {};

TEST_P(SharedFile, LoadsWithTheHandCountedContents) {
  const Expected& e = GetParam();
  auto doc = read_file(kDir + "/" + e.file);
  ASSERT_TRUE(doc.ok()) << doc.error().message;
  EXPECT_EQ(doc->version, e.version);
  EXPECT_DOUBLE_EQ(doc->time_step_s, 0.1);
  EXPECT_EQ(doc->lanelets.size(), e.lanelets);
  EXPECT_EQ(types_of(doc->dynamic_obstacles), e.dynamic_types);
  EXPECT_EQ(doc->static_obstacles.size(), e.static_obstacles);
  EXPECT_EQ(states_of(doc.value()), e.trajectory_states);
  EXPECT_EQ(doc->time_steps(), e.time_steps);
  ASSERT_EQ(doc->planning_problems.size(), 1u);
  EXPECT_EQ(doc->planning_problems[0].id, e.problem_id);
  EXPECT_EQ(doc->planning_problems[0].goals.size(), e.goals);
  EXPECT_EQ(doc->planning_problems[0].goals[0].lanelets, e.goal_lanelets);
  for (const auto& l : doc->lanelets) EXPECT_EQ(l.left.size(), l.right.size()) << "lanelet " << l.id;
}

INSTANTIATE_TEST_SUITE_P(
    CommonRoad, SharedFile,
    ::testing::Values(
        Expected{"USA_US101-3_3_T-1.xml", "2018b", 12, {{"car", 12}}, 0, 372, 32, 396, 1, {31}},
        Expected{"USA_Peach-4_8_T-1.xml", "2020a", 79, {{"car", 9}}, 0, 359, 61, 603, 1, {43616, 43482, 43474, 43478}},
        Expected{"DEU_Moelln-10_2_T-1.xml", "2020a", 33, {{"car", 7}, {"truck", 1}, {"bicycle", 2}}, 0, 339, 37, 1, 1, {}},
        Expected{"OSC_PedestrianCollision-1_1_T-1.xml", "2020a", 24, {{"car", 1}, {"pedestrian", 1}}, 0, 184, 93, 34, 1, {}},
        Expected{"DEU_Test-1_1_T-1.xml", "2020a", 4, {{"car", 1}}, 1, 69, 70, 8, 1, {3}},
        // Obstacle 1 has an occupancy set instead of a trajectory: ignored, not a TP.
        Expected{"test_reading_all.xml", "2020a", 6, {{"unknown", 1}}, 1, 1, 3, 1000, 2, {}}),
    [](const auto& info) {
      std::string n = info.param.file.substr(0, info.param.file.find('.'));
      for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return n;
    });

TEST(CommonRoadReader, PeachGoalIsFourLaneletsAtStep52) {
  auto doc = read_file(kDir + "/USA_Peach-4_8_T-1.xml");
  ASSERT_TRUE(doc.ok()) << doc.error().message;
  const GoalState& g = doc->planning_problems[0].goals[0];
  EXPECT_EQ(g.lanelets.size(), 4u);
  EXPECT_DOUBLE_EQ(g.time_step.lo, 52);
  EXPECT_DOUBLE_EQ(g.time_step.hi, 52);
}

TEST(CommonRoadReader, Us101ObstacleAndProblemValues) {
  auto doc = read_file(kDir + "/USA_US101-3_3_T-1.xml");
  ASSERT_TRUE(doc.ok()) << doc.error().message;
  const Obstacle& o = doc->dynamic_obstacles[0];
  EXPECT_EQ(o.id, 363);
  EXPECT_EQ(o.shape.kind, ShapeKind::rectangle);
  EXPECT_DOUBLE_EQ(o.shape.length_m, 4.1148);
  EXPECT_DOUBLE_EQ(o.shape.width_m, 2.4079);
  EXPECT_DOUBLE_EQ(o.initial.position.x, 20.3796);
  EXPECT_DOUBLE_EQ(o.initial.position.y, -18.5216);
  EXPECT_DOUBLE_EQ(o.initial.orientation_rad, -0.7727);
  EXPECT_DOUBLE_EQ(*o.initial.velocity_mps, 10.6621);
  EXPECT_EQ(o.trajectory.front().time_step, 1);
  EXPECT_EQ(o.trajectory.back().time_step, 31);
  const PlanningProblem& p = doc->planning_problems[0];
  EXPECT_DOUBLE_EQ(*p.initial.velocity_mps, 9.65);
  EXPECT_DOUBLE_EQ(p.initial.orientation_rad, -0.72);
  EXPECT_DOUBLE_EQ(p.goals[0].time_step.lo, 30);
  EXPECT_DOUBLE_EQ(p.goals[0].time_step.hi, 31);
  ASSERT_TRUE(p.goals[0].velocity_mps.has_value());
  EXPECT_DOUBLE_EQ(p.goals[0].velocity_mps->hi, 8.6007);
}

TEST(CommonRoadReader, TestReadingAllReportsEveryIgnoredElement) {
  auto doc = read_file(kDir + "/test_reading_all.xml");
  ASSERT_TRUE(doc.ok()) << doc.error().message;
  std::map<std::string, int> kinds;
  for (const auto& line : doc->ignored_summary()) kinds[line.substr(0, line.find(' '))] += 1;
  for (const char* k : {"location", "scenarioTags", "trafficSign", "environmentObstacle", "phantomObstacle", "dynamicObstacle",
                        "initialSignalState", "signalSeries", "userOneWay", "userBidirectional", "trafficSignRef", "yawRate",
                        "slipAngle"})
    EXPECT_EQ(kinds.count(k), 1u) << k << " not reported; got:\n" << ::testing::PrintToString(doc->ignored_summary());
  // The occupancy-set obstacle is named with its reason.
  bool found = false;
  for (const auto& ig : doc->ignored)
    if (ig.element == "dynamicObstacle[1]") found = ig.reason.find("occupancy set") != std::string::npos;
  EXPECT_TRUE(found);
  // Both goal states, rectangle and circle, in the world frame.
  const auto& goals = doc->planning_problems[0].goals;
  ASSERT_EQ(goals.size(), 2u);
  ASSERT_EQ(goals[0].shapes.size(), 1u);
  EXPECT_EQ(goals[0].shapes[0].kind, ShapeKind::rectangle);
  EXPECT_DOUBLE_EQ(goals[0].shapes[0].orientation_rad, 1.7);
  EXPECT_DOUBLE_EQ(goals[0].shapes[0].centre.x, 2.5);
  EXPECT_DOUBLE_EQ(goals[0].shapes[0].centre.y, -1.8);
  ASSERT_EQ(goals[1].shapes.size(), 1u);
  EXPECT_EQ(goals[1].shapes[0].kind, ShapeKind::circle);
  EXPECT_DOUBLE_EQ(goals[1].shapes[0].radius_m, 2.0);
  EXPECT_DOUBLE_EQ(goals[1].time_step.hi, 2);
  // Lanelet types and adjacency with driving direction.
  const Lanelet* l = doc->lanelet(100);
  ASSERT_NE(l, nullptr);
  EXPECT_EQ(l->types, (std::vector<std::string>{"highway", "mainCarriageWay"}));
  ASSERT_TRUE(l->adjacent_left.has_value());
  EXPECT_EQ(l->adjacent_left->lanelet, 103);
  EXPECT_EQ(l->adjacent_left->dir, DrivingDir::same);
  EXPECT_EQ(l->left_marking, "dashed");
  EXPECT_EQ(l->right_marking, "solid");
}

TEST(CommonRoadReader, MalformedFileReportsEveryProblemAtOnce) {
  const std::string f = kData + "/malformed.xml";
  auto doc = read_file(f);
  ASSERT_FALSE(doc.ok());
  const std::string expected =
      f + ":6: lanelet[1].leftBound.point[2].x: expected a finite number, got 'abc'\n" +
      f + ":8: lanelet[1].rightBound: has 1 points, needs at least 2\n" +
      f + ":12: lanelet[1].adjacentLeft: drivingDir 'sideways' is neither 'same' nor 'opposite'\n" +
      f + ":17: dynamicObstacle[1].shape.rectangle.length: must be > 0, got -4.0\n" +
      f + ":33: dynamicObstacle[1].trajectory.state[2].colour: unknown element (CommonRoad 2018b/2020a define no <colour> here)\n" +
      f + ":29: dynamicObstacle[1].trajectory.state[2].time: time step 1 does not follow the previous state's 2\n" +
      f + ":38: planningProblem[9].initialState: missing <velocity>\n" +
      f + ":43: planningProblem[9].goalState[1]: missing <time>\n" +
      f + ":11: lanelet[1].successor[1]: refers to lanelet 7, which does not exist\n" +
      f + ":44: planningProblem[9].goalState[1].position.lanelet[1]: refers to lanelet 5, which does not exist";
  EXPECT_EQ(doc.error().message, expected);
}

TEST(CommonRoadReader, MalformedXmlNamesTheLine) {
  auto doc = parse("<commonRoad commonRoadVersion=\"2020a\">\n  <lanelet id=\"1\">\n</commonRoad>\n", "x.xml");
  ASSERT_FALSE(doc.ok());
  EXPECT_EQ(doc.error().message.rfind("x.xml:3: malformed XML: ", 0), 0u) << doc.error().message;
}

TEST(CommonRoadReader, UnsupportedVersionAndMissingAttributes) {
  auto doc = parse("<commonRoad commonRoadVersion=\"2017a\" timeStepSize=\"0\"><lanelet id=\"1\"/></commonRoad>", "v.xml");
  ASSERT_FALSE(doc.ok());
  const std::string& m = doc.error().message;
  EXPECT_NE(m.find("v.xml:1: commonRoad: commonRoadVersion '2017a' is not supported (supported: 2018b, 2020a)"), std::string::npos) << m;
  EXPECT_NE(m.find("v.xml:1: commonRoad: missing attribute benchmarkID"), std::string::npos) << m;
  EXPECT_NE(m.find("v.xml:1: commonRoad: timeStepSize '0' must be a number > 0"), std::string::npos) << m;
  EXPECT_NE(m.find("v.xml:1: lanelet[1]: missing <leftBound>"), std::string::npos) << m;
  EXPECT_NE(m.find("v.xml:1: commonRoad: has no <planningProblem>"), std::string::npos) << m;
}

TEST(CommonRoadReader, DuplicateLaneletIdIsAnError) {
  const std::string l = "<lanelet id=\"4\"><leftBound><point><x>0</x><y>1</y></point><point><x>1</x><y>1</y></point></leftBound>"
                        "<rightBound><point><x>0</x><y>0</y></point><point><x>1</x><y>0</y></point></rightBound></lanelet>\n";
  auto doc = parse("<commonRoad commonRoadVersion=\"2020a\" benchmarkID=\"B\" timeStepSize=\"0.1\">\n" + l + l +
                       "<planningProblem id=\"4\"><initialState><position><point><x>0</x><y>0</y></point></position>"
                       "<orientation><exact>0</exact></orientation><time><exact>0</exact></time><velocity><exact>1</exact>"
                       "</velocity></initialState><goalState><time><exact>3</exact></time></goalState></planningProblem>"
                       "</commonRoad>",
                   "d.xml");
  ASSERT_FALSE(doc.ok());
  // The planning problem may share an id with a lanelet (OSC_PedestrianCollision does so with an obstacle).
  EXPECT_EQ(doc.error().message, "d.xml:3: lanelet[4]: duplicate id 4 (also at line 2)");
}

TEST(CommonRoadReader, UnreadableFileNamesThePath) {
  auto doc = read_file("/nonexistent/none.xml");
  ASSERT_FALSE(doc.ok());
  EXPECT_EQ(doc.error().message.rfind("/nonexistent/none.xml: cannot read the CommonRoad file: ", 0), 0u) << doc.error().message;
}
