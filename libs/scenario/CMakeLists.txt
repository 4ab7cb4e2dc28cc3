# bftsmpc_scenario: scenario model (strict YAML loader), world stepper, metrics, recording, the
# in-process decision pipeline and the bftsmpc-sim runner. DDS-free core.
if(NOT (TARGET bftsmpc_belief AND TARGET bftsmpc_planner))
  message(STATUS "bftsmpc_scenario: skipped until bftsmpc_belief and bftsmpc_planner exist")
  return()
endif()

bftsmpc_core_library(bftsmpc_scenario
  src/geometry.cpp
  src/scenario_loader.cpp
  src/metrics.cpp
  src/criticality.cpp
  src/risk_audit.cpp
  src/world.cpp
  src/pipeline.cpp
  src/run_spec.cpp
  src/runner.cpp
  src/claims.cpp
  src/campaign_stats.cpp
  src/campaign_vary.cpp
  src/campaign_workers.cpp
  src/campaign.cpp
  src/campaign_slurm.cpp
  src/replay.cpp
  src/goal.cpp
  src/commonroad_import.cpp
  src/multi_ev.cpp)
target_link_libraries(bftsmpc_scenario
  PUBLIC bftsmpc_common bftsmpc_belief bftsmpc_planner Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp bftsmpc_commonroad)

add_executable(bftsmpc-sim app/main.cpp)
target_compile_options(bftsmpc-sim PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bftsmpc-sim PRIVATE bftsmpc_scenario CLI11::CLI11)
set_target_properties(bftsmpc-sim PROPERTIES OUTPUT_NAME bftsmpc-sim)
target_compile_definitions(bftsmpc-sim PRIVATE
  BFTSMPC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

bftsmpc_gtest(test_scenario_unit
  SOURCES tests/test_geometry.cpp tests/test_loader.cpp tests/test_world.cpp tests/test_pipeline.cpp
          tests/test_criticality.cpp tests/test_campaign.cpp tests/test_reacting.cpp tests/test_multi_ev.cpp
  LIBS bftsmpc_scenario)
add_dependencies(test_scenario_unit bftsmpc-sim)
target_compile_definitions(test_scenario_unit PRIVATE
  BFTSMPC_SCENARIO_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_SIM_PROGRAM="$<TARGET_FILE:bftsmpc-sim>")

bftsmpc_gtest(test_scenario_e2e
  SOURCES tests/test_e2e.cpp
  LIBS bftsmpc_scenario
  TIMEOUT 900)
target_compile_definitions(test_scenario_e2e PRIVATE
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  BFTSMPC_E2E_CACHE_DIR="${CMAKE_BINARY_DIR}/scenario-e2e-cache")
# The claims again with the planner's other linear solver (test_e2e.cpp reads the variable).
gtest_discover_tests(test_scenario_e2e TEST_PREFIX "mumps." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 900 ENVIRONMENT "BFTSMPC_TEST_LINEAR_SOLVER=mumps")

bftsmpc_gtest(test_commonroad_import
  SOURCES tests/test_commonroad_import.cpp
  LIBS bftsmpc_scenario bftsmpc_commonroad
  TIMEOUT 300)
target_compile_definitions(test_commonroad_import PRIVATE
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_COMMONROAD_TEST_DATA="${CMAKE_SOURCE_DIR}/libs/commonroad/tests/data")
# The safety battery of issue 11 (scenarios/safety/, docs/scenarios.md "Safety battery").
bftsmpc_gtest(test_scenario_safety
  SOURCES tests/test_safety_battery.cpp
  LIBS bftsmpc_scenario
  TIMEOUT 300)
target_compile_definitions(test_scenario_safety PRIVATE
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_SAFETY_TABLE_DIR="${CMAKE_BINARY_DIR}/safety-battery")
