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
# Debian's Cyclone DDS keeps its DDS Security plugins outside the loader's path
# (/usr/lib/<arch>/libddsc0debian/): the backend names them by absolute path.
target_compile_definitions(bftsmpc_transport PRIVATE
  BFTSMPC_CYCLONE_SECURITY_AUTH="$<TARGET_FILE:CycloneDDS::dds_security_auth>"
  BFTSMPC_CYCLONE_SECURITY_AC="$<TARGET_FILE:CycloneDDS::dds_security_ac>"
  BFTSMPC_CYCLONE_SECURITY_CRYPTO="$<TARGET_FILE:CycloneDDS::dds_security_crypto>")

add_subdirectory(tests)
add_subdirectory(bench)
