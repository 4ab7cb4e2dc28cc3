# Per-service integration tests: each starts the REAL service process and talks DDS to it.
# Domain ids 50..59 (one per test).
if(NOT TARGET bftsmpc_service)
  return()
endif()
set(_svc_defs
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
foreach(t fusion belief planner scenario)
  set(_lock "")
  if(t STREQUAL "belief")
    set(_lock ${BFTSMPC_DDS_POOL_LOCK})  # its isolation tests use 93, 94 of the shared pool
  endif()
  bftsmpc_gtest(test_${t}_service SOURCES test_${t}_service.cpp LIBS bftsmpc_service nlohmann_json::nlohmann_json TIMEOUT 120
                RESOURCE_LOCK ${_lock})
  target_compile_definitions(test_${t}_service PRIVATE ${_svc_defs})
  target_include_directories(test_${t}_service PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(test_${t}_service bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
endforeach()

bftsmpc_gtest(test_service_lib SOURCES test_service_lib.cpp LIBS bftsmpc_service TIMEOUT 60)
target_compile_definitions(test_service_lib PRIVATE ${_svc_defs})

# Hostile input on the wire (issue 14, item 2): domains 17 (fusion) and 18 (belief).
bftsmpc_gtest(test_hostile_input SOURCES test_hostile_input.cpp LIBS bftsmpc_service TIMEOUT 240)
target_compile_definitions(test_hostile_input PRIVATE ${_svc_defs})
target_include_directories(test_hostile_input PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_hostile_input bftsmpc-fusion bftsmpc-belief)
