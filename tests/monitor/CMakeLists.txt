# bftsmpc-monitor against the real services (discovery graph, QoS mismatches, beliefs, lease).
# DDS domains 93..98 of the pool shared under BFTSMPC_DDS_POOL_LOCK (cmake/BftsmpcTargets.cmake):
# the graph/lease tests 93 (Fast DDS) and 94 (Cyclone), beliefs 95/96, echo 97, --list-domains 98.
if(NOT TARGET bftsmpc-monitor OR NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_monitor_graph SOURCES test_monitor_graph.cpp
              LIBS bftsmpc_service bftsmpc_monitor_core nlohmann_json::nlohmann_json TIMEOUT 300
              RESOURCE_LOCK ${BFTSMPC_DDS_POOL_LOCK})
target_compile_definitions(test_monitor_graph PRIVATE BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           BFTSMPC_MONITOR_EXE="$<TARGET_FILE:bftsmpc-monitor>")
target_include_directories(test_monitor_graph PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/services)
add_dependencies(test_monitor_graph bftsmpc-monitor bftsmpc bftsmpc-scenario bftsmpc-fusion bftsmpc-belief bftsmpc-planner)

