add_subdirectory(bftsmpc_tool)
add_subdirectory(load)
