// IpoptSolver keeps Ipopt's algorithm across solves (ReOptimizeTNLP, docs/planner.md "Step
// time"): a re-solve of another problem must give what a freshly built solver gives, and Ipopt's
// time limit must not count from the application's first solve.
#include <gtest/gtest.h>

#include <chrono>

#include "ipopt_adapter.hpp"
#include "ocp.hpp"
#include "test_config_env.hpp"

using namespace bftsmpc::planner;
using namespace bftsmpc::planner::internal;

namespace {

// The highway EV at 27 m/s with `ahead` collision rows of a vehicle 30 m ahead in its lane,
// one per step from k = 1 (the problem's structure changes with `ahead`).
OcpData highway_problem(int n, int ahead, double gap_m) {
  OcpData d;
  d.n = n;
  d.t = 0.2;
  d.xi0 = Eigen::Vector4d(0.0, 27.0, 1.75, 0.0);
  d.ref = Eigen::Vector4d(0.0, 30.0, 1.75, 0.0);
  d.q = Eigen::Vector4d(0.0, 1.0, 1.0, 1.0);
  d.p = d.q;
  d.r = Eigen::Vector2d(1.0, 1.0);
  d.s = Eigen::Vector2d(1.0, 1.0);
  d.u_lo = Eigen::Vector2d(-9.0, -4.0);
  d.u_hi = Eigen::Vector2d(5.0, 4.0);
  d.state_lo.assign(static_cast<size_t>(n), Eigen::Vector3d(0.0, 0.5, -3.0));
  d.state_hi.assign(static_cast<size_t>(n), Eigen::Vector3d(40.0, 9.0, 3.0));
  d.slack_penalty = 1e4;
  for (int k = 1; k <= ahead && k <= n; ++k) {
    CollisionRow row;
    row.k = k;
    row.mu = Eigen::Vector2d(gap_m + 20.0 * 0.2 * k, 1.75);
    row.a = Eigen::Vector2d(1.0 / (8.0 * 8.0), 1.0 / (2.5 * 2.5)).asDiagonal();
    row.tp_id = 1;
    d.rows.push_back(row);
  }
  return d;
}

PlannerConfig config_for(int n) {
  PlannerConfig c = bftsmpc::planner::test::config_from_env();
  c.horizon_steps = n;
  c.max_cpu_time_s = 10.0;
  return c;
}

std::vector<double> start_of(const Ocp& ocp, int n) {
  std::vector<double> z(static_cast<size_t>(ocp.n_vars()));
  ocp.initial_point(std::vector<Eigen::Vector2d>(static_cast<size_t>(n), Eigen::Vector2d(0.5, 0.0)), z.data());
  return z;
}

void expect_same(const SolveResult& a, const SolveResult& b) {
  EXPECT_EQ(a.ipopt_status, b.ipopt_status);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.z, b.z);  // bit for bit
  EXPECT_EQ(a.duals.lambda, b.duals.lambda);
}

void resolve_matches_fresh(Formulation form) {
  const int n = 8;
  const PlannerConfig cfg = config_for(n);
  const OcpData d1 = highway_problem(n, 3, 30.0), d2 = highway_problem(n, 6, 24.0);  // other rows, other sizes
  const auto first = make_ocp(d1, form);  // an Ocp refers to its data
  const auto second = make_ocp(d2, form);
  ASSERT_NE(first->n_cons(), second->n_cons());
  const auto z1 = start_of(*first, n), z2 = start_of(*second, n);
  auto lock = lock_process_solver();

  IpoptSolver fresh_cold(cfg), fresh_warm(cfg);
  const SolveResult ref_cold = fresh_cold.solve(*second, z2, nullptr, false, cfg.max_cpu_time_s);
  ASSERT_EQ(ref_cold.outcome, SolveOutcome::success) << ref_cold.ipopt_status;
  const SolveResult ref_warm = fresh_warm.solve(*second, z2, &ref_cold.duals, false, cfg.max_cpu_time_s, 1e-2);
  ASSERT_EQ(ref_warm.outcome, SolveOutcome::success) << ref_warm.ipopt_status;

  // The same solves by a solver that has solved another problem, cold and warm, before.
  IpoptSolver reused(cfg);
  const SolveResult a = reused.solve(*first, z1, nullptr, false, cfg.max_cpu_time_s);
  ASSERT_EQ(a.outcome, SolveOutcome::success) << a.ipopt_status;
  ASSERT_EQ(reused.solve(*first, z1, &a.duals, false, cfg.max_cpu_time_s, 1e-2).outcome, SolveOutcome::success);
  expect_same(reused.solve(*second, z2, nullptr, false, cfg.max_cpu_time_s), ref_cold);
  expect_same(reused.solve(*second, z2, &ref_cold.duals, false, cfg.max_cpu_time_s, 1e-2), ref_warm);
}

}  // namespace

TEST(IpoptReuse, ResolveOfAnotherProblemMatchesAFreshSolverSingleShooting) {
  resolve_matches_fresh(Formulation::single_shooting);
}

TEST(IpoptReuse, ResolveOfAnotherProblemMatchesAFreshSolverMultipleShooting) {
  resolve_matches_fresh(Formulation::multiple_shooting);
}

// Ipopt measures max_cpu_time from the moment the application first solved; the solver shifts
// the limit so that it counts from this solve. Solve again and again until three limits' worth
// of time has passed since the first solve: the last solve must still iterate and converge.
TEST(IpoptReuse, TimeLimitCountsFromTheSolveNotFromTheFirstSolve) {
  const int n = 8;
  PlannerConfig cfg = config_for(n);
  cfg.max_cpu_time_s = 0.5;  // generous: one solve takes ~1 ms, even a loaded machine stays far below
  const OcpData d = highway_problem(n, 4, 30.0);
  const auto ocp = make_ocp(d, Formulation::single_shooting);
  const auto z0 = start_of(*ocp, n);
  auto lock = lock_process_solver();
  IpoptSolver solver(cfg);
  const auto t0 = std::chrono::steady_clock::now();
  const auto until = t0 + std::chrono::duration<double>(3.0 * cfg.max_cpu_time_s);
  SolveResult r;
  int solves = 0;
  do {
    r = solver.solve(*ocp, z0, nullptr, false, cfg.max_cpu_time_s);
    ++solves;
    ASSERT_EQ(r.outcome, SolveOutcome::success) << "solve " << solves << ": " << r.ipopt_status;
  } while (std::chrono::steady_clock::now() < until && solves < 1'000'000);
  EXPECT_GT(r.iterations, 0);
  EXPECT_GE(std::chrono::steady_clock::now(), until) << "the loop must outlast the limit";
}
