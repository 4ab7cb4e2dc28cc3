// Lane candidates from the lanelet graph on a hand-made network: a two-lane road (lanelets 1 right,
// 2 left, same direction, 0..50 m) whose right lane forks into 3 (straight on) and 4 (an exit to
// the right), the left lane going on as 5; lanelet 6 runs the other way left of 2.
#include <gtest/gtest.h>

#include <sstream>

#include "bftsmpc/commonroad/lanelet_graph.hpp"

using namespace bftsmpc::commonroad;

namespace {

std::string bound(const char* name, std::vector<Point> pts) {
  std::ostringstream os;
  os << "<" << name << ">";
  for (auto p : pts) os << "<point><x>" << p.x << "</x><y>" << p.y << "</y></point>";
  os << "</" << name << ">";
  return os.str();
}

std::string lanelet(int id, std::vector<Point> left, std::vector<Point> right, const std::string& links) {
  return "<lanelet id=\"" + std::to_string(id) + "\">" + bound("leftBound", left) + bound("rightBound", right) + links +
         "<laneletType>highway</laneletType></lanelet>\n";
}

Document fork_network() {
  std::string xml = "<commonRoad commonRoadVersion=\"2020a\" benchmarkID=\"ZAM_Fork-1\" timeStepSize=\"0.1\">\n";
  xml += lanelet(1, {{0, 3.5}, {50, 3.5}}, {{0, 0}, {50, 0}},
                 "<successor ref=\"3\"/><successor ref=\"4\"/><adjacentLeft ref=\"2\" drivingDir=\"same\"/>");
  xml += lanelet(2, {{0, 7}, {50, 7}}, {{0, 3.5}, {50, 3.5}},
                 "<successor ref=\"5\"/><adjacentLeft ref=\"6\" drivingDir=\"opposite\"/><adjacentRight ref=\"1\" drivingDir=\"same\"/>");
  xml += lanelet(3, {{50, 3.5}, {100, 3.5}}, {{50, 0}, {100, 0}},
                 "<predecessor ref=\"1\"/><adjacentLeft ref=\"5\" drivingDir=\"same\"/>");
  xml += lanelet(4, {{50, 3.5}, {75, 0}, {100, -6.5}}, {{50, 0}, {75, -3.5}, {100, -10}}, "<predecessor ref=\"1\"/>");
  xml += lanelet(5, {{50, 7}, {100, 7}}, {{50, 3.5}, {100, 3.5}},
                 "<predecessor ref=\"2\"/><adjacentRight ref=\"3\" drivingDir=\"same\"/>");
  xml += lanelet(6, {{50, 7}, {0, 7}}, {{50, 10.5}, {0, 10.5}}, "<adjacentLeft ref=\"2\" drivingDir=\"opposite\"/>");
  xml += "<planningProblem id=\"9\"><initialState><position><point><x>0</x><y>1.75</y></point></position>"
         "<orientation><exact>0</exact></orientation><time><exact>0</exact></time><velocity><exact>10</exact></velocity>"
         "</initialState><goalState><time><exact>10</exact></time></goalState></planningProblem>\n</commonRoad>\n";
  auto doc = parse(xml, "fork.xml");
  if (!doc) ADD_FAILURE() << doc.error().message;
  return doc.value();
}

std::vector<std::string> names(const std::vector<LaneCandidate>& cs) {
  std::vector<std::string> n;
  for (const auto& c : cs) n.push_back(c.name);
  return n;
}

}  // namespace

TEST(LaneletGraph, RightLaneFollowsEachForkBranchAndChangesLeft) {
  Document d = fork_network();
  auto cs = lane_candidates(d, 1, 80.0);
  ASSERT_EQ(names(cs), (std::vector<std::string>{"follow_3", "follow_4", "left"}));
  EXPECT_EQ(cs[0].route, (std::vector<int>{1, 3}));
  EXPECT_EQ(cs[1].route, (std::vector<int>{1, 4}));
  EXPECT_EQ(cs[2].route, (std::vector<int>{2, 5}));
  EXPECT_EQ(cs[2].manoeuvre, Manoeuvre::left);
  // Centre lines joined at the shared point: 1 (0..50 at y 1.75), then 4 bending right.
  ASSERT_EQ(cs[1].path.size(), 4u);
  EXPECT_DOUBLE_EQ(cs[1].path[1].x, 50.0);
  EXPECT_DOUBLE_EQ(cs[1].path[1].y, 1.75);
  EXPECT_DOUBLE_EQ(cs[1].path[3].x, 100.0);
  EXPECT_DOUBLE_EQ(cs[1].path[3].y, -8.25);
}

TEST(LaneletGraph, LeftLaneHasNoLeftCandidateTowardsOncomingTraffic) {
  Document d = fork_network();
  auto cs = lane_candidates(d, 2, 80.0);
  ASSERT_EQ(names(cs), (std::vector<std::string>{"follow", "right_3", "right_4"}));
  EXPECT_EQ(cs[0].route, (std::vector<int>{2, 5}));
  EXPECT_EQ(cs[1].route, (std::vector<int>{1, 3}));
  EXPECT_EQ(cs[2].route, (std::vector<int>{1, 4}));
}

TEST(LaneletGraph, ShortRouteStopsBeforeTheFork) {
  Document d = fork_network();
  auto cs = lane_candidates(d, 1, 30.0);
  ASSERT_EQ(names(cs), (std::vector<std::string>{"follow", "left"}));
  EXPECT_EQ(cs[0].route, (std::vector<int>{1}));
}

TEST(LaneletGraph, MaxCandidatesKeepsFollowFirst) {
  Document d = fork_network();
  auto cs = lane_candidates(d, 1, 80.0, 2);
  EXPECT_EQ(names(cs), (std::vector<std::string>{"follow_3", "follow_4"}));
}

TEST(LaneletGraph, LocateUsesPositionAndHeading) {
  Document d = fork_network();
  EXPECT_EQ(locate(d, {10, 1.75}, 0.0), 1);
  EXPECT_EQ(locate(d, {10, 5.0}, 0.0), 2);
  EXPECT_EQ(locate(d, {10, 8.75}, 3.14159), 6);
  // In lanelet 6 but driving against it, and too far from the centre of 2: nowhere.
  EXPECT_EQ(locate(d, {10, 8.75}, 0.0), std::nullopt);
  // Off the road but within 3 m of a centre line.
  EXPECT_EQ(locate(d, {10, -1.0}, 0.0), 1);
  EXPECT_TRUE(contains(*d.lanelet(4), {75, -1.75}));
  EXPECT_FALSE(contains(*d.lanelet(4), {75, 1.75}));
}
