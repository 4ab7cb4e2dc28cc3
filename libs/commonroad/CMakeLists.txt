# bftsmpc_commonroad: reader of CommonRoad XML scenario files (2018b, 2020a) and the lanelet graph
# (routes, lane candidates). DDS-free core; the conversion to the scenario model is in
# libs/scenario (src/commonroad_import.cpp), which links this library.
find_package(pugixml REQUIRED)

bftsmpc_core_library(bftsmpc_commonroad src/reader.cpp src/lanelet_graph.cpp)
target_link_libraries(bftsmpc_commonroad PUBLIC bftsmpc_common PRIVATE pugixml::pugixml)

bftsmpc_gtest(test_commonroad
  SOURCES tests/test_reader.cpp tests/test_lanelet_graph.cpp
  LIBS bftsmpc_commonroad)
target_compile_definitions(test_commonroad PRIVATE
  BFTSMPC_COMMONROAD_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
  BFTSMPC_COMMONROAD_SCENARIOS="${CMAKE_SOURCE_DIR}/scenarios/commonroad")
