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

# The Slurm backend through a private single-node cluster (slurm_cluster.hpp) that the test starts
# and stops itself: Slurm's ports are fixed, so these never run at the same time as each other.
bftsmpc_gtest(test_campaign_slurm SOURCES test_campaign_slurm.cpp
  LIBS bftsmpc_service bftsmpc_scenario nlohmann_json::nlohmann_json TIMEOUT 600 RESOURCE_LOCK slurm_cluster_ports)
target_compile_definitions(test_campaign_slurm PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_MINIMAL_SCENARIO="${CMAKE_SOURCE_DIR}/libs/scenario/tests/data/minimal.yaml")
target_include_directories(test_campaign_slurm PRIVATE ${CMAKE_SOURCE_DIR}/tests/services ${CMAKE_SOURCE_DIR}/tests/launcher)
add_dependencies(test_campaign_slurm bftsmpc bftsmpc-sim)

# A cluster for the benchmark (docs/BENCHMARKS.md, "Slurm campaign overhead"): starts it, prints
# SLURM_CONF=..., stops it by PID when its stdin closes.
add_executable(slurm_test_cluster slurm_test_cluster.cpp)
target_link_libraries(slurm_test_cluster PRIVATE bftsmpc_service bftsmpc_scenario)
target_include_directories(slurm_test_cluster PRIVATE ${CMAKE_SOURCE_DIR}/tests/services)
target_compile_definitions(slurm_test_cluster PRIVATE BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
