# libFuzzer targets (docs/testing.md "Fuzzing"). Configured only with -DBFTSMPC_FUZZ=ON and clang,
# in a build directory of their own (scripts/fuzz.sh: build-fuzz/); the whole project is then
# compiled with -fsanitize=fuzzer-no-link,address,undefined so the fuzzers see its coverage.
# CTest entries (run with `ctest -R '^fuzz\.'`):
# (<name> = the target without its fuzz_ prefix, e.g. fuzz.codec)
#   fuzz.<name>                a bounded run (BFTSMPC_FUZZ_SECONDS, default 5 s) from fuzz/corpus/<target>
#   fuzz.<name>.regressions    every input of fuzz/regressions/<target>/ (each one crashed once) and
#                              of the seed corpus, run once
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "BFTSMPC_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "-DCMAKE_C_COMPILER=clang (scripts/fuzz.sh does), got ${CMAKE_CXX_COMPILER_ID}")
endif()
# libpardiso.so (libs/planner) is a shared library linked with --no-undefined; clang puts the
# sanitizer and coverage runtimes in executables only, so it stays uninstrumented (it is Ipopt's
# linear solver, no input of a fuzz target reaches it).
target_compile_options(bftsmpc_kkt_ldlt PRIVATE -fno-sanitize=all)
target_link_options(bftsmpc_kkt_ldlt PRIVATE -fno-sanitize=all)
set(BFTSMPC_FUZZ_SECONDS 5 CACHE STRING "Duration of each fuzz.<target> CTest run (s)")
set(_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)

add_custom_target(fuzz_targets)

function(bftsmpc_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_compile_options(${name} PRIVATE ${BFTSMPC_WARNINGS} ${_fuzz_flags})
  target_link_options(${name} PRIVATE ${_fuzz_flags})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_compile_definitions(${name} PRIVATE BFTSMPC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/fuzz)
  add_dependencies(fuzz_targets ${name})
  set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(_dict ${CMAKE_CURRENT_SOURCE_DIR}/dict/${name}.dict)
  if(NOT EXISTS ${_dict})
    set(_dict "")
  endif()
  string(REGEX REPLACE "^fuzz_" "" _short ${name})
  add_test(NAME fuzz.${_short}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:${name}> ${_corpus}
                   ${CMAKE_BINARY_DIR}/fuzz-work/${name} ${BFTSMPC_FUZZ_SECONDS} ${_dict})
  add_test(NAME fuzz.${_short}.regressions
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --once $<TARGET_FILE:${name}>
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name} ${_corpus})
  # A run of a few seconds plus libFuzzer's start-up and the final merge; generous on a loaded machine.
  set_tests_properties(fuzz.${_short} fuzz.${_short}.regressions PROPERTIES TIMEOUT 300 LABELS fuzz)
endfunction()

bftsmpc_fuzz_target(fuzz_scenario_loader SOURCES fuzz_scenario_loader.cpp LIBS bftsmpc_scenario)
bftsmpc_fuzz_target(fuzz_tool_protocol SOURCES fuzz_tool_protocol.cpp LIBS bftsmpc_tool_protocol nlohmann_json::nlohmann_json)
bftsmpc_fuzz_target(fuzz_codec SOURCES fuzz_codec.cpp LIBS bftsmpc_service)
bftsmpc_fuzz_target(fuzz_service_config SOURCES fuzz_service_config.cpp LIBS bftsmpc_service)
