// Geometry: Frenet projection on polylines, footprint overlap (collision detection) and distance.

#include <gtest/gtest.h>

#include <cmath>

#include "bftsmpc/scenario/geometry.hpp"

using namespace bftsmpc::scenario;

TEST(ScenarioPath, StraightProjectionAndOffsetSign) {
  Path p({{0, 1.75}, {100, 1.75}});
  FrenetPoint f = p.project({30, 3.0});
  EXPECT_NEAR(f.s_m, 30.0, 1e-12);
  EXPECT_NEAR(f.d_m, 1.25, 1e-12);  // left of the direction of travel is positive
  EXPECT_NEAR(p.project({30, 0.0}).d_m, -1.75, 1e-12);
  // Beyond the ends the path is extended.
  EXPECT_NEAR(p.project({-10, 1.75}).s_m, -10.0, 1e-12);
  EXPECT_NEAR(p.project({130, 1.75}).s_m, 130.0, 1e-12);
  Vec2 w = p.to_world(30.0, 1.25);
  EXPECT_NEAR(w.x, 30.0, 1e-12);
  EXPECT_NEAR(w.y, 3.0, 1e-12);
}

TEST(ScenarioPath, CornerArcLengthAndTangent) {
  Path p({{0, 0}, {10, 0}, {10, 10}});  // east, then north
  EXPECT_NEAR(p.length_m(), 20.0, 1e-12);
  Vec2 q = p.point_at(15.0);
  EXPECT_NEAR(q.x, 10.0, 1e-12);
  EXPECT_NEAR(q.y, 5.0, 1e-12);
  Vec2 t = p.tangent_at(15.0);
  EXPECT_NEAR(t.x, 0.0, 1e-12);
  EXPECT_NEAR(t.y, 1.0, 1e-12);
  FrenetPoint f = p.project({12, 5});  // right of the northbound segment
  EXPECT_NEAR(f.s_m, 15.0, 1e-12);
  EXPECT_NEAR(f.d_m, -2.0, 1e-12);
  for (double s : {-3.0, 2.0, 9.0, 11.0, 19.0, 25.0}) {
    Vec2 w = p.to_world(s, 0.3);
    FrenetPoint back = p.project(w);
    EXPECT_NEAR(back.s_m, s, 1e-9) << s;
    EXPECT_NEAR(back.d_m, 0.3, 1e-9) << s;
  }
}

TEST(ScenarioFootprint, AxisAlignedOverlapAndTouching) {
  OrientedRect a{{0, 0}, 0.0, 5.0, 2.0};
  OrientedRect b{{4.9, 0}, 0.0, 5.0, 2.0};
  EXPECT_TRUE(overlap(a, b));
  EXPECT_DOUBLE_EQ(distance(a, b), 0.0);
  b.centre = {5.0, 0};  // touching edges count as a collision
  EXPECT_TRUE(overlap(a, b));
  b.centre = {5.5, 0};
  EXPECT_FALSE(overlap(a, b));
  EXPECT_NEAR(distance(a, b), 0.5, 1e-12);
  b.centre = {0, 2.3};  // side by side, 0.3 m apart
  EXPECT_FALSE(overlap(a, b));
  EXPECT_NEAR(distance(a, b), 0.3, 1e-12);
  b.centre = {8.0, 6.0};  // corner to corner: (8-5, 6-2) = (3, 4) → 5
  EXPECT_NEAR(distance(a, b), 5.0, 1e-12);
}

TEST(ScenarioFootprint, RotatedRectangles) {
  // A 2x2 square rotated by 45° reaches sqrt(2) from its centre along x.
  OrientedRect a{{0, 0}, 0.0, 2.0, 2.0};
  OrientedRect b{{2.3, 0}, M_PI / 4, 2.0, 2.0};
  EXPECT_TRUE(overlap(a, b));  // 2.3 - sqrt(2) = 0.886 < 1
  b.centre = {2.5, 0};         // 2.5 - 1.414 = 1.086 > 1
  EXPECT_FALSE(overlap(a, b));
  EXPECT_NEAR(distance(a, b), 2.5 - std::sqrt(2.0) - 1.0, 1e-9);
  // Bounding boxes would overlap here, the rotated rectangles do not (the separating axis is b's).
  OrientedRect c{{0, 0}, M_PI / 4, 4.0, 0.5};
  OrientedRect d{{1.2, -1.2}, M_PI / 4, 4.0, 0.5};
  EXPECT_FALSE(overlap(c, d));
  EXPECT_GT(distance(c, d), 0.0);
}

TEST(ScenarioFootprint, AxisAlignedExtent) {
  Vec2 e = axis_aligned_extent({{0, 0}, M_PI / 2, 2.0, 1.0});
  EXPECT_NEAR(e.x, 1.0, 1e-12);
  EXPECT_NEAR(e.y, 2.0, 1e-12);
}
