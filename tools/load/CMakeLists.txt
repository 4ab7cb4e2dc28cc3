# Load benchmark of perception_fusion + belief (not a test): build/bin/bench_stage_load.
# docs/BENCHMARKS.md, "Load: fusion + belief".
add_executable(bench_stage_load bench_stage_load.cpp)
target_compile_options(bench_stage_load PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_stage_load PRIVATE bftsmpc_service CLI11::CLI11)
target_compile_definitions(bench_stage_load PRIVATE BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                                                    BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
add_dependencies(bench_stage_load bftsmpc-fusion bftsmpc-belief)
