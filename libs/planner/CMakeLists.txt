# libpardiso.so: Eigen's sparse LDL^T behind the PARDISO 4.x entry points that Ipopt 3.11 loads
# (PlannerConfig::linear_solver = eigen_ldlt; kkt/kkt_ldlt.h says why it must carry that soname).
# Shared, because Ipopt finds it with dlopen("libpardiso.so"); written next to the executables
# (build/bin, with $ORIGIN in their RUNPATH) so that bin/ can be copied as a whole. Only the C
# entry points are exported (hidden visibility), not the Eigen instantiations.
add_library(bftsmpc_kkt_ldlt SHARED kkt/kkt_ldlt.cpp)
set_target_properties(bftsmpc_kkt_ldlt PROPERTIES
  OUTPUT_NAME pardiso
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(bftsmpc_kkt_ldlt PRIVATE ${BFTSMPC_WARNINGS})
target_include_directories(bftsmpc_kkt_ldlt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/kkt)
target_link_libraries(bftsmpc_kkt_ldlt PRIVATE Eigen3::Eigen)
target_link_options(bftsmpc_kkt_ldlt PRIVATE -Wl,--no-undefined)

# SMPC planner core: DDS-free. Ipopt is a PRIVATE dependency (the adapter lives in src/).
bftsmpc_core_library(bftsmpc_planner
  src/config.cpp
  src/config_yaml.cpp
  src/size_law.cpp
  src/prediction.cpp
  src/ocp.cpp
  src/ipopt_adapter.cpp
  src/probe.cpp
  src/failsafe.cpp
  src/planner.cpp)
target_link_libraries(bftsmpc_planner PUBLIC bftsmpc_common Eigen3::Eigen
  PRIVATE PkgConfig::IPOPT Threads::Threads bftsmpc_kkt_ldlt ${CMAKE_DL_LIBS})

bftsmpc_gtest(test_planner
  SOURCES tests/test_config.cpp tests/test_prediction.cpp tests/test_derivatives.cpp tests/test_planner.cpp
          tests/test_kkt_ldlt.cpp tests/test_deadline.cpp tests/test_ipopt_reuse.cpp tests/test_probe.cpp
  LIBS bftsmpc_planner bftsmpc_kkt_ldlt
  TIMEOUT 120)
target_include_directories(test_planner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The same suite again with the other linear solver (test_planner.cpp: base_config() reads the
# variable), so that every closed-loop test runs with both; the plain run uses the config default.
gtest_discover_tests(test_planner TEST_PREFIX "mumps." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 ENVIRONMENT "BFTSMPC_TEST_LINEAR_SOLVER=mumps")

# Planner settings from YAML: every PlannerConfig field, the shipped example, the messages.
bftsmpc_gtest(test_planner_config_yaml
  SOURCES tests/test_config_yaml.cpp
  LIBS bftsmpc_planner)
target_compile_definitions(test_planner_config_yaml PRIVATE
  BFTSMPC_PLANNER_SETTINGS_EXAMPLE="${CMAKE_SOURCE_DIR}/deploy/config/planner_settings.example.yaml")

# Degraded-step safety (collision constraints cannot all be met), public API only.
bftsmpc_gtest(test_planner_degraded
  SOURCES tests/test_degraded_safety.cpp
  LIBS bftsmpc_planner
  TIMEOUT 120)
gtest_discover_tests(test_planner_degraded TEST_PREFIX "mumps." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 ENVIRONMENT "BFTSMPC_TEST_LINEAR_SOLVER=mumps")

# The fail-safe choice's internals (src/failsafe.hpp) on hand-made inputs: no solver involved.
bftsmpc_gtest(test_planner_failsafe
  SOURCES tests/test_failsafe.cpp
  LIBS bftsmpc_planner
  TIMEOUT 60)
target_include_directories(test_planner_failsafe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# The KKT solver the production executables get (linked like them: bftsmpc_planner only), and a
# foreign libpardiso.so shadowing ours through LD_LIBRARY_PATH (tests/test_foreign_pardiso.cpp).
add_library(bftsmpc_fake_pardiso SHARED tests/fake_pardiso.c)
set_target_properties(bftsmpc_fake_pardiso PROPERTIES OUTPUT_NAME pardiso
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fake-pardiso)
bftsmpc_gtest(test_planner_foreign_pardiso
  SOURCES tests/test_foreign_pardiso.cpp
  LIBS bftsmpc_planner)
add_dependencies(test_planner_foreign_pardiso bftsmpc_fake_pardiso)
add_test(NAME foreign_pardiso.LinkedKktSolver
  COMMAND ${CMAKE_COMMAND} -E env LD_LIBRARY_PATH=${CMAKE_BINARY_DIR}/fake-pardiso BFTSMPC_EXPECT_FOREIGN_PARDISO=1
          $<TARGET_FILE:test_planner_foreign_pardiso>)
set_tests_properties(foreign_pardiso.LinkedKktSolver PROPERTIES TIMEOUT 60)

add_executable(bench_planner bench/bench_planner.cpp)
target_compile_options(bench_planner PRIVATE ${BFTSMPC_WARNINGS})
target_link_libraries(bench_planner PRIVATE bftsmpc_planner nlohmann_json::nlohmann_json CLI11::CLI11)
