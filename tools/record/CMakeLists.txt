# `bftsmpc record` / `bftsmpc replay` (docs/record.md): SQLite recordings of the DDS traffic
# (Debian's libsqlite3), registered as subcommands of the launcher. Uses the monitor's generated
# JSON glue (msg_json.hpp, canonical_topics.hpp) to serialise every topic type.
if(NOT TARGET bftsmpc_monitor_core OR NOT TARGET bftsmpc_service)
  message(STATUS "bftsmpc record/replay: skipped until the monitor core and the service library exist")
  return()
endif()
find_package(SQLite3 REQUIRED)
add_library(bftsmpc_record STATIC src/bag.cpp src/record.cpp src/replay.cpp)
target_compile_options(bftsmpc_record PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc_record PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(bftsmpc_record PUBLIC bftsmpc_monitor_core bftsmpc_transport bftsmpc_service SQLite::SQLite3 CLI11::CLI11)
