#include <gtest/gtest.h>

#include "bftsmpc/planner/config.hpp"
#include "bftsmpc/planner/planner.hpp"

using namespace bftsmpc::planner;

namespace {
std::string error_of(const PlannerConfig& c) {
  auto s = validate(c);
  return s.ok() ? std::string() : s.error().message;
}
void expect_rejected(PlannerConfig c, const std::string& key_and_value) {
  const std::string msg = error_of(c);
  EXPECT_NE(msg.find(key_and_value), std::string::npos) << "message: '" << msg << "' lacks '" << key_and_value << "'";
  auto p = Planner::create(c);
  EXPECT_FALSE(p.ok());
}
}  // namespace

TEST(Config, DefaultsArePapersAndValid) {
  PlannerConfig c;
  EXPECT_TRUE(validate(c).ok()) << error_of(c);
  EXPECT_DOUBLE_EQ(c.sample_time_s, 0.2);
  EXPECT_EQ(c.horizon_steps, 8);
  EXPECT_EQ(c.q_diag, (std::array<double, 4>{0, 1, 1, 1}));
  EXPECT_EQ(c.p_diag, (std::array<double, 4>{0, 1, 1, 1}));
  EXPECT_EQ(c.r_diag, (std::array<double, 2>{0.1, 0.1}));
  EXPECT_EQ(c.s_diag, (std::array<double, 2>{0.1, 10}));
  EXPECT_DOUBLE_EQ(c.ax_min_mps2, -9.0);
  EXPECT_DOUBLE_EQ(c.ax_max_mps2, 5.0);
  EXPECT_DOUBLE_EQ(c.beta_cap, 0.99);
  EXPECT_NEAR(c.footprint_enclosing_factor, std::sqrt(2.0), 1e-15);
}

TEST(Config, RejectsBadHorizon) {
  PlannerConfig c;
  c.horizon_steps = 0;
  expect_rejected(c, "horizon_steps=0");
}

TEST(Config, RejectsBadSampleTime) {
  PlannerConfig c;
  c.sample_time_s = -0.1;
  expect_rejected(c, "sample_time_s=-0.1");
}

TEST(Config, RejectsBadBetaCap) {
  PlannerConfig c;
  c.beta_cap = 1.0;
  expect_rejected(c, "beta_cap=1");
}

TEST(Config, RejectsNegativeWeightAndZeroR) {
  PlannerConfig c;
  c.q_diag[2] = -1.0;
  c.r_diag[1] = 0.0;
  const std::string msg = error_of(c);
  EXPECT_NE(msg.find("q_diag[2]=-1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("r_diag[1]=0"), std::string::npos) << msg;  // all problems reported at once
}

TEST(Config, RejectsInvertedBounds) {
  PlannerConfig c;
  c.ax_min_mps2 = 6.0;
  expect_rejected(c, "ax_min_mps2=6");
  PlannerConfig d;
  d.y_min_m = 20.0;
  expect_rejected(d, "y_min_m=20");
}

TEST(Config, RejectsFootprintFactorBelowOne) {
  PlannerConfig c;
  c.footprint_enclosing_factor = 0.5;
  expect_rejected(c, "footprint_enclosing_factor=0.5");
}

TEST(Config, RejectsEmptyOrDuplicateGuesses) {
  PlannerConfig c;
  c.initial_guesses.clear();
  expect_rejected(c, "initial_guesses=[]");
  PlannerConfig d;
  d.initial_guesses = {InitialGuess::braking, InitialGuess::braking};
  expect_rejected(d, "initial_guesses[1]=braking");
}

TEST(Config, RejectsSolverLimits) {
  PlannerConfig c;
  c.max_iterations = 0;
  c.max_cpu_time_s = 0.0;
  c.slack_penalty = -1.0;
  const std::string msg = error_of(c);
  EXPECT_NE(msg.find("max_iterations=0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("max_cpu_time_s=0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("slack_penalty=-1"), std::string::npos) << msg;
}

TEST(Config, RejectsNonFiniteReference) {
  PlannerConfig c;
  c.v_ref_mps = std::nan("");
  expect_rejected(c, "v_ref_mps=nan");
}

TEST(Config, RejectsBadContactCheckSettings) {
  PlannerConfig c;
  c.contact_margin_m = -0.1;
  c.contact_sigma = std::nan("");
  c.contact_substeps = 0;
  c.contact_speed_tie_mps = -1.0;
  c.probe_polish_mu_init = 0.0;
  const std::string msg = error_of(c);
  EXPECT_NE(msg.find("contact_margin_m=-0.1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("contact_sigma=nan"), std::string::npos) << msg;
  EXPECT_NE(msg.find("contact_substeps=0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("contact_speed_tie_mps=-1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("probe_polish_mu_init=0"), std::string::npos) << msg;
}

TEST(Config, RejectsUnknownLinearSolver) {
  PlannerConfig c;
  c.linear_solver = static_cast<LinearSolver>(7);
  expect_rejected(c, "linear_solver=7");
  const auto parsed = parse_linear_solver("ma57");
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.error().message.find("linear_solver='ma57'"), std::string::npos) << parsed.error().message;
  EXPECT_EQ(parse_linear_solver("eigen_ldlt").value(), LinearSolver::eigen_ldlt);
  EXPECT_EQ(parse_linear_solver("mumps").value(), LinearSolver::mumps);
}

TEST(Config, AutomaticLinearSolverIsEigenLdltWithBothFormulations) {
  PlannerConfig c;  // defaults: automatic formulation and linear solver, N = 8
  EXPECT_EQ(c.linear_solver, LinearSolver::automatic);
  EXPECT_EQ(effective_formulation(c), Formulation::single_shooting);
  EXPECT_EQ(effective_linear_solver(c), LinearSolver::eigen_ldlt);
  c.horizon_steps = 25;
  EXPECT_EQ(effective_formulation(c), Formulation::multiple_shooting);
  EXPECT_EQ(effective_linear_solver(c), LinearSolver::eigen_ldlt);
  c.formulation = Formulation::single_shooting;
  EXPECT_EQ(effective_linear_solver(c), LinearSolver::eigen_ldlt);
  c.linear_solver = LinearSolver::mumps;
  EXPECT_EQ(effective_linear_solver(c), LinearSolver::mumps);
  EXPECT_EQ(parse_linear_solver("automatic").value(), LinearSolver::automatic);
}
