# idlc_generate() writes into the current binary dir (build/idl/cyclone), separate from the
# fastddsgen output: both generators name their header bftsmpc_wire.h.
idlc_generate(TARGET bftsmpc_wire_cyclone_idlc FILES ${BFTSMPC_IDL} DEFAULT_EXTENSIBILITY final)
add_library(bftsmpc_wire_cyclone STATIC ${GEN}/cyclone/bftsmpc_wire_cyclone_ops.cpp)
target_include_directories(bftsmpc_wire_cyclone PUBLIC ${GEN}/cyclone ${CMAKE_CURRENT_BINARY_DIR})
# PRIVATE: the generated bftsmpc_wire.c (an INTERFACE source of the idlc target) is compiled into
# this library only, not again into its consumers.
target_link_libraries(bftsmpc_wire_cyclone PRIVATE bftsmpc_wire_cyclone_idlc PUBLIC bftsmpc_msg CycloneDDS::ddsc)
