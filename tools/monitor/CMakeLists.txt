# bftsmpc-monitor: live topic and service monitor (docs/monitor.md). Not a core library: it links
# the transport. gen_json.py (standard-library Python) writes the JSON conversions of every msg
# struct, using idl/gen_msg.py's own IDL parser, and the list of canonical topics from topics.hpp.
if(NOT TARGET bftsmpc_transport)
  message(STATUS "bftsmpc-monitor: skipped until bftsmpc_transport exists")
  return()
endif()

find_program(BFTSMPC_MONITOR_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(MONITOR_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(MONITOR_GEN_INPUTS
  ${CMAKE_CURRENT_SOURCE_DIR}/gen_json.py
  ${CMAKE_SOURCE_DIR}/idl/gen_msg.py
  ${CMAKE_SOURCE_DIR}/idl/bftsmpc_wire.idl
  ${CMAKE_SOURCE_DIR}/libs/transport/include/bftsmpc/transport/topics.hpp)
set(MONITOR_GEN_OUT
  ${MONITOR_GEN}/bftsmpc/monitor/msg_json.hpp
  ${MONITOR_GEN}/bftsmpc/monitor/canonical_topics.hpp)
add_custom_command(
  OUTPUT ${MONITOR_GEN_OUT}
  COMMAND ${BFTSMPC_MONITOR_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/gen_json.py
          ${CMAKE_SOURCE_DIR}/idl/gen_msg.py ${CMAKE_SOURCE_DIR}/idl/bftsmpc_wire.idl
          ${CMAKE_SOURCE_DIR}/libs/transport/include/bftsmpc/transport/topics.hpp ${MONITOR_GEN}
  # gen_json.py only rewrites changed files; touch so the outputs are newer than the inputs.
  COMMAND ${CMAKE_COMMAND} -E touch ${MONITOR_GEN_OUT}
  DEPENDS ${MONITOR_GEN_INPUTS}
  COMMENT "gen_json.py: msg JSON conversions and canonical topic list"
  VERBATIM)
add_custom_target(bftsmpc_monitor_gen DEPENDS ${MONITOR_GEN_OUT})

# The generated headers plus the DDS-free core (report, table, JSON); the unit tests link it too.
add_library(bftsmpc_monitor_core STATIC src/monitor_core.cpp src/graph.cpp)
add_dependencies(bftsmpc_monitor_core bftsmpc_monitor_gen)
target_compile_options(bftsmpc_monitor_core PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc_monitor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${MONITOR_GEN})
# The transport's vendor-free header only (discovery snapshot types); no DDS call in the core.
target_link_libraries(bftsmpc_monitor_core PUBLIC bftsmpc_common bftsmpc_msg bftsmpc_transport nlohmann_json::nlohmann_json spdlog::spdlog)

# --list-domains and the --domain default use the launcher's domain probe (one mechanism).
add_executable(bftsmpc-monitor src/main.cpp src/monitor.cpp ${CMAKE_SOURCE_DIR}/services/launcher/domain_probe.cpp)
target_compile_options(bftsmpc-monitor PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc-monitor PRIVATE ${CMAKE_SOURCE_DIR}/services/launcher)
target_link_libraries(bftsmpc-monitor PRIVATE bftsmpc_monitor_core bftsmpc_transport bftsmpc_service CLI11::CLI11 Threads::Threads)

add_subdirectory(tests)

# Measurement behind the --qos default (docs/monitor.md): not a test.
add_executable(bench_monitor_qos bench/qos_matrix.cpp)
target_compile_options(bench_monitor_qos PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_monitor_qos PRIVATE bftsmpc_transport)
