#include "probe.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace bftsmpc::planner::internal {

BasinProbe::BasinProbe(const OcpData& d) : d_(d), n_(d.n) {
  const int nu = 2 * n_;
  const double t = d.t;
  gamma_ = Eigen::MatrixXd::Zero(4 * n_, nu);
  free_ = Eigen::VectorXd::Zero(4 * n_);
  for (int k = 1; k <= n_; ++k) {
    const double tk = k * t;
    free_.segment<4>(4 * (k - 1)) = Eigen::Vector4d(d.xi0(0) + tk * d.xi0(1), d.xi0(1), d.xi0(2) + tk * d.xi0(3), d.xi0(3));
    for (int j = 0; j < k; ++j) {
      const double g = t * t * (k - j - 0.5);
      gamma_(4 * (k - 1) + 0, 2 * j) = g;
      gamma_(4 * (k - 1) + 1, 2 * j) = t;
      gamma_(4 * (k - 1) + 2, 2 * j + 1) = g;
      gamma_(4 * (k - 1) + 3, 2 * j + 1) = t;
    }
  }
  Eigen::VectorXd qbar(4 * n_), rref(4 * n_);
  for (int k = 1; k <= n_; ++k) {
    qbar.segment<4>(4 * (k - 1)) = (k == n_) ? d.p : d.q;
    rref.segment<4>(4 * (k - 1)) = d.ref;
  }
  Eigen::MatrixXd dm = Eigen::MatrixXd::Identity(nu, nu);
  for (int i = 2; i < nu; ++i) dm(i, i - 2) = -1.0;
  Eigen::VectorXd rbar(nu), sbar(nu), d0 = Eigen::VectorXd::Zero(nu);
  for (int j = 0; j < n_; ++j) rbar.segment<2>(2 * j) = d.r, sbar.segment<2>(2 * j) = d.s;
  d0.segment<2>(0) = d.u_prev;
  const Eigen::VectorXd e0 = free_ - rref;
  h_cost_ = 2.0 * (gamma_.transpose() * qbar.asDiagonal() * gamma_ + Eigen::MatrixXd(rbar.asDiagonal()) +
                   dm.transpose() * sbar.asDiagonal() * dm);
  c_cost_ = 2.0 * (gamma_.transpose() * qbar.asDiagonal() * e0 - dm.transpose() * sbar.asDiagonal() * d0);
  f0_ = e0.dot(qbar.asDiagonal() * e0) + d0.dot(sbar.asDiagonal() * d0);
}

Eigen::VectorXd BasinProbe::states(const Eigen::VectorXd& u) const {
  const double t = d_.t;
  Eigen::VectorXd xi(4 * n_);
  Eigen::Vector4d s = d_.xi0;
  for (int k = 0; k < n_; ++k) {
    const double ax = u(2 * k), ay = u(2 * k + 1);
    s = Eigen::Vector4d(s(0) + t * s(1) + 0.5 * t * t * ax, s(1) + t * ax, s(2) + t * s(3) + 0.5 * t * t * ay, s(3) + t * ay);
    xi.segment<4>(4 * k) = s;
  }
  return xi;
}

double BasinProbe::merit(const Eigen::VectorXd& u, double w) const {
  const Eigen::VectorXd xi = states(u);
  double f = 0.5 * u.dot(h_cost_ * u) + c_cost_.dot(u) + f0_;
  for (const auto& row : d_.rows) {
    const int b = 4 * (row.k - 1);
    const double h = eval_row(row, Eigen::Vector2d(xi(b), xi(b + 2))).h;
    if (h < 0.0) f += 0.5 * w * h * h;
  }
  for (int k = 1; k <= n_; ++k)
    for (int c = 0; c < 3; ++c) {
      const double v = xi(4 * (k - 1) + 1 + c);
      const double lo = d_.state_lo[static_cast<size_t>(k - 1)](c), hi = d_.state_hi[static_cast<size_t>(k - 1)](c);
      if (v < lo) f += 0.5 * w * (lo - v) * (lo - v);
      if (v > hi) f += 0.5 * w * (v - hi) * (v - hi);
    }
  return f;
}

