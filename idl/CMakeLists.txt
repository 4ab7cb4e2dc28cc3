# The wire contract. Everything derived from bftsmpc_wire.idl is generated into the build tree,
# never committed:
#   bftsmpc_msg          INTERFACE, DDS-free: bftsmpc/msg/messages.hpp (plain structs, gen_msg.py)
#   bftsmpc_wire_fastdds STATIC: fastddsgen classes + msg<->Fast DDS converters (gen_msg.py)
#   bftsmpc_wire_cyclone STATIC: idlc C types/descriptors + msg<->Cyclone converters (gen_msg.py)
# Only libs/transport links the two wire_* libraries.

set(BFTSMPC_IDL ${CMAKE_CURRENT_SOURCE_DIR}/bftsmpc_wire.idl)
set(BFTSMPC_GEN_MSG ${CMAKE_CURRENT_SOURCE_DIR}/gen_msg.py)
set(GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)

# gen_msg.py runs at configure time (and again whenever the IDL or the script changes: CMake
# re-configures), so the plain header exists as soon as the project is configured and every
# consumer can include it without build-order dependencies. It only rewrites changed files.
find_program(BFTSMPC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT BFTSMPC_SYSTEM_PYTHON)
  find_program(BFTSMPC_SYSTEM_PYTHON python3 REQUIRED)
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${BFTSMPC_IDL} ${BFTSMPC_GEN_MSG})
execute_process(
  COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${BFTSMPC_GEN_MSG} ${BFTSMPC_IDL} ${GEN}
  RESULT_VARIABLE gen_rc
  ERROR_VARIABLE gen_err)
if(NOT gen_rc EQUAL 0)
  message(FATAL_ERROR "idl/gen_msg.py failed on ${BFTSMPC_IDL}:\n${gen_err}")
endif()

add_library(bftsmpc_msg INTERFACE)
add_library(bftsmpc::msg ALIAS bftsmpc_msg)
target_include_directories(bftsmpc_msg INTERFACE ${GEN}/include)

# --- Fast DDS: fastddsgen at build time (no -typeobject, no -typeros2: interop with Cyclone).
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(FGEN ${GEN}/fastdds)
set(FGEN_OUT ${FGEN}/bftsmpc_wire.cxx ${FGEN}/bftsmpc_wirePubSubTypes.cxx
             ${FGEN}/bftsmpc_wire.h ${FGEN}/bftsmpc_wirePubSubTypes.h)
add_custom_command(
  OUTPUT ${FGEN_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FGEN}
  COMMAND ${FASTDDSGEN} -replace -d ${FGEN} ${BFTSMPC_IDL}
  # The generated getKey() shares one key buffer between threads: made reentrant in place.
  COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/patch_fastddsgen.py
          ${FGEN}/bftsmpc_wirePubSubTypes.cxx
  DEPENDS ${BFTSMPC_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/patch_fastddsgen.py
  COMMENT "fastddsgen bftsmpc_wire.idl"
  VERBATIM)
# One target runs the generator, once, before anything of bftsmpc_wire_fastdds compiles: with the
# outputs only as sources, make -j could compile bftsmpc_wire_fastdds_ops.cpp (which includes the
# generated headers) before fastddsgen had run, or run fastddsgen twice at once.
add_custom_target(bftsmpc_wire_fastdds_gen DEPENDS ${FGEN_OUT})
add_library(bftsmpc_wire_fastdds STATIC
  ${FGEN}/bftsmpc_wire.cxx ${FGEN}/bftsmpc_wirePubSubTypes.cxx ${FGEN}/bftsmpc_wire_fastdds_ops.cpp)
add_dependencies(bftsmpc_wire_fastdds bftsmpc_wire_fastdds_gen)
target_include_directories(bftsmpc_wire_fastdds PUBLIC ${FGEN})
target_link_libraries(bftsmpc_wire_fastdds PUBLIC bftsmpc_msg fastrtps fastcdr)

# --- Cyclone DDS: idlc through idlc_generate() (C, final extensibility by default).
add_subdirectory(cyclone)
add_subdirectory(tests)
