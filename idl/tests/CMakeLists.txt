# gen_msg.py must refuse IDL it cannot map faithfully, naming the file, line and reason.
foreach(case
    "not_final|struct S must be @final"
    "appendable|annotation @appendable is not supported here"
    "bool_sequence|sequence<boolean> is not supported"
    "missing_header|must start with 'long long source_timestamp_ns"
    "union|unsupported construct 'union'")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 expected)
  add_test(NAME gen_msg.rejects_${name}
           COMMAND ${BFTSMPC_SYSTEM_PYTHON} ${BFTSMPC_GEN_MSG} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl
                   ${CMAKE_CURRENT_BINARY_DIR}/out_${name})
  set_tests_properties(gen_msg.rejects_${name} PROPERTIES
                       PASS_REGULAR_EXPRESSION "${name}\\.idl:[0-9]+: .*${expected}" TIMEOUT 30)
endforeach()

# The generated Fast DDS getKey() after idl/patch_fastddsgen.py: reentrant, same handles.
bftsmpc_gtest(test_fastdds_getkey SOURCES test_fastdds_getkey.cpp LIBS bftsmpc_wire_fastdds TIMEOUT 60)
