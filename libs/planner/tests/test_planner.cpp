// Closed-loop behaviour of the planner through its public API.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <unistd.h>

#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/planner/prediction.hpp"
#include "bftsmpc/planner/size_law.hpp"
#include "test_config_env.hpp"

using namespace bftsmpc::planner;

namespace {

// The whole suite runs once per linear solver (test_config_env.hpp).
PlannerConfig base_config() { return test::config_from_env(); }

// Closed-loop behaviour must not depend on how loaded the machine is: lift the wall/CPU limits
// (they are tested on their own below).
PlannerConfig untimed_config() {
  PlannerConfig c = base_config();
  c.max_cpu_time_s = 10.0;
  c.step_time_budget_s = 10.0;
  return c;
}

Planner make_planner(const PlannerConfig& c) {
  auto p = Planner::create(c);
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  return std::move(p).value();
}

EgoState step(const EgoState& s, const Eigen::Vector2d& u, double t) {
  return {s.x_m + t * s.vx_mps + 0.5 * t * t * u(0), s.vx_mps + t * u(0), s.y_m + t * s.vy_mps + 0.5 * t * t * u(1),
          s.vy_mps + t * u(1)};
}

// A vehicle TP at constant speed in its lane; one keep-lane candidate (and optionally a change).
TrafficParticipant lane_vehicle(int id, const Eigen::Vector4d& state, const std::vector<double>& candidate_lanes,
                                double beta, int n, double t = 0.2) {
  TrafficParticipant tp;
  tp.id = id;
  tp.type = TpType::vehicle;
  tp.length_m = 5.0;
  tp.width_m = 2.0;
  for (double y : candidate_lanes) {
    TpCandidate c;
    c.prediction = predict_lane_candidate(state, TpType::vehicle, y, state(1), t, n);
    c.risk.beta = beta;
    tp.candidates.push_back(c);
  }
  return tp;
}

void expect_finite(const PlanResult& r, const PlannerConfig& c) {
  ASSERT_TRUE(r.u0.allFinite());
  EXPECT_GE(r.u0(0), c.ax_min_mps2 - 1e-9);
  EXPECT_LE(r.u0(0), c.ax_max_mps2 + 1e-9);
  EXPECT_GE(r.u0(1), c.ay_min_mps2 - 1e-9);
  EXPECT_LE(r.u0(1), c.ay_max_mps2 + 1e-9);
  EXPECT_EQ(r.inputs.size(), static_cast<size_t>(c.horizon_steps));
  EXPECT_EQ(r.states.size(), static_cast<size_t>(c.horizon_steps + 1));
  for (const auto& s : r.states) EXPECT_TRUE(s.as_vector().allFinite());
  EXPECT_TRUE(std::isfinite(r.cost));
}

// Ellipse function of the confidence-region law from the public size-law functions.
double ellipse_value(const PlannerConfig& c, const TrafficParticipant& tp, const TpCandidate& cand, int k,
                     const EgoState& ev) {
  const Eigen::Vector2d fp = footprint_semi_axes(c.ev_length_m, c.ev_width_m, tp.length_m, tp.width_m,
                                                 c.footprint_enclosing_factor);
  const Eigen::Vector2d ab = confidence_region_semi_axes(fp, std::min(cand.risk.beta, c.beta_cap),
                                                         cand.prediction.position_covariance_m2[k - 1]);
  const Eigen::Vector2d d = Eigen::Vector2d(ev.x_m, ev.y_m) - cand.prediction.positions_m[k - 1];
  return cand.risk.scale * (std::pow(d(0) / ab(0), 2) + std::pow(d(1) / ab(1), 2));
}

}  // namespace

TEST(Planner, NoTrafficConvergesToReferenceSpeedInLaneCentre) {
  for (Formulation f : {Formulation::single_shooting, Formulation::multiple_shooting}) {
    PlannerConfig c = untimed_config();
    c.formulation = f;
    Planner planner = make_planner(c);
    EgoState s{0.0, 22.0, 3.2, 0.0};
    for (int i = 0; i < 150; ++i) {
      const PlanResult r = planner.plan(s, {});
      ASSERT_EQ(r.status, PlanStatus::optimal) << to_string(f) << " step " << i << ": " << r.reason;
      expect_finite(r, c);
      s = step(s, r.u0, c.sample_time_s);
    }
    EXPECT_NEAR(s.vx_mps, c.v_ref_mps, 0.05) << to_string(f);
    EXPECT_NEAR(s.y_m, c.lane_centre_y_m, 0.01) << to_string(f);
    EXPECT_NEAR(s.vy_mps, 0.0, 0.01) << to_string(f);
  }
}

