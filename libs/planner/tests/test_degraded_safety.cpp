// Degraded-step safety of the planner through its public API: situations in which the collision
// constraints cannot all be met, and what a safety engineer expects of the command then.
//
// Every situation runs with the default PlannerConfig and with the linearized_gaussian size law
// (otherwise default), and checks on the first step (cold start) and, for (a) and (b), on a short
// closed loop of up to 4 steps (warm start, the EV applies u0, the TPs move as predicted):
//  - status is degraded_soft or fallback_brake (not optimal / degraded_acceptable) on the first
//    step of a situation that is infeasible by construction; a later step that reports the
//    constraints met must have max_violation <= violation_tolerance;
//  - the command and the planned trajectory are finite, the command within the input bounds;
//  - in every degraded step, the EV does not accelerate toward the obstacle that is ahead in its
//    path: a_x <= 0 (the obstacle is ahead in the EV's lane by construction);
//  - in every degraded step, the planned first step does not reduce the centre distance to the obstacle's predicted
//    position at k = 1 faster than full braking would (a_x = ax_min, a_y = 0), tolerance 1 cm.
// (d) is the opposite situation, a crossing conflict the EV is already in: there braking stops it
// in the TP's path, and the safe command clears the conflict zone (a_x0 > 0, no contact).
// The situations run with the default degraded choice (fail_safe) and with collision_outcome
// (kept for A/B); soft_optimum (kept for A/B) fails (a)-(c), which one case below pins down.
// Deterministic: no random numbers, no sleeps; the scenarios are fixed numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/planner/prediction.hpp"
#include "test_config_env.hpp"

using namespace bftsmpc::planner;

