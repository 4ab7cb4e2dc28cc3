# MultiHost: the scenario player and the three stage services in four network namespaces joined
# by a bridge, over the network only (no shared memory), with the stage services unable to see
# any scenario file; the summary must equal the in-process run. One test per backend.
# Needs root (namespaces, bridge, mounts); fails with the reason otherwise. Domain ids 95..96
# (the namespaces isolate them anyway). docs/services.md, "Services on separate hosts".
# The system python3 (standard library only), as idl/ finds it.
if(NOT BFTSMPC_SYSTEM_PYTHON)
  find_program(BFTSMPC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  find_program(BFTSMPC_SYSTEM_PYTHON python3 REQUIRED)
endif()
set(_domain 95)
foreach(backend fastdds cyclonedds)
  add_test(NAME MultiHost.highway_${backend}
           COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/multihost_run.py
                   --bin-dir ${CMAKE_BINARY_DIR}/bin --source-dir ${CMAKE_SOURCE_DIR}
                   --backend ${backend} --domain ${_domain} --scenario highway
                   --work-root ${CMAKE_CURRENT_BINARY_DIR}/work --timeout-s 420)
  # The script's own deadline (420 s run + set-up) stays below the CTest timeout, so that the
  # script, not a SIGKILL from CTest, ends a hung run and cleans up.
  set_tests_properties(MultiHost.highway_${backend} PROPERTIES TIMEOUT 600 LABELS multihost
                       RESOURCE_LOCK ${BFTSMPC_DDS_POOL_LOCK})
  math(EXPR _domain "${_domain} + 1")
endforeach()