TEST(Planner, FormulationsReachTheSameOptimum) {
  PlannerConfig c = untimed_config();
  c.initial_guesses = {InitialGuess::lane_keeping};
  c.tolerance = 1e-9;
  const EgoState s{0.0, 27.0, 1.75, 0.0};
  const auto tp = lane_vehicle(1, Eigen::Vector4d(22.0, 20.0, 1.75, 0.0), {1.75}, 0.85, c.horizon_steps);
  c.formulation = Formulation::single_shooting;
  Planner ss = make_planner(c);
  c.formulation = Formulation::multiple_shooting;
  Planner ms = make_planner(c);
  const PlanResult a = ss.plan(s, {tp});
  const PlanResult b = ms.plan(s, {tp});
  ASSERT_EQ(a.status, PlanStatus::optimal) << a.reason;
  ASSERT_EQ(b.status, PlanStatus::optimal) << b.reason;
  EXPECT_NEAR(a.cost, b.cost, 1e-5 * a.cost);
  EXPECT_NEAR((a.u0 - b.u0).norm(), 0.0, 1e-4);
}

// Single-lane road, slower vehicle ahead: the EV must follow it and the ellipse binds.
TEST(Planner, BindingEllipseIsRespected) {
  for (SizeLaw law : {SizeLaw::confidence_region, SizeLaw::linearized_gaussian}) {
    PlannerConfig c = untimed_config();
    c.size_law = law;
    c.lane_centres_m = {1.75};
    c.y_min_m = 1.5;
    c.y_max_m = 2.0;
    Planner planner = make_planner(c);
    EgoState s{0.0, 25.0, 1.75, 0.0};
    Eigen::Vector4d tp_state(30.0, 20.0, 1.75, 0.0);
    double min_value = 1e9;
    int optimal = 0;
    for (int i = 0; i < 100; ++i) {
      const auto tp = lane_vehicle(1, tp_state, {1.75}, 0.9, c.horizon_steps);
      const PlanResult r = planner.plan(s, {tp});
      // Ipopt sometimes stops at its "acceptable" level while the constraint becomes active;
      // the plan must still meet the constraint.
      ASSERT_TRUE(r.status == PlanStatus::optimal || r.status == PlanStatus::degraded_acceptable)
          << to_string(law) << " step " << i << ": " << to_string(r.status) << " " << r.reason;
      optimal += r.status == PlanStatus::optimal;
      expect_finite(r, c);
      EXPECT_LE(r.max_violation, c.violation_tolerance);
      if (law == SizeLaw::confidence_region) {
        for (int k = 1; k <= c.horizon_steps; ++k) {
          const double v = ellipse_value(c, tp, tp.candidates[0], k, r.states[k]);
          EXPECT_GE(v, 1.0 - c.violation_tolerance) << "step " << i << " k " << k;
          min_value = std::min(min_value, v);
        }
      } else {
        const Eigen::Vector2d fp = footprint_semi_axes(5, 2, 5, 2, std::sqrt(2.0));
        const Eigen::Matrix2d a0 = Eigen::Vector2d(1 / (fp(0) * fp(0)), 1 / (fp(1) * fp(1))).asDiagonal();
        for (int k = 1; k <= c.horizon_steps; ++k) {
          const Eigen::Vector2d d = Eigen::Vector2d(r.states[k].x_m, r.states[k].y_m) - tp.candidates[0].prediction.positions_m[k - 1];
          const auto t = linearized_gaussian_terms(a0, d, tp.candidates[0].prediction.position_covariance_m2[k - 1], 0.9, true);
          EXPECT_GE(t.g - t.margin, -c.violation_tolerance) << "step " << i << " k " << k;
          min_value = std::min(min_value, 1.0 + t.g - t.margin);
        }
      }
      s = step(s, r.u0, c.sample_time_s);
      tp_state(0) += 0.2 * tp_state(1);
    }
    EXPECT_GE(optimal, 90) << to_string(law);
    EXPECT_LT(min_value, 1.0 + 0.02) << to_string(law) << ": the constraint never became active";
    EXPECT_NEAR(s.vx_mps, 20.0, 0.5) << to_string(law) << ": the EV should follow at the TP's speed";
    EXPECT_LT(s.x_m, tp_state(0) - 5.0);
  }
}

