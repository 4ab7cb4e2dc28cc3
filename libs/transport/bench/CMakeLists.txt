# Benchmark program (not a test): build/bin/bench_transport.
add_executable(bench_transport bench_transport.cpp)
target_compile_options(bench_transport PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_transport PRIVATE bftsmpc_transport CLI11::CLI11)
