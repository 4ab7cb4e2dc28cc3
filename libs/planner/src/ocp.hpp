#pragma once
// Internal: the SMPC optimal control problem as an NLP in two formulations, without Ipopt.
// The Ipopt adapter (ipopt_adapter.hpp) forwards its TNLP callbacks here; the tests check these
// derivatives against finite differences.
//
// Soft collision row r (TP x candidate x step k): h_r(p_k) + s_r >= 0, s_r >= 0, cost += rho*s_r.
//  (a) confidence region:    h(p) = d^T A d - 1,                       d = p - mu
//  (b) linearised Gaussian:  h(p) = d^T A d - 1 - c*sqrt(d^T W d + eps), W = 4 A Sigma A, c = Phi^-1(beta)

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "bftsmpc/planner/config.hpp"

namespace bftsmpc::planner::internal {

struct CollisionRow {
  int k = 1;  ///< prediction step 1..N
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  SizeLaw law = SizeLaw::confidence_region;
  Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d w = Eigen::Matrix2d::Zero();
  double c = 0.0;
  int tp_index = 0;
  int tp_id = 0;
  int candidate_index = 0;
};

/// Identity of a variable or constraint across control steps, for the warm start: the entry with
/// key(kind, comp, tp, cand, k) now takes the previous step's key(kind, comp, tp, cand, k + 1).
enum class KeyKind : uint64_t { input = 1, state = 2, slack = 3, collision = 4, state_bound = 5, dynamics = 6 };
inline uint64_t make_key(KeyKind kind, int comp, int tp_id, int cand, int k) {
  return (static_cast<uint64_t>(kind) << 56) | (static_cast<uint64_t>(comp & 0xff) << 48) |
         (static_cast<uint64_t>(static_cast<uint32_t>(tp_id)) << 16) | (static_cast<uint64_t>(cand & 0xff) << 8) |
         static_cast<uint64_t>(k & 0xff);
}
inline int key_step(uint64_t key) { return static_cast<int>(key & 0xff); }
inline uint64_t key_with_step(uint64_t key, int k) { return (key & ~uint64_t{0xff}) | static_cast<uint64_t>(k & 0xff); }

struct RowEval {
  double h = 0.0;
  Eigen::Vector2d grad = Eigen::Vector2d::Zero();
  Eigen::Matrix2d hess = Eigen::Matrix2d::Zero();
};
RowEval eval_row(const CollisionRow& row, const Eigen::Vector2d& p);

struct OcpData {
  int n = 8;
  double t = 0.2;
  Eigen::Vector4d xi0 = Eigen::Vector4d::Zero();
  Eigen::Vector2d u_prev = Eigen::Vector2d::Zero();
  Eigen::Vector4d ref = Eigen::Vector4d::Zero();  ///< [0, v_ref, y_lane, 0]
  Eigen::Vector4d q = Eigen::Vector4d::Zero(), p = Eigen::Vector4d::Zero();
  Eigen::Vector2d r = Eigen::Vector2d::Ones(), s = Eigen::Vector2d::Zero();
  Eigen::Vector2d u_lo = Eigen::Vector2d::Constant(-1), u_hi = Eigen::Vector2d::Constant(1);
  std::vector<Eigen::Vector3d> state_lo, state_hi;  ///< (v_x, y, v_y) at k = 1..N
  std::vector<CollisionRow> rows;
  double slack_penalty = 1e4;
};

/// States xi_0..xi_N of the double integrator from xi0 under inputs u_0..u_{N-1}.
std::vector<Eigen::Vector4d> rollout(const Eigen::Vector4d& xi0, const std::vector<Eigen::Vector2d>& u, double t);
/// Cost (10) without slack penalty.
double cost10(const OcpData& d, const std::vector<Eigen::Vector2d>& u, const std::vector<Eigen::Vector4d>& xi);

/// A formulation of the OCP as an NLP: min f(z) s.t. g_l <= g(z) <= g_u, z_l <= z <= z_u, with the
/// lower triangle of the Lagrangian Hessian in triplet form. Sizes fixed at construction.
class Ocp {
 public:
  virtual ~Ocp() = default;
  virtual int n_vars() const = 0;
  virtual int n_cons() const = 0;
  virtual int nnz_jac() const = 0;
  virtual int nnz_hess() const = 0;
  virtual void bounds(double* z_l, double* z_u, double* g_l, double* g_u) const = 0;
  virtual double f(const double* z) const = 0;
  virtual void grad_f(const double* z, double* grad) const = 0;
  virtual void g(const double* z, double* g) const = 0;
  virtual void jac_structure(int* rows, int* cols) const = 0;
  virtual void jac_values(const double* z, double* values) const = 0;
  virtual void hess_structure(int* rows, int* cols) const = 0;
  virtual void hess_values(const double* z, double obj_factor, const double* lambda, double* values) const = 0;
  /// A starting point from an input sequence (states by rollout, slacks = max(0, -h)).
  virtual void initial_point(const std::vector<Eigen::Vector2d>& u, double* z) const = 0;
  /// Inputs and slacks of a point.
  virtual std::vector<Eigen::Vector2d> inputs(const double* z) const = 0;
  virtual std::vector<double> slacks(const double* z) const = 0;
  /// True for formulations whose equality constraints are linear (Ipopt jac_c_constant).
  virtual bool linear_equalities() const = 0;
  virtual bool has_equalities() const = 0;
  /// Warm-start keys of every variable and constraint (sizes n_vars(), n_cons()).
  virtual std::vector<uint64_t> var_keys() const = 0;
  virtual std::vector<uint64_t> con_keys() const = 0;
};

std::unique_ptr<Ocp> make_ocp(const OcpData& data, Formulation formulation);

}  // namespace bftsmpc::planner::internal
