# Standalone stage services: they run from what the player publishes, not from the scenario
# file. Each test runs the real launcher (bftsmpc run). Domain ids 97..98.
# The system python3 (standard library only), as idl/ finds it.
if(NOT BFTSMPC_SYSTEM_PYTHON)
  find_program(BFTSMPC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  find_program(BFTSMPC_SYSTEM_PYTHON python3 REQUIRED)
endif()
add_test(NAME Standalone.StageServicesOpenNoScenarioFile
         COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/stage_file_opens.py
                 --bin-dir ${CMAKE_BINARY_DIR}/bin --source-dir ${CMAKE_SOURCE_DIR} --domain 97
                 --scenario highway --work-root ${CMAKE_CURRENT_BINARY_DIR}/work --timeout-s 420)
set_tests_properties(Standalone.StageServicesOpenNoScenarioFile PROPERTIES TIMEOUT 600 LABELS standalone
                     RESOURCE_LOCK ${BFTSMPC_DDS_POOL_LOCK})
add_test(NAME Standalone.StageConfigsIdenticalAcrossScenarios
         COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/stage_configs_identical.py
                 --bin-dir ${CMAKE_BINARY_DIR}/bin --domain 98 --scenarios highway,intersection
                 --work-root ${CMAKE_CURRENT_BINARY_DIR}/work --timeout-s 280)
set_tests_properties(Standalone.StageConfigsIdenticalAcrossScenarios PROPERTIES TIMEOUT 600 LABELS standalone
                     RESOURCE_LOCK ${BFTSMPC_DDS_POOL_LOCK})