std::vector<Eigen::Vector2d> BasinProbe::run(const std::vector<Eigen::Vector2d>& u0, int* iterations) const {
  const int nu = 2 * n_;
  Eigen::VectorXd u(nu), lo(nu), hi(nu);
  for (int j = 0; j < n_; ++j) {
    u.segment<2>(2 * j) = u0[static_cast<size_t>(j)];
    lo.segment<2>(2 * j) = d_.u_lo;
    hi.segment<2>(2 * j) = d_.u_hi;
  }
  u = u.cwiseMax(lo).cwiseMin(hi);
  int its = 0;
  // The gradients of the violated penalty terms, one row each: the Gauss-Newton Hessian adds
  // w G^T G in one rank-k update (per-row outer products were a third of a step's time at N = 25).
  Eigen::MatrixXd g_rows(static_cast<Eigen::Index>(d_.rows.size()) + 3 * n_, nu);
  for (double w : {1e2, 1e3, 1e4}) {
    for (int it = 0; it < 15; ++it, ++its) {
      const Eigen::VectorXd xi = states(u);
      Eigen::VectorXd grad = h_cost_ * u + c_cost_;
      Eigen::MatrixXd hess = h_cost_;
      Eigen::Index violated = 0;
      for (const auto& row : d_.rows) {
        const int b = 4 * (row.k - 1);
        const RowEval e = eval_row(row, Eigen::Vector2d(xi(b), xi(b + 2)));
        if (e.h >= 0.0) continue;
        // d h / d u = grad_x * Gamma(x row) + grad_y * Gamma(y row)
        const Eigen::VectorXd gh = e.grad(0) * gamma_.row(b).transpose() + e.grad(1) * gamma_.row(b + 2).transpose();
        grad += w * e.h * gh;
        g_rows.row(violated++) = gh.transpose();
      }
      for (int k = 1; k <= n_; ++k)
        for (int c = 0; c < 3; ++c) {
          const int r = 4 * (k - 1) + 1 + c;
          const double v = xi(r);
          const double l = d_.state_lo[static_cast<size_t>(k - 1)](c), h = d_.state_hi[static_cast<size_t>(k - 1)](c);
          const double viol = v < l ? v - l : (v > h ? v - h : 0.0);
          if (viol == 0.0) continue;
          grad += w * viol * gamma_.row(r).transpose();
          g_rows.row(violated++) = gamma_.row(r);
        }
      if (violated > 0) {
        hess.selfadjointView<Eigen::Lower>().rankUpdate(g_rows.topRows(violated).transpose(), w);
        hess.triangularView<Eigen::StrictlyUpper>() = hess.transpose();
      }
      // Inputs at a bound with the gradient pushing outwards stay fixed (projected Newton).
      for (int i = 0; i < nu; ++i)
        if ((u(i) <= lo(i) && grad(i) > 0.0) || (u(i) >= hi(i) && grad(i) < 0.0)) {
          hess.row(i).setZero();
          hess.col(i).setZero();
          hess(i, i) = 1.0;
          grad(i) = 0.0;
        }
      // hess is positive definite (R > 0 in h_cost_, the penalty terms and the fixed rows add
      // semidefinite ones): Cholesky, blocked, about twice as fast as the pivoted LDL^T.
      const Eigen::LLT<Eigen::MatrixXd> chol(hess);
      if (chol.info() != Eigen::Success) break;
      const Eigen::VectorXd step = -chol.solve(grad);
      if (!step.allFinite()) break;
      const double f_old = merit(u, w);
      double alpha = 1.0;
      bool accepted = false;
      for (int ls = 0; ls < 10; ++ls, alpha *= 0.5) {
        const Eigen::VectorXd cand = (u + alpha * step).cwiseMax(lo).cwiseMin(hi);
        if (merit(cand, w) < f_old) {
          accepted = (cand - u).lpNorm<Eigen::Infinity>() > 1e-5;
          u = cand;
          break;
        }
      }
      if (!accepted) break;
    }
  }
  if (iterations != nullptr) *iterations = its;
  std::vector<Eigen::Vector2d> out(static_cast<size_t>(n_));
  for (int j = 0; j < n_; ++j) out[static_cast<size_t>(j)] = u.segment<2>(2 * j);
  return out;
}

}  // namespace bftsmpc::planner::internal
