# Benchmark program (not a test): build/bin/bench_transport.
add_executable(bench_transport bench_transport.cpp)
target_compile_options(bench_transport PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_transport PRIVATE bftsmpc_transport CLI11::CLI11)
# Experiment program (not a test): build/bin/shm_restart_probe, driven by shm_restart_probe.sh.
add_executable(shm_restart_probe shm_restart_probe.cpp)
target_compile_options(shm_restart_probe PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(shm_restart_probe PRIVATE bftsmpc_transport)
