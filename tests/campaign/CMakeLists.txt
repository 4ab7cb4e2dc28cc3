# `bftsmpc campaign` as a user meets it: bad input refused (exit 2) naming the values, a tiny
# campaign, resuming, a different campaign refused, Ctrl-C (exit 130) and continuing. No DDS.
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_campaign_cli SOURCES test_campaign_cli.cpp LIBS bftsmpc_service nlohmann_json::nlohmann_json
  TIMEOUT 300)
target_compile_definitions(test_campaign_cli PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_MINIMAL_SCENARIO="${CMAKE_SOURCE_DIR}/libs/scenario/tests/data/minimal.yaml")
target_include_directories(test_campaign_cli PRIVATE ${CMAKE_SOURCE_DIR}/tests/services ${CMAKE_SOURCE_DIR}/tests/launcher)
add_dependencies(test_campaign_cli bftsmpc bftsmpc-sim)
