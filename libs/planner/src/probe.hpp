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

  /// The projected Gauss-Newton step at inputs u (2N, within [lo, hi]) for penalty weight w:
  /// the minimiser of the quadratic model of merit() over the inputs that are not at a bound
  /// with the gradient pushing outwards (those keep a zero step). Computed stage-wise by a
  /// Riccati recursion in O(N) (the dense 2N x 2N Gauss-Newton matrix and its Cholesky
  /// factorisation were ~30 % of a step at N = 25). False if the model is not positive definite
  /// or the step is not finite.
  bool newton_step(const Eigen::VectorXd& u, double w, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                   Eigen::VectorXd* step) const;
  /// Cost (10) of inputs u (2N) plus w/2 times the squared violations of the rows and state bounds.
  double merit(const Eigen::VectorXd& u, double w) const;

 private:
  /// The states at k = 1..N by rolling the double integrator out.
  Eigen::VectorXd states(const Eigen::VectorXd& u) const;
  const OcpData& d_;
  int n_;
  Eigen::Matrix4d a_;                       // xi_{k+1} = A xi_k + B u_k
  Eigen::Matrix<double, 4, 2> b_;
  std::vector<std::vector<int>> rows_at_;   // indices of the rows at step k = 0..N
  // The Riccati gains of the last newton_step (kept to reuse their memory).
  mutable std::vector<Eigen::Matrix<double, 2, 4>> gain_x_;
  mutable std::vector<Eigen::Matrix2d> gain_u_;
  mutable std::vector<Eigen::Vector2d> ff_;
};

}  // namespace bftsmpc::planner::internal