// Linearised law, an unlikely candidate (beta = 0.2) closing in ahead on a single lane: the unfloored
// margin Phi^-1(0.2) spread < 0 lets the plan enter the candidate's nominal footprint ellipse
// (g < 0); with linearized_keep_footprint (the default) no planned state is inside it.
TEST(Planner, LinearizedLawKeepsUnlikelyCandidatesFootprintClear) {
  const Eigen::Vector2d fp = footprint_semi_axes(5, 2, 5, 2, std::sqrt(2.0));
  const Eigen::Matrix2d a0 = Eigen::Vector2d(1 / (fp(0) * fp(0)), 1 / (fp(1) * fp(1))).asDiagonal();
  auto min_g = [&](const PlanResult& r, const TrafficParticipant& tp, int n) {
    double g = 1e9;
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector2d d = Eigen::Vector2d(r.states[k].x_m, r.states[k].y_m) - tp.candidates[0].prediction.positions_m[k - 1];
      g = std::min(g, d.dot(a0 * d) - 1.0);
    }
    return g;
  };
  for (bool keep : {false, true}) {
    PlannerConfig c = untimed_config();
    EXPECT_TRUE(c.linearized_keep_footprint);  // the default
    c.size_law = SizeLaw::linearized_gaussian;
    c.linearized_keep_footprint = keep;
    c.lane_centres_m = {1.75};
    c.y_min_m = 1.5;
    c.y_max_m = 2.0;
    Planner planner = make_planner(c);
    const EgoState s{0.0, 25.0, 1.75, 0.0};
    const auto tp = lane_vehicle(1, Eigen::Vector4d(16.0, 20.0, 1.75, 0.0), {1.75}, 0.2, c.horizon_steps);
    const PlanResult r = planner.plan(s, {tp});
    ASSERT_TRUE(r.status == PlanStatus::optimal || r.status == PlanStatus::degraded_acceptable)
        << "keep=" << keep << ": " << to_string(r.status) << " " << r.reason;
    EXPECT_LE(r.max_violation, c.violation_tolerance);  // the plan meets its (beta = 0.2) constraint
    const double g = min_g(r, tp, c.horizon_steps);
    // Measured: min g = -0.167 (a_x0 = +1.59 m/s^2) without the floor, 0.000 (a_x0 = +0.76) with it.
    if (keep)
      EXPECT_GE(g, -c.violation_tolerance) << "a planned state is inside the footprint";
    else
      EXPECT_LT(g, -0.1) << "the unfloored law should admit entering the footprint here";
  }
}

// The paper's highway situation: slower TP ahead in the right lane, middle lane free.
TEST(Planner, OvertakesSlowerVehicleWhenAdjacentLaneIsFree) {
  PlannerConfig c = untimed_config();  // 3 lanes at 1.75, 5.25, 8.75; v_ref 30
  Planner planner = make_planner(c);
  EgoState s{0.0, 30.0, 1.75, 0.0};
  Eigen::Vector4d tp_state(25.0, 20.0, 1.75, 0.0);
  int optimal = 0;
  for (int i = 0; i < 75; ++i) {  // 15 s
    const auto tp = lane_vehicle(1, tp_state, {1.75}, 0.85, c.horizon_steps);
    const PlanResult r = planner.plan(s, {tp});
    expect_finite(r, c);
    optimal += r.status == PlanStatus::optimal;
    // Never inside the bare collision rectangle of the TP.
    const bool overlap_x = std::abs(s.x_m - tp_state(0)) < 5.0;
    const bool overlap_y = std::abs(s.y_m - tp_state(2)) < 2.0;
    EXPECT_FALSE(overlap_x && overlap_y) << "collision at step " << i;
    s = step(s, r.u0, c.sample_time_s);
    tp_state(0) += 0.2 * tp_state(1);
  }
  EXPECT_EQ(optimal, 75);
  EXPECT_GT(s.x_m, tp_state(0) + 10.0) << "the EV did not overtake (EV x=" << s.x_m << ", TP x=" << tp_state(0) << ")";
  EXPECT_GT(s.vx_mps, 27.0);
}

