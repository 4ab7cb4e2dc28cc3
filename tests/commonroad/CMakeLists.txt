# CommonRoad files through the DDS services: `bftsmpc run FILE.xml --method M` for every method
# with the real launcher and services. DDS domain 38, in the pool shared under
# BFTSMPC_DDS_POOL_LOCK (cmake/BftsmpcTargets.cmake).
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_commonroad_dds SOURCES test_commonroad_dds.cpp
  LIBS bftsmpc_service bftsmpc_scenario nlohmann_json::nlohmann_json TIMEOUT 600
  RESOURCE_LOCK ${BFTSMPC_DDS_POOL_LOCK})
target_compile_definitions(test_commonroad_dds PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
target_include_directories(test_commonroad_dds PRIVATE ${CMAKE_SOURCE_DIR}/tests/services ${CMAKE_SOURCE_DIR}/tests/launcher)
add_dependencies(test_commonroad_dds bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
