// The step deadline inside Ipopt (PlannerConfig::deadline_in_solver, docs/planner.md "Step
// deadline"), made to fire deterministically by a clock that advances a fixed amount per read.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>

#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/planner/prediction.hpp"
#include "test_config_env.hpp"

using namespace bftsmpc::planner;

namespace {

// Every read returns the current time, then advances it by step_ns: the planner's and Ipopt's
// reads (one per Ipopt iteration in intermediate_callback) each cost step_ns of "time", so the
// deadline falls on a known read. Counts the reads at or past a watched time.
class StepClock final : public bftsmpc::Clock {
 public:
  int64_t now_ns() const override {
    const int64_t t = t_.fetch_add(step_ns_.load());
    if (t >= watch_ns_.load()) reads_past_.fetch_add(1);
    return t;
  }
  void set_step_ns(int64_t s) { step_ns_ = s; }
  // Starts counting the reads at or past the given time, measured from the next read.
  void watch_from_next_read(int64_t offset_ns) {
    watch_ns_ = t_.load() + offset_ns;
    reads_past_ = 0;
  }
  int reads_past() const { return reads_past_.load(); }

 private:
  mutable std::atomic<int64_t> t_{0};
  std::atomic<int64_t> step_ns_{0};
  std::atomic<int64_t> watch_ns_{INT64_MAX};
  mutable std::atomic<int> reads_past_{0};
};

constexpr int64_t kMs = 1'000'000;

// Ipopt's own limits far away, so only the injected clock can stop a solve.
PlannerConfig rt_config() {
  PlannerConfig c = bftsmpc::planner::test::config_from_env();
  c.max_cpu_time_s = 10.0;
  c.step_time_budget_s = 60.0;
  return c;
}

Planner make_planner(const PlannerConfig& c, const bftsmpc::Clock* clock) {
  auto p = Planner::create(c, clock);
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  return std::move(p).value();
}

TrafficParticipant lane_vehicle(int id, const Eigen::Vector4d& state, const std::vector<double>& lanes, int n) {
  TrafficParticipant tp;
  tp.id = id;
  for (double y : lanes) {
    TpCandidate c;
    c.prediction = predict_lane_candidate(state, TpType::vehicle, y, state(1), 0.2, n);
    c.risk.beta = 0.85;
    tp.candidates.push_back(c);
  }
  return tp;
}

// The paper's highway: slower TP ahead in the EV's lane that may change left, a faster one in
// the left lane behind.
std::vector<TrafficParticipant> highway(double t_s, int n) {
  return {lane_vehicle(1, Eigen::Vector4d(25.0 + 20.0 * t_s, 20.0, 1.75, 0.0), {1.75, 5.25}, n),
          lane_vehicle(2, Eigen::Vector4d(5.0 + 27.0 * t_s, 27.0, 8.75, 0.0), {8.75}, n)};
}

EgoState advance(const EgoState& s, const Eigen::Vector2d& u, double t) {
  return {s.x_m + t * s.vx_mps + 0.5 * t * t * u(0), s.vx_mps + t * u(0), s.y_m + t * s.vy_mps + 0.5 * t * t * u(1),
          s.vy_mps + t * u(1)};
}

// A deadline plan must be safe to send: inputs within bounds, states the exact rollout of the
// inputs from the ego state (whatever the formulation), every number finite.
void expect_sendable(const PlanResult& r, const PlannerConfig& c, const EgoState& ego) {
  ASSERT_EQ(r.inputs.size(), static_cast<size_t>(c.horizon_steps));
  ASSERT_EQ(r.states.size(), static_cast<size_t>(c.horizon_steps + 1));
  EXPECT_EQ(r.u0, r.inputs.front());
  EgoState s = ego;
  EXPECT_EQ(r.states.front().as_vector(), ego.as_vector());
  for (int k = 0; k < c.horizon_steps; ++k) {
    const Eigen::Vector2d& u = r.inputs[static_cast<size_t>(k)];
    ASSERT_TRUE(u.allFinite());
    EXPECT_GE(u(0), c.ax_min_mps2);
    EXPECT_LE(u(0), c.ax_max_mps2);
    EXPECT_GE(u(1), c.ay_min_mps2);
    EXPECT_LE(u(1), c.ay_max_mps2);
    s = advance(s, u, c.sample_time_s);
    const Eigen::Vector4d planned = r.states[static_cast<size_t>(k + 1)].as_vector();
    EXPECT_LT((planned - s.as_vector()).cwiseAbs().maxCoeff(), 1e-9) << "step " << k + 1 << ": the plan's states are "
                                                                      << "not the rollout of its inputs";
  }
  EXPECT_TRUE(std::isfinite(r.cost));
}

// A first step (no shifted guess): one cold Ipopt solve from the best probed basin, which takes
// well over 3 iterations. Reads: plan() start (t = 0), then one per iteration: iteration i reads
// 1 + i ms. A 3.5 ms budget is reached by iteration 3's read.
void expect_stop_at_iteration_3(Formulation form) {
  PlannerConfig c = rt_config();
  c.formulation = form;
  const EgoState ego{0.0, 28.0, 1.75, 0.0};
  {
    bftsmpc::ManualClock frozen;
    Planner untimed = make_planner(c, &frozen);
    const PlanResult free_run = untimed.plan(ego, highway(0.0, c.horizon_steps));
    ASSERT_FALSE(free_run.deadline_hit);
    ASSERT_GT(free_run.iterations_total, 3) << "the test needs a solve longer than the deadline";
  }
  c.step_time_budget_s = 3.5e-3;
  StepClock clock;
  clock.set_step_ns(kMs);
  Planner planner = make_planner(c, &clock);
  clock.watch_from_next_read(static_cast<int64_t>(3.5 * kMs));
  const PlanResult r = planner.plan(ego, highway(0.0, c.horizon_steps));
  EXPECT_TRUE(r.deadline_hit);
  EXPECT_EQ(r.guesses_solved, 1);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(r.iterations_total, 3);
  // Past the deadline: the read that stopped Ipopt and plan()'s closing read, nothing else (no
  // further Ipopt iteration, no further solve).
  EXPECT_EQ(clock.reads_past(), 2);
  EXPECT_NE(r.status, PlanStatus::optimal);
  EXPECT_NE(r.status, PlanStatus::fallback_brake) << r.reason;
  EXPECT_EQ(r.reason.rfind("step deadline hit: Ipopt stopped at iteration 3 of the solve from guess ", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find("4 ms into the step (step_time_budget_s=0.0035)"), std::string::npos) << r.reason;
  if (r.status == PlanStatus::degraded_acceptable)
    EXPECT_LE(r.max_violation, c.violation_tolerance);
  else
    EXPECT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_DOUBLE_EQ(r.solve_ms, 5.0);  // the closing read
  expect_sendable(r, c, ego);
}

TEST(StepDeadline, StopsSingleShootingSolveAtTheDeadlineIteration) {
  expect_stop_at_iteration_3(Formulation::single_shooting);
}

TEST(StepDeadline, StopsMultipleShootingSolveAndRollsTheInputsOut) {
  expect_stop_at_iteration_3(Formulation::multiple_shooting);
}

// Warm steps: the shifted solve is stopped; its starting point (the shifted plan, iterate 0)
// already meets the constraints on this free road, so the step gets a feasible iterate.
TEST(StepDeadline, WarmStepTakesTheBestFeasibleIterate) {
  PlannerConfig c = rt_config();
  c.step_time_budget_s = 1.5e-3;  // reads: start 0, iteration 0 at 1, iteration 1 at 2 ms
  StepClock clock;  // step 0 at first: time stands still, the deadline cannot bind
  Planner planner = make_planner(c, &clock);
  EgoState ego{0.0, 28.0, 1.75, 0.0};
  for (int i = 0; i < 5; ++i) {
    const PlanResult r = planner.plan(ego, {});
    ASSERT_FALSE(r.deadline_hit);
    ego = advance(ego, r.u0, c.sample_time_s);
  }
  clock.set_step_ns(kMs);
  clock.watch_from_next_read(static_cast<int64_t>(1.5 * kMs));
  const PlanResult r = planner.plan(ego, {});
  EXPECT_TRUE(r.deadline_hit);
  EXPECT_EQ(r.iterations_total, 1);
  EXPECT_EQ(clock.reads_past(), 2);
  EXPECT_EQ(r.winning_guess, InitialGuess::shifted);
  EXPECT_EQ(r.status, PlanStatus::degraded_acceptable) << r.reason;
  EXPECT_NE(r.reason.find("; plan: iterate "), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("of that solve (meets the constraints)"), std::string::npos) << r.reason;
  expect_sendable(r, c, ego);
}

// The deadline already passed when the first solve reaches its first iteration: the step still
// commands a plan from Ipopt's starting point, not the fallback.
TEST(StepDeadline, DeadlineAtTheFirstIterationStillGivesAPlan) {
  PlannerConfig c = rt_config();
  c.step_time_budget_s = 0.5e-3;  // reads: start 0, iteration 0 at 1 ms
  StepClock clock;
  clock.set_step_ns(kMs);
  Planner planner = make_planner(c, &clock);
  const EgoState ego{0.0, 28.0, 1.75, 0.0};
  const PlanResult r = planner.plan(ego, highway(0.0, c.horizon_steps));
  EXPECT_TRUE(r.deadline_hit);
  EXPECT_EQ(r.iterations_total, 0);
  EXPECT_EQ(r.guesses_solved, 1);
  EXPECT_NE(r.status, PlanStatus::fallback_brake) << r.reason;
  EXPECT_EQ(r.reason.rfind("step deadline hit: Ipopt stopped at iteration 0 ", 0), 0u) << r.reason;
  expect_sendable(r, c, ego);
}

// No plan can meet the collision constraints (a TP beside the EV) and the deadline stops the
// solve: the degraded choice runs over the stopped solve's current iterate and the evasive
// manoeuvres; the reason starts with the deadline and names the constraint.
TEST(StepDeadline, DegradedStepUnderTheDeadlineIsStillChosenAndExplained) {
  PlannerConfig c = rt_config();
  c.step_time_budget_s = 2.5e-3;  // reads: start 0, iteration i at 1 + i ms: stops at iteration 2
  StepClock clock;
  clock.set_step_ns(kMs);
  Planner planner = make_planner(c, &clock);
  const EgoState ego{0.0, 25.0, 1.75, 0.0};
  const TrafficParticipant tp = lane_vehicle(3, Eigen::Vector4d(1.0, 25.0, 2.0, 0.0), {2.0}, c.horizon_steps);
  clock.watch_from_next_read(static_cast<int64_t>(2.5 * kMs));
  const PlanResult r = planner.plan(ego, {tp});
  EXPECT_TRUE(r.deadline_hit);
  EXPECT_EQ(r.iterations_total, 2);
  EXPECT_EQ(clock.reads_past(), 2);
  EXPECT_EQ(r.status, PlanStatus::degraded_soft) << r.reason;
  EXPECT_EQ(r.reason.rfind("step deadline hit: Ipopt stopped at iteration 2 ", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find("; collision constraint softened: "), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("TP id 3"), std::string::npos) << r.reason;
  EXPECT_GT(r.max_violation, c.violation_tolerance);
  expect_sendable(r, c, ego);
}

// With the deadline far away, the callback must not change anything: the same closed loop with
// deadline_in_solver on and off gives bit-identical results (the lockstep configuration of the
// scenario library: max_cpu_time_s 10, step_time_budget_s 60).
void expect_identical_closed_loop(Formulation form) {
  PlannerConfig on = rt_config();
  on.formulation = form;
  PlannerConfig off = on;
  off.deadline_in_solver = false;
  Planner a = make_planner(on, nullptr);
  Planner b = make_planner(off, nullptr);
  EgoState ego{0.0, 28.0, 1.75, 0.0};
  int degraded = 0;
  for (int i = 0; i < 60; ++i) {
    const auto tps = highway(0.2 * i, on.horizon_steps);
    const PlanResult ra = a.plan(ego, tps);
    const PlanResult rb = b.plan(ego, tps);
    ASSERT_FALSE(ra.deadline_hit);
    ASSERT_EQ(ra.u0, rb.u0) << "step " << i;  // exact: Eigen compares coefficients with ==
    ASSERT_EQ(ra.inputs, rb.inputs) << "step " << i;
    ASSERT_EQ(ra.cost, rb.cost) << "step " << i;
    ASSERT_EQ(ra.max_violation, rb.max_violation) << "step " << i;
    ASSERT_EQ(ra.status, rb.status) << "step " << i;
    ASSERT_EQ(ra.reason, rb.reason) << "step " << i;
    ASSERT_EQ(ra.iterations_total, rb.iterations_total) << "step " << i;
    ASSERT_EQ(ra.guesses_solved, rb.guesses_solved) << "step " << i;
    ASSERT_EQ(ra.winning_guess, rb.winning_guess) << "step " << i;
    for (size_t k = 0; k < ra.states.size(); ++k) ASSERT_EQ(ra.states[k].as_vector(), rb.states[k].as_vector());
    degraded += ra.status != PlanStatus::optimal;
    ego = advance(ego, ra.u0, on.sample_time_s);
  }
  EXPECT_LT(degraded, 60);
}

TEST(StepDeadline, NotBindingIsBitIdenticalSingleShooting) { expect_identical_closed_loop(Formulation::single_shooting); }

TEST(StepDeadline, NotBindingIsBitIdenticalMultipleShooting) {
  expect_identical_closed_loop(Formulation::multiple_shooting);
}

}  // namespace
