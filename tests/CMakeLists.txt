# Project-level tests: build-system guards, deployment files. Service, end-to-end and launcher
# tests live in tests/services/, tests/e2e/ and tests/launcher/; the standalone-stage checks in
# tests/standalone/ and the services on four network namespaces in tests/multihost/ (root needed,
# docs/services.md). Plot and report tests: tests/plots/.

foreach(kind bad good)
  add_test(NAME cmake_guard.${kind}
           COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/cmake_guard/${kind}
                   -B ${CMAKE_CURRENT_BINARY_DIR}/cmake_guard_${kind}
                   -DBFTSMPC_CMAKE_DIR=${CMAKE_SOURCE_DIR}/cmake)
  set_tests_properties(cmake_guard.${kind} PROPERTIES TIMEOUT 60)
endforeach()
set_tests_properties(cmake_guard.bad PROPERTIES
  PASS_REGULAR_EXPRESSION "core library 'core' links the DDS package 'fastrtps'")
set_tests_properties(cmake_guard.good PROPERTIES
  PASS_REGULAR_EXPRESSION "1 core libraries checked DDS-free: core")

find_program(DOCKER_COMPOSE docker-compose)
if(DOCKER_COMPOSE)
  add_test(NAME deploy.compose_config_valid
           COMMAND ${DOCKER_COMPOSE} -f ${CMAKE_SOURCE_DIR}/deploy/docker-compose.yml config -q)
  set_tests_properties(deploy.compose_config_valid PROPERTIES TIMEOUT 60)
endif()

foreach(sub services e2e two_ev launcher faults campaign standalone multihost commonroad plots monitor record deploy security)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# Sharded stages (docs/services.md, "Shards").
add_subdirectory(shards)
