# bftsmpc_service: service plumbing (strict YAML config, signals, logging, transport choice,
# heartbeat) and the core <-> wire codec. NOT a core library: it links the transport.
if(NOT (TARGET bftsmpc_transport AND TARGET bftsmpc_scenario))
  message(STATUS "bftsmpc_service: skipped until bftsmpc_transport and bftsmpc_scenario exist")
  return()
endif()

add_library(bftsmpc_service STATIC src/config.cpp src/runtime.cpp src/codec.cpp src/app.cpp src/paths.cpp src/shard.cpp src/reader_match.cpp)
target_compile_definitions(bftsmpc_service PRIVATE BFTSMPC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_library(bftsmpc::service ALIAS bftsmpc_service)
target_compile_options(bftsmpc_service PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bftsmpc_service
  PUBLIC bftsmpc_transport bftsmpc_scenario bftsmpc_belief bftsmpc_planner bftsmpc_common yaml-cpp spdlog::spdlog CLI11::CLI11
         Threads::Threads)
