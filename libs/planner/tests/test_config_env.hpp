#pragma once
// The planner test suites run once per linear solver: CTest runs them a second time with
// BFTSMPC_TEST_LINEAR_SOLVER set (libs/planner/CMakeLists.txt); unset = the config default.

#include <cstdio>
#include <cstdlib>

#include "bftsmpc/planner/config.hpp"

namespace bftsmpc::planner::test {

/// The default PlannerConfig with the linear solver the test run asks for.
inline PlannerConfig config_from_env() {
  PlannerConfig c;
  if (const char* name = std::getenv("BFTSMPC_TEST_LINEAR_SOLVER")) {
    auto s = parse_linear_solver(name);
    if (!s.ok()) {
      std::fprintf(stderr, "BFTSMPC_TEST_LINEAR_SOLVER: %s\n", s.error().message.c_str());
      std::abort();  // a misconfigured test run must not pass silently with the default solver
    }
    c.linear_solver = s.value();
  }
  return c;
}

}  // namespace bftsmpc::planner::test
