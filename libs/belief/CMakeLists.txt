bftsmpc_core_library(bftsmpc_belief
  src/frame.cpp
  src/mass_function.cpp
  src/combination.cpp
  src/fusion.cpp
  src/transforms.cpp
  src/tightening.cpp
  src/risk.cpp
  src/measures.cpp)
target_link_libraries(bftsmpc_belief PUBLIC bftsmpc_common)

# Conformance vectors: in the repository (tests/data/README.md gives their provenance and licences).
set(BFTSMPC_DS_VECTORS ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/ds_vectors.json)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_belief.cpp)
  bftsmpc_gtest(test_belief SOURCES tests/test_belief.cpp LIBS bftsmpc_belief)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_conformance.cpp)
  bftsmpc_gtest(test_belief_conformance SOURCES tests/test_conformance.cpp LIBS bftsmpc_belief nlohmann_json::nlohmann_json)
  target_compile_definitions(test_belief_conformance PRIVATE BFTSMPC_DS_VECTORS="${BFTSMPC_DS_VECTORS}")
  # The independent re-computation of the same vectors (Python standard library only).
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    add_test(NAME belief_conformance.verify_ds_py
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/verify_ds.py ${BFTSMPC_DS_VECTORS})
    set_tests_properties(belief_conformance.verify_ds_py PROPERTIES TIMEOUT 60)  # exit 1 on any mismatch
  endif()
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_belief.cpp)
  add_executable(bench_belief bench/bench_belief.cpp)
  target_compile_options(bench_belief PRIVATE ${BFTSMPC_WARNINGS})
  target_link_libraries(bench_belief PRIVATE bftsmpc_belief CLI11::CLI11)
endif()
