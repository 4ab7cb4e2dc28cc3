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

# Conformance vectors live in the shared directory beside the repository (also in CI).
set(BFTSMPC_DS_VECTORS ${CMAKE_SOURCE_DIR}/../shared/data/ds_vectors.json)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_belief.cpp)
  bftsmpc_gtest(test_belief SOURCES tests/test_belief.cpp LIBS bftsmpc_belief)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_conformance.cpp)
  bftsmpc_gtest(test_belief_conformance SOURCES tests/test_conformance.cpp LIBS bftsmpc_belief nlohmann_json::nlohmann_json)
  target_compile_definitions(test_belief_conformance PRIVATE BFTSMPC_DS_VECTORS="${BFTSMPC_DS_VECTORS}")
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_belief.cpp)
  add_executable(bench_belief bench/bench_belief.cpp)
  target_compile_options(bench_belief PRIVATE ${BFTSMPC_WARNINGS})
  target_link_libraries(bench_belief PRIVATE bftsmpc_belief CLI11::CLI11)
endif()
