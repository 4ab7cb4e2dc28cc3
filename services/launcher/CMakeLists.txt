if(NOT TARGET bftsmpc_service)
  return()
endif()
add_executable(bftsmpc main.cpp domain_probe.cpp output_dir.cpp)
target_compile_options(bftsmpc PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bftsmpc PRIVATE bftsmpc_service bftsmpc_scenario CLI11::CLI11 nlohmann_json::nlohmann_json)
# `bftsmpc record` / `bftsmpc replay` (tools/record, configured later; resolved at generation).
target_link_libraries(bftsmpc PRIVATE bftsmpc_record)

# Benchmark program (not a test): throughput of sharded fusion and belief (docs/BENCHMARKS.md).
add_executable(bench_shards bench_shards.cpp)
target_compile_options(bench_shards PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_shards PRIVATE bftsmpc_service bftsmpc_scenario CLI11::CLI11)
add_dependencies(bench_shards bftsmpc-fusion bftsmpc-belief)
