# DDS Security (docs/security.md): certificates made at test time by scripts/make_security.sh
# (openssl) into a temp dir; the secured launcher run, an unauthenticated participant, one from
# another CA and an identity without write permission. Domain ids 20..23, one per DDS test.
if(NOT TARGET bftsmpc_service)
  return()
endif()
bftsmpc_gtest(test_security SOURCES test_security.cpp LIBS bftsmpc_service nlohmann_json::nlohmann_json TIMEOUT 400)
target_compile_definitions(test_security PRIVATE
  BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  BFTSMPC_MAKE_SECURITY="${CMAKE_SOURCE_DIR}/scripts/make_security.sh")
target_include_directories(test_security PRIVATE ${CMAKE_SOURCE_DIR}/tests/services ${CMAKE_SOURCE_DIR}/tests/launcher)
add_dependencies(test_security bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
target_compile_definitions(test_security PRIVATE BFTSMPC_DEPLOY_DIR="${CMAKE_SOURCE_DIR}/deploy")

# The compose secure variant on top of both compose files (docker-compose by name, found when the
# test runs: a machine without it fails naming it).
foreach(base docker-compose docker-compose.bridge)
  add_test(NAME deploy.Security_compose_secure_config_valid_${base}
           COMMAND docker-compose -f ${CMAKE_SOURCE_DIR}/deploy/${base}.yml
                   -f ${CMAKE_SOURCE_DIR}/deploy/docker-compose.secure.yml config -q)
  set_tests_properties(deploy.Security_compose_secure_config_valid_${base} PROPERTIES TIMEOUT 60 LABELS deploy)
endforeach()
