# A core library that links a DDS package: configuring this project must fail.
cmake_minimum_required(VERSION 3.20)
project(guard_bad CXX)
list(APPEND CMAKE_MODULE_PATH ${BFTSMPC_CMAKE_DIR})
include(BftsmpcTargets)
find_package(fastrtps 2.9 REQUIRED)
file(WRITE ${CMAKE_BINARY_DIR}/core.cpp "int core() { return 1; }\n")
file(WRITE ${CMAKE_BINARY_DIR}/mid.cpp "int mid() { return 2; }\n")
# Transitive: core -> mid -> fastrtps.
add_library(mid STATIC ${CMAKE_BINARY_DIR}/mid.cpp)
target_link_libraries(mid PUBLIC fastrtps)
bftsmpc_core_library(core ${CMAKE_BINARY_DIR}/core.cpp)
target_link_libraries(core PRIVATE mid)
bftsmpc_check_core_libraries_are_dds_free()
