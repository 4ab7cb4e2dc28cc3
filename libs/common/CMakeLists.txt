bftsmpc_core_library(bftsmpc_common src/common.cpp)
bftsmpc_gtest(test_common SOURCES tests/test_common.cpp LIBS bftsmpc_common)
