# `bftsmpc record` / `bftsmpc replay` with the real processes. DDS domain 36, and 38, 95..98 of the pool
# shared under BFTSMPC_DDS_POOL_LOCK (cmake/BftsmpcTargets.cmake).
if(NOT TARGET bftsmpc_record OR NOT TARGET bftsmpc-monitor)
  return()
endif()
bftsmpc_gtest(test_record_replay SOURCES test_record_replay.cpp
              LIBS bftsmpc_record bftsmpc_service nlohmann_json::nlohmann_json TIMEOUT 600
              RESOURCE_LOCK ${BFTSMPC_DDS_POOL_LOCK})
target_compile_definitions(test_record_replay PRIVATE BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           BFTSMPC_MONITOR_EXE="$<TARGET_FILE:bftsmpc-monitor>")
target_include_directories(test_record_replay PRIVATE ${CMAKE_SOURCE_DIR}/tests/monitor ${CMAKE_SOURCE_DIR}/tests/services)
add_dependencies(test_record_replay bftsmpc-monitor bftsmpc bftsmpc-scenario bftsmpc-fusion bftsmpc-belief bftsmpc-planner)
