bftsmpc_core_library(bftsmpc_common src/common.cpp src/yaml_reader.cpp)
# yaml-cpp is PUBLIC: bftsmpc/common/yaml_reader.hpp hands out YAML::Node.
target_link_libraries(bftsmpc_common PUBLIC yaml-cpp)
bftsmpc_gtest(test_common SOURCES tests/test_common.cpp LIBS bftsmpc_common)
bftsmpc_gtest(test_yaml_reader SOURCES tests/test_yaml_reader.cpp LIBS bftsmpc_common)
