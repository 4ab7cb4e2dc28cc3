# bftsmpc-tool: the belief-function core on the command line (JSON Lines on stdin/stdout).
add_library(bftsmpc_tool_protocol STATIC protocol.cpp)
target_compile_options(bftsmpc_tool_protocol PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc_tool_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bftsmpc_tool_protocol PUBLIC bftsmpc_belief PRIVATE nlohmann_json::nlohmann_json)

add_executable(bftsmpc_tool main.cpp)
target_compile_options(bftsmpc_tool PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bftsmpc_tool PRIVATE bftsmpc_tool_protocol CLI11::CLI11)
set_target_properties(bftsmpc_tool PROPERTIES OUTPUT_NAME bftsmpc-tool)

# Drives the real binary through a pipe (the tool's protocol as users see it).
bftsmpc_gtest(test_bftsmpc_tool SOURCES tests/test_tool.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_bftsmpc_tool PRIVATE BFTSMPC_TOOL_PATH="$<TARGET_FILE:bftsmpc_tool>")
add_dependencies(test_bftsmpc_tool bftsmpc_tool)
