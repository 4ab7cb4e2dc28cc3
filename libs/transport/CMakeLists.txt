# bftsmpc_transport: the vendor-free typed pub/sub API (include/bftsmpc/transport/) with the
# Fast DDS and Cyclone DDS backends (src/). Services link bftsmpc::transport only; its public
# headers need bftsmpc_common and the generated bftsmpc/msg/messages.hpp, nothing from a vendor.
add_library(bftsmpc_transport STATIC
  src/transport.cpp
  src/fastdds_backend.cpp
  src/cyclone_backend.cpp)
add_library(bftsmpc::transport ALIAS bftsmpc_transport)
target_compile_options(bftsmpc_transport PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bftsmpc_transport
  PUBLIC bftsmpc_common bftsmpc_msg Threads::Threads
  PRIVATE bftsmpc_wire_fastdds bftsmpc_wire_cyclone)

add_subdirectory(tests)
add_subdirectory(bench)
