// slurm_test_cluster BASE: starts the private single-node Slurm cluster of slurm_cluster.hpp in
// BASE, prints "SLURM_CONF=BASE/slurm.conf" (or the reason it cannot start, exit 1), and stops
// it by PID when its standard input reaches end of file. For benchmarks (docs/BENCHMARKS.md).
#include <iostream>
#include <string>

#include "slurm_cluster.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: slurm_test_cluster BASE_DIR\n";
    return 2;
  }
  std::filesystem::create_directories(argv[1]);
  bftsmpc::test::SlurmCluster cluster(std::filesystem::absolute(argv[1]).string());
  if (auto st = cluster.start(); !st) {
    std::cerr << st.error().message << "\n";
    return 1;
  }
  std::cout << "SLURM_CONF=" << cluster.conf() << std::endl;
  for (std::string line; std::getline(std::cin, line);) {
  }
  cluster.stop();
  return 0;
}