TEST(Planner, OverlappingStartGivesDegradedFiniteCommand) {
  PlannerConfig c = base_config();
  Planner planner = make_planner(c);
  const EgoState s{0.0, 25.0, 1.75, 0.0};
  // TP right beside/onto the EV, same speed: k = 1 cannot be outside its ellipse.
  const auto tp = lane_vehicle(3, Eigen::Vector4d(1.0, 25.0, 2.0, 0.0), {2.0}, 0.9, c.horizon_steps);
  const PlanResult r = planner.plan(s, {tp});
  expect_finite(r, c);
  EXPECT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_GT(r.max_violation, c.violation_tolerance);
  EXPECT_NE(r.reason.find("TP id 3"), std::string::npos) << r.reason;
}

TEST(Planner, StartOutsideStateBoundsGivesDegradedFiniteCommand) {
  PlannerConfig c = base_config();
  Planner planner = make_planner(c);
  const EgoState s{0.0, 48.0, 0.2, -2.9};  // too fast, off the road, drifting out
  const PlanResult r = planner.plan(s, {});
  expect_finite(r, c);
  EXPECT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_NE(r.reason.find("vx_mps=48"), std::string::npos) << r.reason;
  EXPECT_LT(r.u0(0), 0.0);  // slowing down
  EXPECT_GT(r.u0(1), 0.0);  // steering back onto the road
}

TEST(Planner, InvalidInputGivesFallbackBrakeNamingTheValue) {
  PlannerConfig c = base_config();
  Planner planner = make_planner(c);
  const PlanResult r = planner.plan(EgoState{0.0, std::nan(""), 1.75, 0.0}, {});
  expect_finite(r, c);
  EXPECT_EQ(r.status, PlanStatus::fallback_brake);
  EXPECT_NE(r.reason.find("vx_mps=nan"), std::string::npos) << r.reason;

  auto tp = lane_vehicle(9, Eigen::Vector4d(30.0, 20.0, 1.75, 0.0), {1.75}, 0.9, 4);  // too short
  const PlanResult r2 = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp});
  expect_finite(r2, c);
  EXPECT_EQ(r2.status, PlanStatus::fallback_brake);
  EXPECT_NE(r2.reason.find("TP id 9"), std::string::npos) << r2.reason;
  EXPECT_LT(r2.u0(0), 0.0);

  auto tp3 = lane_vehicle(4, Eigen::Vector4d(30.0, 20.0, 1.75, 0.0), {1.75}, 1.5, 8);
  const PlanResult r3 = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp3});
  EXPECT_EQ(r3.status, PlanStatus::fallback_brake);
  EXPECT_NE(r3.reason.find("beta=1.5"), std::string::npos) << r3.reason;
}

TEST(Planner, InactiveCandidatesAreDropped) {
  PlannerConfig c = base_config();
  Planner planner = make_planner(c);
  auto tp = lane_vehicle(1, Eigen::Vector4d(12.0, 25.0, 1.75, 0.0), {1.75, 5.25}, 0.85, c.horizon_steps);
  const PlanResult all = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp});
  planner.reset();
  tp.candidates[1].risk.active = false;
  const PlanResult one = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp});
  EXPECT_LT(one.constraint_rows, all.constraint_rows);
  tp.candidates[0].risk.active = false;
  planner.reset();
  const PlanResult none = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp});
  EXPECT_EQ(none.constraint_rows, 0);
}

