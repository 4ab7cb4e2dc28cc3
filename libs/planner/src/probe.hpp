#pragma once
// Internal: a cheap local solver that tells which basin an initial guess falls into, so that
// Ipopt (whose fixed cost per iteration dominates on this problem size) runs only from the most
// promising guesses. Single shooting on the inputs; the collision rows and state bounds enter as
// a quadratic penalty with a growing weight; input bounds by projection; Gauss-Newton steps with
// a backtracking line search. Its result is never returned as a plan: Ipopt polishes it.

#include <Eigen/Core>
#include <vector>

#include "ocp.hpp"

namespace bftsmpc::planner::internal {

class BasinProbe {
 public:
  explicit BasinProbe(const OcpData& data);
  /// Local minimiser of the penalised problem from u0; iterations counted in *iterations.
  std::vector<Eigen::Vector2d> run(const std::vector<Eigen::Vector2d>& u0, int* iterations) const;

 private:
  double merit(const Eigen::VectorXd& u, double w) const;
  /// The states at k = 1..N (= free_ + gamma_ u) by rolling the double integrator out: O(N)
  /// instead of the dense O(N^2) product.
  Eigen::VectorXd states(const Eigen::VectorXd& u) const;
  const OcpData& d_;
  int n_;
  Eigen::MatrixXd gamma_;     // 4N x 2N: states at k = 1..N
  Eigen::VectorXd free_;      // 4N: free response
  Eigen::MatrixXd h_cost_;    // 2N x 2N
  Eigen::VectorXd c_cost_;    // 2N
  double f0_ = 0.0;
};

}  // namespace bftsmpc::planner::internal
