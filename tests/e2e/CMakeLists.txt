# End-to-end tests: the bftsmpc launcher with the four service processes vs the in-process run.
# Domain ids 60..99.
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_e2e_services SOURCES test_e2e_services.cpp
  LIBS bftsmpc_service bftsmpc_scenario nlohmann_json::nlohmann_json TIMEOUT 300)
target_compile_definitions(test_e2e_services PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
target_include_directories(test_e2e_services PRIVATE ${CMAKE_SOURCE_DIR}/tests/services)
add_dependencies(test_e2e_services bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)

# A belief stage written against the wire contract only (generated message types + transport).
add_executable(standin_belief standin_belief.cpp)
target_compile_options(standin_belief PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(standin_belief PRIVATE bftsmpc_transport)
add_dependencies(test_e2e_services standin_belief)
target_compile_definitions(test_e2e_services PRIVATE BFTSMPC_STANDIN_BELIEF="$<TARGET_FILE:standin_belief>")
