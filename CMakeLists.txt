cmake_minimum_required(VERSION 3.20) # >= 3.20 (CMP0118) or idlc_generate() outputs break a clean configure
project(bftsmpc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# Every executable lands in build/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# The one shared library of the project (libpardiso.so, libs/planner) sits next to the
# executables; $ORIGIN lets a copied bin/ directory find it without the build tree.
set(CMAKE_BUILD_RPATH "\$ORIGIN")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(BftsmpcTargets)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(CycloneDDS REQUIRED)

enable_testing()
include(GoogleTest)

# DDS-free core libraries first, then the wire contract and transport, then services and tools.
foreach(dir
    libs/common libs/belief libs/planner libs/commonroad libs/scenario
    idl libs/transport libs/service
    services/scenario services/perception_fusion services/belief services/planner services/launcher
    tools tools/monitor tools/record tests)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Configure-time guard: a core library that links a DDS package (directly or transitively) fails here.
bftsmpc_check_core_libraries_are_dds_free()

# libFuzzer targets (fuzz/, docs/testing.md): a clang build directory of their own, scripts/fuzz.sh.
option(BFTSMPC_FUZZ "Build the libFuzzer targets of fuzz/ (clang only)" OFF)
if(BFTSMPC_FUZZ)
  add_subdirectory(fuzz)
endif()