TEST(Planner, PruningDoesNotChangeThePlan) {
  PlannerConfig c = untimed_config();
  c.initial_guesses = {InitialGuess::lane_keeping, InitialGuess::swing_left};
  std::vector<TrafficParticipant> tps;
  tps.push_back(lane_vehicle(1, Eigen::Vector4d(25.0, 20.0, 1.75, 0.0), {1.75, 5.25}, 0.85, c.horizon_steps));
  tps.push_back(lane_vehicle(2, Eigen::Vector4d(200.0, 20.0, 5.25, 0.0), {5.25}, 0.85, c.horizon_steps));  // far ahead
  tps.push_back(lane_vehicle(3, Eigen::Vector4d(-150.0, 25.0, 8.75, 0.0), {8.75}, 0.85, c.horizon_steps));  // far behind
  Planner pruned = make_planner(c);
  c.prune_unreachable = false;
  Planner full = make_planner(c);
  const EgoState s{0.0, 28.0, 1.75, 0.0};
  const PlanResult a = pruned.plan(s, tps);
  const PlanResult b = full.plan(s, tps);
  EXPECT_LT(a.constraint_rows, b.constraint_rows);
  EXPECT_EQ(a.status, b.status);
  EXPECT_NEAR(a.cost, b.cost, 1e-4 * (1.0 + b.cost));
  EXPECT_NEAR((a.u0 - b.u0).norm(), 0.0, 1e-3);
}

TEST(Planner, ConcurrentPlannersAreSerialisedAndAgree) {
  PlannerConfig c = base_config();
  // Ipopt's max_cpu_time counts the whole process's CPU time, which grows faster while the other
  // thread works outside the solver lock: lift it so both runs take the same iterations.
  c.max_cpu_time_s = 100.0;
  c.step_time_budget_s = 100.0;  // the wall-time budget would make results depend on the wait
  const auto tp = lane_vehicle(1, Eigen::Vector4d(25.0, 20.0, 1.75, 0.0), {1.75, 5.25}, 0.85, c.horizon_steps);
  auto run = [&](std::vector<double>* out) {
    Planner p = make_planner(c);
    EgoState s{0.0, 28.0, 1.75, 0.0};
    for (int i = 0; i < 30; ++i) {
      const PlanResult r = p.plan(s, {tp});
      out->push_back(r.u0(0));
      out->push_back(r.u0(1));
      s = step(s, r.u0, c.sample_time_s);
    }
  };
  std::vector<double> a, b, ref;
  run(&ref);
  std::thread t1(run, &a), t2(run, &b);
  t1.join();
  t2.join();
  ASSERT_EQ(a.size(), ref.size());
  for (size_t i = 0; i < ref.size(); ++i) {
    EXPECT_NEAR(a[i], ref[i], 1e-5);  // solver tolerance: MUMPS/Ipopt state may differ in the last digits
    EXPECT_NEAR(b[i], ref[i], 1e-5);
  }
}

TEST(Planner, TinyTimeBudgetStillSolvesOnceAndCommands) {
  PlannerConfig c = base_config();
  c.step_time_budget_s = 1e-9;
  Planner planner = make_planner(c);
  const auto tp = lane_vehicle(1, Eigen::Vector4d(25.0, 20.0, 1.75, 0.0), {1.75, 5.25}, 0.85, c.horizon_steps);
  const PlanResult r = planner.plan(EgoState{0.0, 28.0, 1.75, 0.0}, {tp});
  expect_finite(r, c);
  EXPECT_EQ(r.guesses_solved, 1);
  EXPECT_NE(r.status, PlanStatus::fallback_brake) << r.reason;
}

TEST(Planner, BetaCapKeepsCertainCandidateFeasible) {
  // Feasibility under the cap is under test, not speed: at load 20 the 0.1 s step deadline cut
  // the MUMPS twin's first solve.
  PlannerConfig c = untimed_config();
  Planner planner = make_planner(c);
  const auto tp = lane_vehicle(1, Eigen::Vector4d(40.0, 20.0, 1.75, 0.0), {1.75}, 1.0, c.horizon_steps);
  const PlanResult r = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp});
  expect_finite(r, c);
  EXPECT_EQ(r.status, PlanStatus::optimal) << r.reason;
}

