# The `bftsmpc` launcher as a user meets it: bad input refused before anything starts (one CTest
# entry per case of docs/services.md "Bad input"), the DDS domain check, stale outputs, Ctrl-C.
# Domain ids 40..49 and 100..101: 40..46 and 100..101 one set per test; the bad-input cases only
# name 48..49 as --domain-range and never reach DDS unless the validation is broken.
if(NOT TARGET bftsmpc_service)
  return()
endif()
foreach(t test_launcher_bad_input test_launcher_run)
  bftsmpc_gtest(${t} SOURCES ${t}.cpp LIBS bftsmpc_service nlohmann_json::nlohmann_json TIMEOUT 120)
  target_compile_definitions(${t} PRIVATE
    BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/tests/services ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${t} bftsmpc-fusion bftsmpc-belief bftsmpc-planner bftsmpc-scenario bftsmpc)
endforeach()
