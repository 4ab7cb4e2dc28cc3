# Compose: deploy/'s compose files brought up on rootful podman (docker-compose v1 against
# `podman system service`), the player's summary and per-step commands compared with the host's
# `bftsmpc run highway`. One test per compose file and backend; they share podman's storage and
# its cached images, so they run one at a time (RESOURCE_LOCK). Needs root and the container
# packages of scripts/install_deps.sh; fails with the reason otherwise. Each test runs in private
# network, mount and /dev/shm namespaces, so its DDS domain (7, the deployment's default) is
# shared with no other test. docs/deploy.md, "The compose test".
if(NOT BFTSMPC_SYSTEM_PYTHON)
  find_program(BFTSMPC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  find_program(BFTSMPC_SYSTEM_PYTHON python3 REQUIRED)
endif()
foreach(variant host bridge)
  if(variant STREQUAL "host")
    set(_file ${CMAKE_SOURCE_DIR}/deploy/docker-compose.yml)
  else()
    set(_file ${CMAKE_SOURCE_DIR}/deploy/docker-compose.${variant}.yml)
  endif()
  foreach(backend fastdds cyclonedds)
    add_test(NAME deploy.compose_${variant}_${backend}
             COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compose_run.py
                     --bin-dir ${CMAKE_BINARY_DIR}/bin --source-dir ${CMAKE_SOURCE_DIR}
                     --compose-file ${_file} --backend ${backend} --domain 7
                     --work-root ${CMAKE_CURRENT_BINARY_DIR}/work --timeout-s 840)
    # The script's deadline (840 s: a first debootstrap on a loaded machine, the image build, the
    # run) stays below CTest's, so that the script, not a SIGKILL, ends a hung run and cleans up.
    set_tests_properties(deploy.compose_${variant}_${backend} PROPERTIES
      TIMEOUT 900 LABELS deploy RESOURCE_LOCK bftsmpc_podman)
  endforeach()
endforeach()

# The failure path: an engine that cannot start (its socket in a directory that does not exist)
# must fail the test with podman's own reason, not pass or hang.
add_test(NAME deploy.compose_engine_cannot_start
         COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compose_run.py
                 --bin-dir ${CMAKE_BINARY_DIR}/bin --source-dir ${CMAKE_SOURCE_DIR}
                 --compose-file ${CMAKE_SOURCE_DIR}/deploy/docker-compose.yml --backend fastdds --domain 7
                 --work-root ${CMAKE_CURRENT_BINARY_DIR}/work-engine --socket /nonexistent-bftsmpc-dir/podman.sock
                 --timeout-s 840)
set_tests_properties(deploy.compose_engine_cannot_start PROPERTIES
  TIMEOUT 900 LABELS deploy RESOURCE_LOCK bftsmpc_podman
  PASS_REGULAR_EXPRESSION "the container engine [(]podman system service[)] exited with code [1-9][0-9]* before answering. its log:[^-]*/nonexistent-bftsmpc-dir/podman.sock: bind: no such file or directory.*: FAILED after")

# docker-compose by name, found when the test runs: a machine without it fails this test (and the
# ones above) naming it, while a configure without it (the image's build stage) still works.
add_test(NAME deploy.compose_bridge_config_valid
         COMMAND docker-compose -f ${CMAKE_SOURCE_DIR}/deploy/docker-compose.bridge.yml config -q)
set_tests_properties(deploy.compose_bridge_config_valid PROPERTIES TIMEOUT 60 LABELS deploy)
