# Unit tests of the DDS-free core and the generated JSON (no DDS).
bftsmpc_gtest(test_monitor_core SOURCES test_monitor_core.cpp LIBS bftsmpc_monitor_core bftsmpc_transport)

# Process tests: start the real bftsmpc-monitor and publish to it through the transport (domains 1..9).
bftsmpc_gtest(test_monitor_process SOURCES test_monitor_process.cpp
              LIBS bftsmpc_monitor_core bftsmpc_transport TIMEOUT 120)
target_compile_definitions(test_monitor_process PRIVATE BFTSMPC_MONITOR_EXE="$<TARGET_FILE:bftsmpc-monitor>")
add_dependencies(test_monitor_process bftsmpc-monitor)
