# Several EVs over DDS (docs/services.md "Several ego vehicles"): a planner per EV, and
# `bftsmpc run` of the two-EV scenarios against their in-process runs. Domain ids 33..35.
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_two_ev SOURCES test_two_ev.cpp
  LIBS bftsmpc_service bftsmpc_scenario nlohmann_json::nlohmann_json TIMEOUT 300)
target_compile_definitions(test_two_ev PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
target_include_directories(test_two_ev PRIVATE ${CMAKE_SOURCE_DIR}/tests/services)
add_dependencies(test_two_ev bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
