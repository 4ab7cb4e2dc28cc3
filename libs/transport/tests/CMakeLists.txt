# One process links both backends: the interop tests run Fast DDS and Cyclone side by side.
bftsmpc_gtest(test_transport SOURCES test_transport.cpp LIBS bftsmpc_transport TIMEOUT 120)