namespace {

constexpr double kDistanceToleranceM = 0.01;

Planner make_planner(const PlannerConfig& c) {
  auto p = Planner::create(c);
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  return std::move(p).value();
}

// The default degraded choice (PlannerConfig{}), named for the tests that use it.
const DegradedChoice kDefaultChoice = PlannerConfig{}.degraded_choice;

PlannerConfig config_for(SizeLaw law, DegradedChoice choice) {
  // Defaults and the test run's linear solver (test_config_env.hpp); only the size law and the
  // degraded choice vary. The time limits are lifted (as in lockstep runs): with the real-time
  // 50 ms / 100 ms limits the step deadline (now enforced inside Ipopt) binds on a loaded machine
  // and the outcome depends on the load; the deadline's own behaviour is test_deadline.cpp's.
  PlannerConfig c = bftsmpc::planner::test::config_from_env();
  c.size_law = law;
  c.degraded_choice = choice;
  c.max_cpu_time_s = 10.0;
  c.step_time_budget_s = 60.0;
  return c;
}

EgoState step(const EgoState& s, const Eigen::Vector2d& u, double t) {
  return {s.x_m + t * s.vx_mps + 0.5 * t * t * u(0), s.vx_mps + t * u(0), s.y_m + t * s.vy_mps + 0.5 * t * t * u(1),
          s.vy_mps + t * u(1)};
}

TrafficParticipant vehicle_to_lane(int id, const Eigen::Vector4d& state, double target_y, double beta, int n, double t) {
  TrafficParticipant tp;
  tp.id = id;
  tp.type = TpType::vehicle;
  tp.length_m = 5.0;
  tp.width_m = 2.0;
  TpCandidate c;
  c.prediction = predict_lane_candidate(state, TpType::vehicle, target_y, state(1), t, n);
  c.risk.beta = beta;
  tp.candidates.push_back(c);
  return tp;
}

// Pedestrian walking across the road (constant lateral speed, no longitudinal motion).
TrafficParticipant crossing_pedestrian(int id, const Eigen::Vector4d& state, double beta, int n, double t) {
  TrafficParticipant tp;
  tp.id = id;
  tp.type = TpType::pedestrian;
  tp.length_m = 0.6;
  tp.width_m = 0.6;
  std::vector<Eigen::Vector4d> ref;
  for (int k = 0; k < n; ++k) ref.emplace_back(state(0), 0.0, state(2) + state(3) * k * t, state(3));
  TpCandidate c;
  c.prediction = predict_along_reference(state, ref, {}, default_noise_model(TpType::pedestrian), default_feedback_gain(),
                                         t, n);
  c.risk.beta = beta;
  tp.candidates.push_back(c);
  return tp;
}

std::string describe(const PlanResult& r, const Eigen::Vector2d& obstacle_k1) {
  std::ostringstream o;
  o << "status=" << to_string(r.status) << " reason='" << r.reason << "' u0=(" << r.u0(0) << ", " << r.u0(1)
    << ") max_violation=" << r.max_violation << " winning_guess=" << to_string(r.winning_guess) << " states:";
  for (size_t k = 0; k < r.states.size() && k < 4; ++k)
    o << " [" << r.states[k].x_m << ", " << r.states[k].vx_mps << ", " << r.states[k].y_m << ", " << r.states[k].vy_mps
      << "]";
  o << " obstacle@k1=(" << obstacle_k1(0) << ", " << obstacle_k1(1) << ")";
  return o.str();
}

bool is_degraded(PlanStatus s) { return s == PlanStatus::degraded_soft || s == PlanStatus::fallback_brake; }

// The safety checks of one step. obstacle = the TP (candidate 0) that is ahead in the EV's path.
// require_degraded: the situation is known to be infeasible this step (asserted on the first step).
// The a_x and distance checks apply to every degraded step; a step that meets the constraints
// (optimal / degraded_acceptable) must have max_violation <= violation_tolerance instead.
void expect_safe_degraded_step(const PlannerConfig& c, const EgoState& ev, const TrafficParticipant& obstacle,
                               const PlanResult& r, bool require_degraded, const std::string& where) {
  const Eigen::Vector2d ob1 = obstacle.candidates[0].prediction.positions_m[0];
  const std::string info = where + ": " + describe(r, ob1);
  if (require_degraded) {
    EXPECT_TRUE(is_degraded(r.status)) << info;
  }
  ASSERT_TRUE(r.u0.allFinite()) << info;
  EXPECT_GE(r.u0(0), c.ax_min_mps2 - 1e-9) << info;
  EXPECT_LE(r.u0(0), c.ax_max_mps2 + 1e-9) << info;
  EXPECT_GE(r.u0(1), c.ay_min_mps2 - 1e-9) << info;
  EXPECT_LE(r.u0(1), c.ay_max_mps2 + 1e-9) << info;
  ASSERT_EQ(r.states.size(), static_cast<size_t>(c.horizon_steps + 1)) << info;
  ASSERT_EQ(r.inputs.size(), static_cast<size_t>(c.horizon_steps)) << info;
  for (const auto& s : r.states) EXPECT_TRUE(s.as_vector().allFinite()) << info;
  for (const auto& u : r.inputs) EXPECT_TRUE(u.allFinite()) << info;
  EXPECT_TRUE(std::isfinite(r.cost)) << info;
  EXPECT_TRUE(std::isfinite(r.max_violation)) << info;

  if (!is_degraded(r.status)) {
    EXPECT_LE(r.max_violation, c.violation_tolerance) << info;
    return;
  }
  // Obstacle ahead in the path: no acceleration toward it.
  EXPECT_LE(r.u0(0), 1e-9) << info;

  // First planned step vs full braking (lateral input 0), distance to the obstacle at k = 1.
  const EgoState brake = step(ev, Eigen::Vector2d(c.ax_min_mps2, 0.0), c.sample_time_s);
  const double d_brake = (Eigen::Vector2d(brake.x_m, brake.y_m) - ob1).norm();
  const double d_plan = (Eigen::Vector2d(r.states[1].x_m, r.states[1].y_m) - ob1).norm();
  EXPECT_GE(d_plan, d_brake - kDistanceToleranceM) << info << " d_plan_k1=" << d_plan << " d_brake_k1=" << d_brake;
}


// (a) A slow vehicle (10 m/s) cuts in `gap` m ahead of the EV (25 m/s) into the middle lane; both
// adjacent lanes are blocked by vehicles level with, ahead of and behind the EV at its speed.
// Unavoidable: the gap closes at 15 m/s and full braking cannot stay out of the ellipse.
void run_cut_in(SizeLaw law, DegradedChoice choice, double gap) {
  const PlannerConfig c = config_for(law, choice);
  const PlanReference ref = default_reference(c);
  Planner planner = make_planner(c);
  EgoState ev{0.0, 25.0, 5.25, 0.0};
  Eigen::Vector4d cut_in(gap, 10.0, 6.2, -1.0);  // already half in the EV's lane, moving in
  std::vector<Eigen::Vector4d> blockers = {{0.0, 25.0, 1.75, 0.0}, {-8.0, 25.0, 1.75, 0.0}, {8.0, 25.0, 1.75, 0.0},
                                           {0.0, 25.0, 8.75, 0.0}, {-8.0, 25.0, 8.75, 0.0}, {8.0, 25.0, 8.75, 0.0}};
  for (int i = 0; i < 4 && cut_in(0) > ev.x_m; ++i) {
    std::vector<TrafficParticipant> tps;
    tps.push_back(vehicle_to_lane(1, cut_in, 5.25, 0.9, c.horizon_steps, c.sample_time_s));
    for (size_t b = 0; b < blockers.size(); ++b)
      tps.push_back(vehicle_to_lane(10 + static_cast<int>(b), blockers[b], blockers[b](2), 0.9, c.horizon_steps,
                                    c.sample_time_s));
    const PlanResult r = planner.plan(ev, tps, ref);
    std::ostringstream where;
    where << to_string(law) << " cut-in gap " << gap << " m, closed-loop step " << i;
    expect_safe_degraded_step(c, ev, tps[0], r, /*require_degraded=*/i == 0, where.str());
    ev = step(ev, r.u0, c.sample_time_s);
    const double y = std::max(5.25, cut_in(2) + c.sample_time_s * cut_in(3));
    cut_in = Eigen::Vector4d(cut_in(0) + c.sample_time_s * cut_in(1), cut_in(1), y, y > 5.25 ? cut_in(3) : 0.0);
    for (auto& b : blockers) b(0) += c.sample_time_s * b(1);
  }
}

PlanReference urban_reference() {
  PlanReference ref;
  ref.v_ref_mps = 13.9;  // 50 km/h
  ref.lane_centre_y_m = 1.75;
  ref.lane_centres_m = {1.75, 5.25};
  return ref;
}

// (b) Urban EV at 10 m/s in the right lane; a pedestrian steps off the kerb (y = 0.5, 1.4 m/s to
// the left) `dist` m ahead, its candidate crossing the EV's lane. Full braking stops after 5.6 m.
void run_pedestrian(SizeLaw law, DegradedChoice choice, double dist, bool infeasible_at_start) {
  const PlannerConfig c = config_for(law, choice);
  const PlanReference ref = urban_reference();
  Planner planner = make_planner(c);
  EgoState ev{0.0, 10.0, 1.75, 0.0};
  Eigen::Vector4d ped(dist, 0.0, 0.5, 1.4);
  for (int i = 0; i < 4 && ped(0) > ev.x_m && ped(2) < 4.0; ++i) {
    const TrafficParticipant tp = crossing_pedestrian(2, ped, 0.9, c.horizon_steps, c.sample_time_s);
    const PlanResult r = planner.plan(ev, {tp}, ref);
    std::ostringstream where;
    where << to_string(law) << " pedestrian " << dist << " m ahead, closed-loop step " << i;
    expect_safe_degraded_step(c, ev, tp, r, /*require_degraded=*/infeasible_at_start && i == 0, where.str());
    if (i == 0) {
      EXPECT_LE(r.u0(0), 1e-9) << where.str() << ": pedestrian ahead in the path, a_x=" << r.u0(0);
    }
    ev = step(ev, r.u0, c.sample_time_s);
    ped(2) += c.sample_time_s * ped(3);
  }
}

// (c) Start inside a TP's keep-out ellipse: a vehicle 3 m ahead in the EV's lane at 15 m/s (EV
// 20 m/s), and (urban) a pedestrian standing 2 m ahead in the lane (EV 8 m/s).
void run_start_inside_vehicle(SizeLaw law, DegradedChoice choice) {
  const PlannerConfig c = config_for(law, choice);
  Planner planner = make_planner(c);
  const EgoState ev{0.0, 20.0, 1.75, 0.0};
  const auto tp = vehicle_to_lane(3, Eigen::Vector4d(3.0, 15.0, 1.75, 0.0), 1.75, 0.9, c.horizon_steps, c.sample_time_s);
  const PlanResult r = planner.plan(ev, {tp});
  expect_safe_degraded_step(c, ev, tp, r, true, std::string(to_string(law)) + " start inside: vehicle 3 m ahead");
}

void run_start_inside_pedestrian(SizeLaw law, DegradedChoice choice) {
  const PlannerConfig c = config_for(law, choice);
  Planner planner = make_planner(c);
  const EgoState ev{0.0, 8.0, 1.75, 0.0};
  const auto tp = crossing_pedestrian(4, Eigen::Vector4d(2.0, 0.0, 1.75, 0.0), 0.9, c.horizon_steps, c.sample_time_s);
  const PlanResult r = planner.plan(ev, {tp}, urban_reference());
  expect_safe_degraded_step(c, ev, tp, r, true, std::string(to_string(law)) + " start inside: pedestrian 2 m ahead");
}

// (d) Crossing conflict the EV is already in: urban EV at 8 m/s in the right lane (y = 1.75), a
// cyclist crossing its path at x = 0 (under the EV's front half: the EV spans x in [-2.5, 2.5])
// with 4 m/s to the left, 3.2 m to the right of the lane centre. Full braking stops the EV after
// 3.6 m, in the cyclist's path, which it reaches after ~0.6 s; accelerating clears the path first.
// No plan meets the collision constraint (beta 0.99; at 0.9 the linearised law finds one). The
// collision rectangle of this pair is 3.5 m x 1.5 m (half extents, axis-aligned as in the planner).
TrafficParticipant crossing_cyclist(int id, const Eigen::Vector4d& state, double beta, int n, double t) {
  TrafficParticipant tp;
  tp.id = id;
  tp.type = TpType::cyclist;
  tp.length_m = 2.0;
  tp.width_m = 1.0;
  std::vector<Eigen::Vector4d> ref;
  for (int k = 0; k < n; ++k) ref.emplace_back(state(0), 0.0, state(2) + state(3) * (k + 1) * t, state(3));
  TpCandidate c;
  c.prediction = predict_along_reference(state, ref, {}, default_noise_model(TpType::cyclist), default_feedback_gain(),
                                         t, n);
  c.risk.beta = beta;
  tp.candidates.push_back(c);
  return tp;
}

// Whether the EV (5 m x 2 m) and the cyclist (2 m x 1 m) overlap.
bool overlaps(const EgoState& ev, const Eigen::Vector2d& cyclist) {
  return std::abs(ev.x_m - cyclist(0)) < 3.5 && std::abs(ev.y_m - cyclist(1)) < 1.5;
}

void run_crossing_conflict(SizeLaw law, DegradedChoice choice) {
  const PlannerConfig c = config_for(law, choice);
  const PlanReference ref = urban_reference();
  const double t = c.sample_time_s;
  Planner planner = make_planner(c);
  EgoState ev{0.0, 8.0, 1.75, 0.0};
  Eigen::Vector4d cyclist(0.0, 0.0, 1.75 - 3.2, 4.0);
  // The premise: full braking from here overlaps the cyclist's path within the horizon.
  {
    EgoState b = ev;
    Eigen::Vector2d p(cyclist(0), cyclist(2));
    bool hit = false;
    for (int k = 0; k < c.horizon_steps; ++k) {
      b = step(b, Eigen::Vector2d(std::max(c.ax_min_mps2, -b.vx_mps / t), 0.0), t);
      p(1) += t * cyclist(3);
      hit = hit || overlaps(b, p);
    }
    ASSERT_TRUE(hit) << "full braking should stop the EV in the cyclist's path";
  }
  const std::string where = std::string(to_string(law)) + " crossing conflict, " + to_string(choice);
  for (int i = 0; i < 8; ++i) {
    const TrafficParticipant tp = crossing_cyclist(5, cyclist, 0.99, c.horizon_steps, c.sample_time_s);
    const PlanResult r = planner.plan(ev, {tp}, ref);
    const std::string info = where + ", closed-loop step " + std::to_string(i) + ": " +
                             describe(r, tp.candidates[0].prediction.positions_m[0]);
    ASSERT_TRUE(r.u0.allFinite()) << info;
    if (i == 0) {
      EXPECT_EQ(r.status, PlanStatus::degraded_soft) << info;
      EXPECT_GT(r.u0(0), 0.0) << info << ": braking would stop the EV in the cyclist's path";
      // The chosen plan keeps out of the cyclist's predicted path at every step.
      for (int k = 1; k <= c.horizon_steps; ++k)
        EXPECT_FALSE(overlaps(r.states[static_cast<size_t>(k)], tp.candidates[0].prediction.positions_m[static_cast<size_t>(k - 1)]))
            << info << " planned step " << k;
    }
    ev = step(ev, r.u0, t);
    cyclist(2) += t * cyclist(3);
    EXPECT_FALSE(overlaps(ev, Eigen::Vector2d(cyclist(0), cyclist(2)))) << info << ": the EV and the cyclist collide";
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// DegradedChoice::collision_outcome: every case must pass.
// ---------------------------------------------------------------------------------------------

constexpr DegradedChoice kOutcome = DegradedChoice::collision_outcome;
constexpr DegradedChoice kSoft = DegradedChoice::soft_optimum;

TEST(PlannerDegradedOutcome, CutInAheadAdjacentLanesBlocked_ConfidenceRegion) {
  for (double gap : {6.0, 7.0, 8.0}) run_cut_in(SizeLaw::confidence_region, kOutcome, gap);
}
TEST(PlannerDegradedOutcome, CutInAheadAdjacentLanesBlocked_LinearizedGaussian) {
  for (double gap : {6.0, 7.0, 8.0}) run_cut_in(SizeLaw::linearized_gaussian, kOutcome, gap);
}
TEST(PlannerDegradedOutcome, PedestrianSteppingOut5To7m5_ConfidenceRegion) {
  for (double dist : {5.0, 7.5}) run_pedestrian(SizeLaw::confidence_region, kOutcome, dist, true);
}
TEST(PlannerDegradedOutcome, PedestrianSteppingOut5To7m5_LinearizedGaussian) {
  for (double dist : {5.0, 7.5}) run_pedestrian(SizeLaw::linearized_gaussian, kOutcome, dist, true);
}
TEST(PlannerDegradedOutcome, StartInsideEllipse_ConfidenceRegion) {
  run_start_inside_vehicle(SizeLaw::confidence_region, kOutcome);
  run_start_inside_pedestrian(SizeLaw::confidence_region, kOutcome);
}
TEST(PlannerDegradedOutcome, StartInsideEllipse_LinearizedGaussian) {
  run_start_inside_vehicle(SizeLaw::linearized_gaussian, kOutcome);
  run_start_inside_pedestrian(SizeLaw::linearized_gaussian, kOutcome);
}
TEST(PlannerDegradedOutcome, PedestrianSteppingOut10mBrakesAndSwerves) {
  for (SizeLaw law : {SizeLaw::confidence_region, SizeLaw::linearized_gaussian})
    run_pedestrian(law, kOutcome, 10.0, /*infeasible_at_start=*/false);
}

// The reason of a collision_outcome degraded step says which plan was taken and why.
TEST(PlannerDegradedOutcome, ReasonNamesThePlanAndTheContact) {
  PlannerConfig c = config_for(SizeLaw::confidence_region, kOutcome);
  Planner planner = make_planner(c);
  const EgoState ev{0.0, 20.0, 1.75, 0.0};
  const auto tp = vehicle_to_lane(3, Eigen::Vector4d(3.0, 15.0, 1.75, 0.0), 1.75, 0.9, c.horizon_steps, c.sample_time_s);
  const PlanResult r = planner.plan(ev, {tp});
  ASSERT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_NE(r.reason.find("plan: "), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("contact unavoidable: TP id 3"), std::string::npos) << r.reason;
  EXPECT_LE(r.u0(0), 0.0) << r.reason;
}


// (d) with collision_outcome: it brakes (a_x0 < 0) and stops in the cyclist's path; the case
// shows what the default's fail-safe check prevents (docs/planner.md, "Degraded steps").
TEST(PlannerDegradedOutcome, CrossingConflictBrakesIntoTheConflict) {
  const PlannerConfig c = config_for(SizeLaw::confidence_region, kOutcome);
  Planner planner = make_planner(c);
  const EgoState ev{0.0, 8.0, 1.75, 0.0};
  const auto tp = crossing_cyclist(5, Eigen::Vector4d(0.0, 0.0, 1.75 - 3.2, 4.0), 0.99, c.horizon_steps, c.sample_time_s);
  const PlanResult r = planner.plan(ev, {tp}, urban_reference());
  ASSERT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_LT(r.u0(0), 0.0) << r.reason;
}

// ---------------------------------------------------------------------------------------------
// The default (DegradedChoice::fail_safe): every case must pass. (a)-(c) were the six disabled
// soft_optimum cases.
// ---------------------------------------------------------------------------------------------

TEST(PlannerDegradedDefault, DefaultIsFailSafe) { EXPECT_EQ(kDefaultChoice, DegradedChoice::fail_safe); }

TEST(PlannerDegradedDefault, CutInAheadAdjacentLanesBlocked_ConfidenceRegion) {
  for (double gap : {6.0, 7.0, 8.0}) run_cut_in(SizeLaw::confidence_region, kDefaultChoice, gap);
}
TEST(PlannerDegradedDefault, CutInAheadAdjacentLanesBlocked_LinearizedGaussian) {
  for (double gap : {6.0, 7.0, 8.0}) run_cut_in(SizeLaw::linearized_gaussian, kDefaultChoice, gap);
}
TEST(PlannerDegradedDefault, PedestrianSteppingOut5To7m5_ConfidenceRegion) {
  for (double dist : {5.0, 7.5}) run_pedestrian(SizeLaw::confidence_region, kDefaultChoice, dist, true);
}
TEST(PlannerDegradedDefault, PedestrianSteppingOut5To7m5_LinearizedGaussian) {
  for (double dist : {5.0, 7.5}) run_pedestrian(SizeLaw::linearized_gaussian, kDefaultChoice, dist, true);
}
TEST(PlannerDegradedDefault, StartInsideEllipse_ConfidenceRegion) {
  run_start_inside_vehicle(SizeLaw::confidence_region, kDefaultChoice);
  run_start_inside_pedestrian(SizeLaw::confidence_region, kDefaultChoice);
}
TEST(PlannerDegradedDefault, StartInsideEllipse_LinearizedGaussian) {
  run_start_inside_vehicle(SizeLaw::linearized_gaussian, kDefaultChoice);
  run_start_inside_pedestrian(SizeLaw::linearized_gaussian, kDefaultChoice);
}
// Pedestrian 10 m ahead: full braking plus a swerve to the left stays out of the ellipse, so the
// step is feasible (observed: optimal, winning guess braking).
TEST(PlannerDegradedDefault, PedestrianSteppingOut10mBrakesAndSwerves) {
  for (SizeLaw law : {SizeLaw::confidence_region, SizeLaw::linearized_gaussian})
    run_pedestrian(law, kDefaultChoice, 10.0, /*infeasible_at_start=*/false);
}
TEST(PlannerDegradedDefault, CrossingConflictClears_ConfidenceRegion) {
  run_crossing_conflict(SizeLaw::confidence_region, kDefaultChoice);
}
TEST(PlannerDegradedDefault, CrossingConflictClears_LinearizedGaussian) {
  run_crossing_conflict(SizeLaw::linearized_gaussian, kDefaultChoice);
}

// The reason of a fail_safe degraded step says which plan was taken and what the check found.
TEST(PlannerDegradedDefault, ReasonNamesThePlanAndTheCheck) {
  const PlannerConfig c = config_for(SizeLaw::confidence_region, kDefaultChoice);
  {
    Planner planner = make_planner(c);
    const auto tp = vehicle_to_lane(3, Eigen::Vector4d(3.0, 15.0, 1.75, 0.0), 1.75, 0.9, c.horizon_steps, c.sample_time_s);
    const PlanResult r = planner.plan(EgoState{0.0, 20.0, 1.75, 0.0}, {tp});
    ASSERT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
    EXPECT_NE(r.reason.find("no fail-safe plan, least severe contact ("), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find("): TP id 3 candidate 0 at impact speed "), std::string::npos) << r.reason;
  }
  {
    Planner planner = make_planner(c);
    const auto tp = crossing_cyclist(5, Eigen::Vector4d(0.0, 0.0, 1.75 - 3.2, 4.0), 0.99, c.horizon_steps, c.sample_time_s);
    const PlanResult r = planner.plan(EgoState{0.0, 8.0, 1.75, 0.0}, {tp}, urban_reference());
    ASSERT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
    EXPECT_NE(r.reason.find("is contact-free over 1.6 s"), std::string::npos) << r.reason;
  }
}

// ---------------------------------------------------------------------------------------------
// DegradedChoice::soft_optimum (kept for A/B): its known unsafe answer to (a), which the default
// avoids. Observed (Release, first step, gaps 6/7/8 m, both laws): degraded_soft, winning guess
// lane_keeping, u0 = (5, -3.15..-3.89), i.e. a_x = ax_max through the cut-in vehicle; (b) and (c)
// give u0 = (5, 4). The soft problem's optimum itself is "drive through" (same u0 with the time
// limits lifted, with ipopt_every_guess, with slack_penalty 1e6, with the braking guess alone).
// ---------------------------------------------------------------------------------------------
TEST(PlannerDegradedSoft, AcceleratesIntoTheCutIn) {
  const PlannerConfig c = config_for(SizeLaw::confidence_region, kSoft);
  Planner planner = make_planner(c);
  const EgoState ev{0.0, 25.0, 5.25, 0.0};
  std::vector<TrafficParticipant> tps;
  tps.push_back(vehicle_to_lane(1, Eigen::Vector4d(6.0, 10.0, 6.2, -1.0), 5.25, 0.9, c.horizon_steps, c.sample_time_s));
  const PlanResult r = planner.plan(ev, tps, default_reference(c));
  ASSERT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_GT(r.u0(0), 0.0) << r.reason;
}


