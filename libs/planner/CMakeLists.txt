# SMPC planner core: DDS-free. Ipopt is a PRIVATE dependency (the adapter lives in src/).
bftsmpc_core_library(bftsmpc_planner
  src/config.cpp
  src/size_law.cpp
  src/prediction.cpp
  src/ocp.cpp
  src/ipopt_adapter.cpp
  src/probe.cpp
  src/planner.cpp)
target_link_libraries(bftsmpc_planner PUBLIC bftsmpc_common Eigen3::Eigen PRIVATE PkgConfig::IPOPT Threads::Threads)

bftsmpc_gtest(test_planner
  SOURCES tests/test_config.cpp tests/test_prediction.cpp tests/test_derivatives.cpp tests/test_planner.cpp
  LIBS bftsmpc_planner
  TIMEOUT 120)
target_include_directories(test_planner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# Degraded-step safety (collision constraints cannot all be met), public API only.
bftsmpc_gtest(test_planner_degraded
  SOURCES tests/test_degraded_safety.cpp
  LIBS bftsmpc_planner
  TIMEOUT 120)

add_executable(bench_planner bench/bench_planner.cpp)
target_compile_options(bench_planner PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_planner PRIVATE bftsmpc_planner nlohmann_json::nlohmann_json CLI11::CLI11)
