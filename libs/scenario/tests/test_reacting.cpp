// Reacting traffic (TpSpec::yield_to_ev): the IDM's acceleration on known answers, the EV as the
// vehicle ahead of a TP (geometry), closed worlds in which a yielding TP stops behind a standing EV, waits
// at a crossing occupied by the EV and accelerates to its desired speed on a free road, and the
// loader's checks of the yield_to_ev block.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "bftsmpc/scenario/world.hpp"

using namespace bftsmpc::scenario;

namespace {

std::string minimal_text() {
  std::ifstream in(std::string(BFTSMPC_SCENARIO_TEST_DATA) + "/minimal.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// minimal.yaml with `block` added to TP1 (after its motion noise).
std::string with_tp1(const std::string& block) {
  std::string text = minimal_text();
  const std::string anchor = "    motion_noise_std_mps2: [0.0, 0.0]\n";
  const auto at = text.find(anchor);
  EXPECT_NE(at, std::string::npos);
  return text.insert(at + anchor.size(), block);
}

Scenario parse(const std::string& text) {
  auto r = parse_scenario(text, "reacting.yaml");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? r.value() : Scenario{};
}

std::string error_of(const std::string& text) {
  auto r = parse_scenario(text, "reacting.yaml");
  EXPECT_FALSE(r.ok()) << "loaded but should not";
  return r.ok() ? std::string() : r.error().message;
}

CostWeights weights_of(const Scenario& sc) {
  CostWeights w;
  w.v_ref_mps = sc.ego.v_ref_mps;
  w.y_lane_m = sc.road.lanes[sc.ego.reference_lane].centre_y_m;
  return w;
}

YieldSpec treiber() {
  YieldSpec p;
  p.time_gap_s = 1.5;
  p.min_gap_m = 2.0;
  p.max_accel_mps2 = 1.0;
  p.comfort_decel_mps2 = 1.5;
  p.exponent = 4.0;
  p.max_decel_mps2 = 8.0;
  return p;
}

}  // namespace

TEST(ReactingIdm, FreeRoadKnownAnswers) {
  const YieldSpec p = treiber();
  // a = a_max (1 − (v/v0)^4): v = 5, v0 = 15: 1 − 1/81.
  EXPECT_NEAR(idm_acceleration(p, 5.0, 15.0, std::nullopt), 1.0 - 1.0 / 81.0, 1e-12);
  EXPECT_NEAR(idm_acceleration(p, 0.0, 15.0, std::nullopt), 1.0, 1e-12);
  EXPECT_NEAR(idm_acceleration(p, 15.0, 15.0, std::nullopt), 0.0, 1e-12);
  // Above the desired speed: 1 − 2^4 = −15, clipped at −max_decel.
  EXPECT_NEAR(idm_acceleration(p, 30.0, 15.0, std::nullopt), -8.0, 1e-12);
}

TEST(ReactingIdm, InteractionKnownAnswers) {
  const YieldSpec p = treiber();
  // v = 10, v0 = 20, gap 20, the EV ahead at 10 m/s: s* = 2 + 10·1.5 = 17;
  // a = 1 − 0.5^4 − (17/20)² = 1 − 0.0625 − 0.7225 = 0.215.
  EXPECT_NEAR(idm_acceleration(p, 10.0, 20.0, IdmAhead{20.0, 10.0}), 0.215, 1e-12);
  // Closing at 5 m/s (the EV ahead at 5): s* = 17 + 10·5 / (2 √1.5) = 17 + 20.41241452;
  // a = 0.9375 − (37.41241452 / 20)² = 0.9375 − 3.49922190 = −2.56172190.
  EXPECT_NEAR(idm_acceleration(p, 10.0, 20.0, IdmAhead{20.0, 5.0}), -2.5617219011, 1e-9);
  // At standstill the equilibrium gap is s0: a = 1 − 0 − (2/2)² = 0.
  EXPECT_NEAR(idm_acceleration(p, 0.0, 20.0, IdmAhead{2.0, 0.0}), 0.0, 1e-12);
  // A faster vehicle ahead does not pull: s* = s0 + max(0, v T + v Δv / ...) >= s0.
  EXPECT_NEAR(idm_acceleration(p, 1.0, 20.0, IdmAhead{100.0, 30.0}),
              1.0 - std::pow(1.0 / 20.0, 4) - std::pow(2.0 / 100.0, 2), 1e-12);
  // Touching or overlapping: full braking.
  EXPECT_EQ(idm_acceleration(p, 10.0, 20.0, IdmAhead{0.0, 10.0}), -8.0);
  EXPECT_EQ(idm_acceleration(p, 10.0, 20.0, IdmAhead{-1.0, 10.0}), -8.0);
  // Closing fast on a short gap: clipped at −max_decel.
  EXPECT_EQ(idm_acceleration(p, 20.0, 20.0, IdmAhead{5.0, 0.0}), -8.0);
}

TEST(ReactingIdm, EvAheadInPathGeometry) {
  const Path lane({{-100.0, 1.75}, {1000.0, 1.75}});
  const OrientedRect ev{{30.0, 1.75}, 0.0, 5.0, 2.0};
  // TP (5 m long) at x = 10 (s = 110): gap (130 − 2.5) − (110 + 2.5) = 15, speed ahead = EV's v_x.
  auto l = ev_ahead_in_path(lane, 110.0, 5.0, 2.0, ev, {12.0, 0.3}, 0.5);
  ASSERT_TRUE(l.has_value());
  EXPECT_NEAR(l->gap_m, 15.0, 1e-12);
  EXPECT_NEAR(l->ahead_speed_mps, 12.0, 1e-12);
  // EV behind the TP: not ahead.
  EXPECT_FALSE(ev_ahead_in_path(lane, 140.0, 5.0, 2.0, ev, {12.0, 0.0}, 0.5).has_value());
  // EV in the next lane (offset 3.5 m >= 1 + 1 + 0.5): not ahead; 2.4 m < 2.5: ahead.
  const OrientedRect next_lane{{30.0, 5.25}, 0.0, 5.0, 2.0};
  EXPECT_FALSE(ev_ahead_in_path(lane, 110.0, 5.0, 2.0, next_lane, {12.0, 0.0}, 0.5).has_value());
  const OrientedRect straddling{{30.0, 4.15}, 0.0, 5.0, 2.0};
  EXPECT_TRUE(ev_ahead_in_path(lane, 110.0, 5.0, 2.0, straddling, {12.0, 0.0}, 0.5).has_value());
  // A pedestrian (1 × 1 m) crossing north at x = 30 from y = −5, the EV across its path heading east:
  // along the crossing path the EV's extent is its width (half 1 m), across it its length (half 2.5 m).
  const Path crossing({{30.0, -5.0}, {30.0, 8.0}});
  const OrientedRect ev_east{{31.0, -1.75}, 0.0, 5.0, 2.0};
  auto c = ev_ahead_in_path(crossing, 0.0, 1.0, 1.0, ev_east, {8.0, 0.2}, 0.5);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->gap_m, 3.25 - 1.0 - 0.5, 1e-12);
  EXPECT_NEAR(c->ahead_speed_mps, 0.2, 1e-12);  // the EV's velocity along the crossing path
  // The EV 4 m further east: offset 5 m >= 2.5 + 0.5 + 0.5, the crossing is clear.
  const OrientedRect ev_past{{35.0, -1.75}, 0.0, 5.0, 2.0};
  EXPECT_FALSE(ev_ahead_in_path(crossing, 0.0, 1.0, 1.0, ev_past, {8.0, 0.0}, 0.5).has_value());
}

// A yielding vehicle approaching the standing EV from behind at 15 m/s stops s0 behind it; without
// yield_to_ev it drives into the EV (the check can fail).
TEST(ReactingWorld, StopsBehindAStandingEv) {
  for (bool yielding : {true, false}) {
    Scenario sc = parse(with_tp1(yielding ? "    yield_to_ev: {}\n" : ""));
    sc.ego.initial = {0.0, 0.0, 1.75, 0.0};
    sc.tps[0].initial_position = {-60.0, 1.75};
    sc.tps[0].initial_speed_mps = 15.0;
    for (auto& c : sc.tps[0].candidates) c.speed_mps = 15.0;
    sc.simulation.steps = 300;  // 60 s
    World w(sc, 7, weights_of(sc));
    int collisions = 0;
    while (!w.done()) collisions += w.step({0.0, 0.0}).collision ? 1 : 0;
    const double gap = (0.0 - 2.5) - (w.tps()[0].position_m.x + 2.5);
    if (yielding) {
      EXPECT_EQ(collisions, 0);
      EXPECT_NEAR(w.tps()[0].velocity_mps.x, 0.0, 0.05);
      // IDM equilibrium at standstill: the gap s0 = 2 m (approached from above).
      EXPECT_GE(gap, 1.8);
      EXPECT_LE(gap, 2.5);
    } else {
      EXPECT_GT(collisions, 0) << "a non-yielding TP at 15 m/s must hit the standing EV";
    }
  }
}

// On a free road (the EV behind it) a yielding TP accelerates from 5 m/s to the followed
// candidate's speed (15 m/s) by the IDM's free-road law, monotonically, without overshoot.
TEST(ReactingWorld, FreeRoadAccelerationToDesiredSpeed) {
  Scenario sc = parse(with_tp1("    yield_to_ev: {time_gap_s: 1.5, min_gap_m: 2.0, max_accel_mps2: 1.0}\n"));
  sc.tps[0].initial_speed_mps = 5.0;
  for (auto& c : sc.tps[0].candidates) c.speed_mps = 15.0;
  sc.ego.initial.vx_mps = 0.0;  // the EV stays behind
  sc.simulation.steps = 300;
  World w(sc, 7, weights_of(sc));
  w.step({0.0, 0.0});
  // One step of a = 1 − (5/15)^4 held over 0.2 s.
  EXPECT_NEAR(w.tps()[0].velocity_mps.x, 5.0 + 0.2 * (1.0 - 1.0 / 81.0), 1e-12);
  double last = w.tps()[0].velocity_mps.x;
  while (!w.done()) {
    w.step({0.0, 0.0});
    const double v = w.tps()[0].velocity_mps.x;
    EXPECT_GE(v, last - 1e-12);
    EXPECT_LE(v, 15.0 + 1e-9);
    last = v;
  }
  EXPECT_NEAR(last, 15.0, 0.01);
}

// A yielding pedestrian whose crossing path the standing EV blocks waits at s0 before the EV's
// side and crosses once the EV has driven on; a non-yielding one walks into the EV.
TEST(ReactingWorld, PedestrianWaitsForTheEvInTheCrossing) {
  std::string text = minimal_text();
  const std::string tp1 =
      text.substr(text.find("  - id: TP1"), text.find("evidence:") - text.find("  - id: TP1"));
  const std::string ped = R"(  - id: TP1
    type: pedestrian
    length_m: 1.0
    width_m: 1.0
    initial_state: {x_m: 10.0, y_m: -6.0, speed_mps: 1.3}
    candidates:
      - {name: keep, anchor: path, speed_mps: 1.3, path: [[10.0, -6.0], [10.0, 12.0]]}
      - {name: change, anchor: path, speed_mps: 1.3, path: [[10.0, -6.0], [30.0, -6.0]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.0, 0.0]
)";
  for (bool yielding : {true, false}) {
    std::string t = text;
    t.replace(t.find(tp1), tp1.size(), ped + (yielding ? "    yield_to_ev: {}\n" : ""));
    Scenario sc = parse(t);
    sc.ego.initial = {10.0, 0.0, 1.75, 0.0};  // standing across the crossing (y 0.75..2.75)
    sc.simulation.steps = 150;
    World w(sc, 7, weights_of(sc));
    int collisions = 0;
    for (int k = 0; k < 100; ++k) collisions += w.step({0.0, 0.0}).collision ? 1 : 0;  // 20 s standing
    if (!yielding) {
      EXPECT_GT(collisions, 0) << "a non-yielding pedestrian must walk into the standing EV";
      continue;
    }
    EXPECT_EQ(collisions, 0);
    // Waiting s0 = 2 m before the EV's side (y 0.75): centre at 0.75 − 2 − 0.5.
    EXPECT_NEAR(w.tps()[0].position_m.y, 0.75 - 2.0 - 0.5, 0.3);
    EXPECT_LT(w.tps()[0].velocity_mps.y, 0.05);
    // The EV drives off east; the pedestrian then crosses.
    while (!w.done()) collisions += w.step({w.ego().vx_mps < 10.0 ? 3.0 : 0.0, 0.0}).collision ? 1 : 0;
    EXPECT_EQ(collisions, 0);
    EXPECT_GT(w.tps()[0].position_m.y, 3.0);
  }
}

TEST(ReactingLoader, DefaultsAndValues) {
  Scenario plain = parse(minimal_text());
  EXPECT_FALSE(plain.tps[0].yield_to_ev.has_value());  // off by default
  Scenario d = parse(with_tp1("    yield_to_ev: {}\n"));
  ASSERT_TRUE(d.tps[0].yield_to_ev.has_value());
  const YieldSpec def;
  EXPECT_EQ(d.tps[0].yield_to_ev->time_gap_s, def.time_gap_s);
  EXPECT_EQ(d.tps[0].yield_to_ev->min_gap_m, def.min_gap_m);
  EXPECT_EQ(d.tps[0].yield_to_ev->max_decel_mps2, def.max_decel_mps2);
  Scenario v = parse(with_tp1(
      "    yield_to_ev: {time_gap_s: 1.2, min_gap_m: 1.0, max_accel_mps2: 1.5, comfort_decel_mps2: 2.0,\n"
      "                  exponent: 3, max_decel_mps2: 6.0, lateral_margin_m: 0.2}\n"));
  const YieldSpec& y = *v.tps[0].yield_to_ev;
  EXPECT_EQ(y.time_gap_s, 1.2);
  EXPECT_EQ(y.min_gap_m, 1.0);
  EXPECT_EQ(y.max_accel_mps2, 1.5);
  EXPECT_EQ(y.comfort_decel_mps2, 2.0);
  EXPECT_EQ(y.exponent, 3.0);
  EXPECT_EQ(y.max_decel_mps2, 6.0);
  EXPECT_EQ(y.lateral_margin_m, 0.2);
}

TEST(ReactingLoader, UnknownKeyOutOfRangeAndZeroDesiredSpeedAreErrors) {
  std::string e = error_of(with_tp1("    yield_to_ev: {time_gap: 1.0}\n"));
  EXPECT_NE(e.find("traffic_participants[0].yield_to_ev.time_gap: unknown key"), std::string::npos) << e;
  e = error_of(with_tp1("    yield_to_ev: {max_accel_mps2: 0.0, min_gap_m: -1}\n"));
  EXPECT_NE(e.find("yield_to_ev.max_accel_mps2: value 0 is out of range"), std::string::npos) << e;
  EXPECT_NE(e.find("yield_to_ev.min_gap_m: value -1 is out of range"), std::string::npos) << e;
  e = error_of(with_tp1("    yield_to_ev: yes\n"));
  EXPECT_NE(e.find("traffic_participants[0].yield_to_ev: expected a map"), std::string::npos) << e;
  std::string text = with_tp1("    yield_to_ev: {}\n");
  const std::string change = "{name: change, anchor: measured, speed_mps: 20.0";
  text.replace(text.find(change), change.size(), "{name: change, anchor: measured, speed_mps: 0.0");
  e = error_of(text);
  EXPECT_NE(
      e.find("traffic_participants[0].candidates[1].speed_mps: a TP with yield_to_ev needs speed_mps > 0"),
      std::string::npos)
      << e;
}
