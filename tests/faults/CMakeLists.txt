# Fault tests (docs/services.md "Failure modes"): the real launcher and services, a stage service
# killed (kill -9) mid-run in lockstep and in real time with and without --restart-on-failure,
# stopped (SIGSTOP/SIGCONT) in real time, missing at start, and a second player on the domain.
# DDS domain ids 11..16, one per test case.
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_faults SOURCES test_faults.cpp LIBS bftsmpc_service nlohmann_json::nlohmann_json TIMEOUT 180)
target_compile_definitions(test_faults PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_FAULTS_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_include_directories(test_faults PRIVATE ${CMAKE_SOURCE_DIR}/tests/services ${CMAKE_SOURCE_DIR}/tests/launcher)
add_dependencies(test_faults bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
