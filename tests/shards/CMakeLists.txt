# Sharded perception_fusion and belief (docs/services.md, "Shards"): the shard rule and the
# shard-set check (no DDS), and `bftsmpc run --fusion-shards N --belief-shards M` against the
# in-process run, a killed shard, a missing and a duplicated shard.
# Domain ids 24, 25, 26, 28, 29: one per DDS test.
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_shards SOURCES test_shards.cpp
  LIBS bftsmpc_service bftsmpc_scenario nlohmann_json::nlohmann_json TIMEOUT 240)
target_compile_definitions(test_shards PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
target_include_directories(test_shards PRIVATE ${CMAKE_SOURCE_DIR}/tests/services)
add_dependencies(test_shards bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
