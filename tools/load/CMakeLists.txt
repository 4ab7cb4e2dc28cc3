# Load benchmark of perception_fusion + belief (not a test): build/bin/bench_stage_load.
# docs/BENCHMARKS.md, "Load: fusion + belief".
add_executable(bench_stage_load bench_stage_load.cpp)
target_compile_options(bench_stage_load PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_stage_load PRIVATE bftsmpc_service CLI11::CLI11)
target_compile_definitions(bench_stage_load PRIVATE BFTSMPC_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                                                    BFTSMPC_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/scenarios")
add_dependencies(bench_stage_load bftsmpc-fusion bftsmpc-belief)

# The load target as a test (domain 32): 200 TPs x 3 candidates x 3 sources at 10 Hz for 5 s; the
# bench exits 1 unless every step's risk assessments all arrived. Fails with Fast DDS's default
# transport sizes (a burst of 600 evidence samples overflows a shared-memory port).
foreach(_t fastdds cyclonedds)
  add_test(NAME LoadStage.${_t}_200TpsEveryStepCompletes
           COMMAND bench_stage_load --domain 32 --tps 200 --candidates 3 --sources 3 --hz 10 --seconds 5
                   --transport ${_t})
  set_tests_properties(LoadStage.${_t}_200TpsEveryStepCompletes PROPERTIES TIMEOUT 120 RESOURCE_LOCK dds_domain_32)
endforeach()
# One clean-clone CI run of three (suite at -j2, 2026-12-17 18:56 UTC) lost one step's 200
# opinions (49 of 50 steps; which step was not recorded: the bench now names incomplete steps).
# The likely cause, a race in the bench, not reproduced as a loss: it started playing when both
# stages reported "ready", which a stage does on receiving the run spec, before its run endpoints
# are matched. Under load the fusion's opinion writer had 0 of 1 readers at that moment (2 of 8
# runs with six CPU hogs), and a step written before the match loses its opinions once the next
# step's replace them (keyed_latest). The bench now waits, as the scenario player does, until
# every writer has matched every reader.