// Both linear solvers solve the same KKT systems: same optimum (single and multiple shooting,
// the latter factorised in the quasi-definite mode, at the paper's N = 8 and at N = 25 (5 s), a
// binding ellipse so that the collision rows and their slacks are in the KKT matrix).
TEST(Planner, LinearSolversReachTheSameOptimum) {
  for (const auto& [f, n] : {std::pair{Formulation::single_shooting, 8}, std::pair{Formulation::multiple_shooting, 8},
                             std::pair{Formulation::single_shooting, 25}, std::pair{Formulation::multiple_shooting, 25}}) {
    SCOPED_TRACE(std::string(to_string(f)) + " N=" + std::to_string(n));
    PlannerConfig c = untimed_config();
    c.initial_guesses = {InitialGuess::lane_keeping};
    c.tolerance = 1e-9;
    c.formulation = f;
    c.horizon_steps = n;
    const EgoState s{0.0, 27.0, 1.75, 0.0};
    const auto tp = lane_vehicle(1, Eigen::Vector4d(22.0, 20.0, 1.75, 0.0), {1.75}, 0.85, c.horizon_steps);
    c.linear_solver = LinearSolver::mumps;
    Planner with_mumps = make_planner(c);
    c.linear_solver = LinearSolver::eigen_ldlt;
    Planner with_ldlt = make_planner(c);
    EXPECT_EQ(with_mumps.linear_solver(), LinearSolver::mumps);
    EXPECT_EQ(with_ldlt.linear_solver(), LinearSolver::eigen_ldlt);  // this binary links libpardiso.so
    const PlanResult a = with_mumps.plan(s, {tp});
    const PlanResult b = with_ldlt.plan(s, {tp});
    ASSERT_EQ(a.status, PlanStatus::optimal) << to_string(f) << ": " << a.reason;
    ASSERT_EQ(b.status, PlanStatus::optimal) << to_string(f) << ": " << b.reason;
    EXPECT_NEAR(a.cost, b.cost, 1e-6 * a.cost) << to_string(f);
    EXPECT_NEAR((a.u0 - b.u0).norm(), 0.0, 1e-5) << to_string(f);
    ASSERT_EQ(a.inputs.size(), b.inputs.size());
    for (size_t k = 0; k < a.inputs.size(); ++k) EXPECT_LT((a.inputs[k] - b.inputs[k]).norm(), 1e-4) << "k = " << k;
    EXPECT_GT(a.constraint_rows, 0);
  }
}

// An ipopt.opt in the working directory must not change the planner (IpoptApplication would read
// it with the default Initialize()). The file names a solver that does not exist here and
// max_iter 0, so reading it would make every solve fail.
TEST(Planner, IpoptOptionsFileIsIgnored) {
  const auto old_cwd = std::filesystem::current_path();
  const auto dir = std::filesystem::temp_directory_path() / ("bftsmpc_ipopt_opt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "ipopt.opt") << "linear_solver ma27\nmax_iter 0\n"; }
  std::filesystem::current_path(dir);
  PlannerConfig c = untimed_config();
  Planner planner = make_planner(c);
  const auto tp = lane_vehicle(1, Eigen::Vector4d(40.0, 20.0, 1.75, 0.0), {1.75}, 0.85, c.horizon_steps);
  const PlanResult r = planner.plan(EgoState{0.0, 25.0, 1.75, 0.0}, {tp});
  std::filesystem::current_path(old_cwd);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(r.status, PlanStatus::optimal) << r.reason;
  EXPECT_GT(r.iterations, 0);
}

TEST(EmergencyBrakeInput, FullBrakingTowardsVxMinWithLateralDamping) {
  bftsmpc::planner::PlannerConfig cfg;  // ax in [-9, 5], ay in [-4, 4], vx_min 0, T = 0.2 s
  const auto u = bftsmpc::planner::emergency_brake_input(cfg, {10.0, 27.0, 1.75, 0.5});
  EXPECT_EQ(u(0), -9.0);
  EXPECT_EQ(u(1), -1.0);
  // Slow: only what stops it within one step; stopped: no braking; lateral damping is clamped.
  const auto slow = bftsmpc::planner::emergency_brake_input(cfg, {0.0, 1.0, 1.75, -3.0});
  EXPECT_DOUBLE_EQ(slow(0), -5.0);
  EXPECT_EQ(slow(1), 4.0);
  const auto stopped = bftsmpc::planner::emergency_brake_input(cfg, {0.0, 0.0, 1.75, 0.0});
  EXPECT_EQ(stopped(0), 0.0);
  const auto nan = bftsmpc::planner::emergency_brake_input(cfg, {0.0, std::nan(""), 1.75, std::nan("")});
  EXPECT_EQ(nan(0), 0.0);
  EXPECT_EQ(nan(1), 0.0);
}
