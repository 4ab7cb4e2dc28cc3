# SMPC planner core: DDS-free. Ipopt is a PRIVATE dependency (the adapter lives in src/).
bftsmpc_core_library(bftsmpc_planner
  src/config.cpp
  src/size_law.cpp
  src/prediction.cpp)
target_link_libraries(bftsmpc_planner PUBLIC bftsmpc_common Eigen3::Eigen PRIVATE PkgConfig::IPOPT)
