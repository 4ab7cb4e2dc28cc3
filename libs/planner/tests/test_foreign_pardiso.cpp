// Which KKT solver a program linked like the production executables (bftsmpc_planner only) gets,
// and what happens when another libpardiso.so shadows ours. CTest runs this binary twice: plainly
// (ours is loaded: automatic -> eigen_ldlt) and with a foreign libpardiso.so first on
// LD_LIBRARY_PATH and BFTSMPC_EXPECT_FOREIGN_PARDISO=1 (automatic -> mumps, an explicit eigen_ldlt
// is a configuration error). libs/planner/CMakeLists.txt.
#include <gtest/gtest.h>

#include <dlfcn.h>
#include <time.h>

#include <cstdlib>
#include <string>

#include "bftsmpc/planner/planner.hpp"

using namespace bftsmpc::planner;

namespace {

bool foreign() { return std::getenv("BFTSMPC_EXPECT_FOREIGN_PARDISO") != nullptr; }

TrafficParticipant slow_vehicle_ahead(const PlannerConfig& c) {
  TrafficParticipant tp;
  tp.id = 1;
  TpCandidate cand;
  for (int k = 1; k <= c.horizon_steps; ++k) {
    cand.prediction.positions_m.emplace_back(30.0 + 20.0 * k * c.sample_time_s, 1.75);
    cand.prediction.position_covariance_m2.push_back(Eigen::Matrix2d::Identity() * 0.01 * k);
  }
  tp.candidates.push_back(cand);
  return tp;
}

}  // namespace

TEST(LinkedKktSolver, AutomaticUsesOursOrFallsBackToMumps) {
  PlannerConfig c;  // automatic, N = 8: eigen_ldlt if ours is the libpardiso.so Ipopt loads
  // Which solver runs is under test, not its speed: wall-clock limits that cannot bind on a
  // loaded machine (with the 50 ms default, MUMPS' cold first solve ran out at load 15).
  c.max_cpu_time_s = 10.0;
  c.step_time_budget_s = 60.0;
  auto p = Planner::create(c);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->linear_solver(), foreign() ? LinearSolver::mumps : LinearSolver::eigen_ldlt);
  const PlanResult r = p->plan(EgoState{0.0, 25.0, 1.75, 0.0}, {slow_vehicle_ahead(c)});
  EXPECT_EQ(r.status, PlanStatus::optimal) << r.reason;
}

TEST(LinkedKktSolver, ExplicitEigenLdltNeedsOurLibrary) {
  PlannerConfig c;
  c.linear_solver = LinearSolver::eigen_ldlt;
  auto p = Planner::create(c);
  if (!foreign()) {
    ASSERT_TRUE(p.ok()) << p.error().message;
    EXPECT_EQ(p->linear_solver(), LinearSolver::eigen_ldlt);
    return;
  }
  ASSERT_FALSE(p.ok()) << "a foreign libpardiso.so must not be used as eigen_ldlt";
  EXPECT_NE(p.error().message.find("linear_solver eigen_ldlt unavailable: the loaded libpardiso.so is not bftsmpc_kkt_ldlt"),
            std::string::npos)
      << p.error().message;
}

// Ipopt's timing clock: libipopt resolves Ipopt::CpuTime / Ipopt::SysTime through the global
// lookup scope, where the planner's definitions (src/ipopt_adapter.cpp) must come first. If the
// executable stopped exporting them, Ipopt would be back on getrusage (~21 % of the solve time).
TEST(IpoptClock, ThePlannersDefinitionsAreTheOnesIpoptCalls) {
  using Clock = double (*)();
  auto sys = reinterpret_cast<Clock>(dlsym(RTLD_DEFAULT, "_ZN5Ipopt7SysTimeEv"));
  auto cpu = reinterpret_cast<Clock>(dlsym(RTLD_DEFAULT, "_ZN5Ipopt7CpuTimeEv"));
  ASSERT_NE(sys, nullptr);
  ASSERT_NE(cpu, nullptr);
  EXPECT_EQ(sys(), 0.0);  // libipopt's own SysTime returns the process system time (> 0 by now)
  Dl_info where{};
  ASSERT_NE(dladdr(reinterpret_cast<void*>(cpu), &where), 0);
  EXPECT_EQ(std::string(where.dli_fname).find("libipopt"), std::string::npos) << where.dli_fname;
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  EXPECT_NEAR(cpu(), static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec), 0.5);
}
