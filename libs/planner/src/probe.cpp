#include "probe.hpp"

#include <algorithm>
#include <cmath>

namespace bftsmpc::planner::internal {

BasinProbe::BasinProbe(const OcpData& d) : d_(d), n_(d.n) {
  const double t = d.t;
  a_ << 1, t, 0, 0, 0, 1, 0, 0, 0, 0, 1, t, 0, 0, 0, 1;
  b_ << 0.5 * t * t, 0, t, 0, 0, 0.5 * t * t, 0, t;
  rows_at_.assign(static_cast<size_t>(n_) + 1, {});
  for (size_t r = 0; r < d.rows.size(); ++r) rows_at_[static_cast<size_t>(d.rows[r].k)].push_back(static_cast<int>(r));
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

// Cost (10) of the inputs plus the quadratic penalty of the violated rows and state bounds.
double BasinProbe::merit(const Eigen::VectorXd& u, double w) const {
  const Eigen::VectorXd xi = states(u);
  double f = 0.0;
  Eigen::Vector2d prev = d_.u_prev;
  for (int j = 0; j < n_; ++j) {
    const Eigen::Vector2d uj = u.segment<2>(2 * j);
    f += uj.dot(d_.r.cwiseProduct(uj)) + (uj - prev).dot(d_.s.cwiseProduct(uj - prev));
    prev = uj;
  }
  for (int k = 1; k <= n_; ++k) {
    const Eigen::Vector4d e = xi.segment<4>(4 * (k - 1)) - d_.ref;
    f += e.dot((k == n_ ? d_.p : d_.q).cwiseProduct(e));
  }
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

bool BasinProbe::newton_step(const Eigen::VectorXd& u, double w, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                             Eigen::VectorXd* step) const {
  const int n = n_;
  const Eigen::VectorXd xi = states(u);
  // Stage terms of the Gauss-Newton model: state Hessian m_hess[k] and gradient m_grad[k] at
  // k = 1..N (cost (10) and the penalty), input gradient g (2N).
  std::vector<Eigen::Matrix4d> m_hess(static_cast<size_t>(n) + 1);
  std::vector<Eigen::Vector4d> m_grad(static_cast<size_t>(n) + 1);
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector4d qk = 2.0 * (k == n ? d_.p : d_.q);
    Eigen::Matrix4d mh = qk.asDiagonal();
    Eigen::Vector4d mg = qk.cwiseProduct(xi.segment<4>(4 * (k - 1)) - d_.ref);
    const int b = 4 * (k - 1);
    for (int r : rows_at_[static_cast<size_t>(k)]) {
      const RowEval e = eval_row(d_.rows[static_cast<size_t>(r)], Eigen::Vector2d(xi(b), xi(b + 2)));
      if (e.h >= 0.0) continue;
      const Eigen::Vector4d gh(e.grad(0), 0.0, e.grad(1), 0.0);
      mg += w * e.h * gh;
      mh += w * gh * gh.transpose();
    }
    for (int c = 0; c < 3; ++c) {
      const double v = xi(b + 1 + c);
      const double l = d_.state_lo[static_cast<size_t>(k - 1)](c), h = d_.state_hi[static_cast<size_t>(k - 1)](c);
      const double viol = v < l ? v - l : (v > h ? v - h : 0.0);
      if (viol == 0.0) continue;
      mg(1 + c) += w * viol;
      mh(1 + c, 1 + c) += w;
    }
    m_hess[static_cast<size_t>(k)] = mh;
    m_grad[static_cast<size_t>(k)] = mg;
  }
  Eigen::VectorXd g(2 * n);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector2d uj = u.segment<2>(2 * j);
    const Eigen::Vector2d prev = j == 0 ? d_.u_prev : Eigen::Vector2d(u.segment<2>(2 * (j - 1)));
    Eigen::Vector2d gj = 2.0 * d_.r.cwiseProduct(uj) + 2.0 * d_.s.cwiseProduct(uj - prev);
    if (j + 1 < n) gj -= 2.0 * d_.s.cwiseProduct(Eigen::Vector2d(u.segment<2>(2 * (j + 1))) - uj);
    g.segment<2>(2 * j) = gj;
  }
  // Full gradient (adjoint): grad_j = g_j + B^T a_{j+1}, a_k = m_grad[k] + A^T a_{k+1}. Inputs at a
  // bound with the gradient pushing outwards stay fixed (projected Newton).
  std::vector<Eigen::Vector2i> free(static_cast<size_t>(n));
  {
    Eigen::Vector4d adj = Eigen::Vector4d::Zero();
    for (int j = n - 1; j >= 0; --j) {
      adj = m_grad[static_cast<size_t>(j) + 1] + a_.transpose() * adj;
      const Eigen::Vector2d grad = g.segment<2>(2 * j) + b_.transpose() * adj;
      for (int c = 0; c < 2; ++c) {
        const int i = 2 * j + c;
        free[static_cast<size_t>(j)](c) = !((u(i) <= lo(i) && grad(c) > 0.0) || (u(i) >= hi(i) && grad(c) < 0.0));
      }
    }
  }
  // Riccati recursion on z_k = (dxi_k, du_{k-1}): dxi_{k+1} = A dxi_k + B du_k; the
  // move-suppression term |du_k - du_{k-1}|^2_S couples du_k with z_k's second block. The value
  // function's matrix is kept in blocks, [P11 P12; P12^T P22] (4 + 2), and its gradient (p1, p2).
  const Eigen::Matrix2d s2 = (2.0 * d_.s).asDiagonal();
  const Eigen::Matrix2d r2 = (2.0 * d_.r).asDiagonal();
  Eigen::Matrix4d p11 = m_hess[static_cast<size_t>(n)];
  Eigen::Matrix<double, 4, 2> p12 = Eigen::Matrix<double, 4, 2>::Zero();
  Eigen::Matrix2d p22 = Eigen::Matrix2d::Zero();
  Eigen::Vector4d p1 = m_grad[static_cast<size_t>(n)];
  Eigen::Vector2d p2 = Eigen::Vector2d::Zero();
  gain_x_.resize(static_cast<size_t>(n));
  gain_u_.resize(static_cast<size_t>(n));
  ff_.resize(static_cast<size_t>(n));
  for (int j = n - 1; j >= 0; --j) {
    const Eigen::Matrix<double, 2, 4> bp = b_.transpose() * p11 + p12.transpose();
    Eigen::Matrix2d quu = r2 + s2 + bp * b_ + b_.transpose() * p12 + p22;
    Eigen::Matrix<double, 2, 4> qux = bp * a_;
    Eigen::Matrix2d quv = -s2;  // with du_{k-1}
    Eigen::Vector2d qu = g.segment<2>(2 * j) + b_.transpose() * p1 + p2;
    for (int c = 0; c < 2; ++c)
      if (!free[static_cast<size_t>(j)](c)) {
        quu.row(c).setZero();
        quu.col(c).setZero();
        quu(c, c) = 1.0;
        qux.row(c).setZero();
        quv.row(c).setZero();
        qu(c) = 0.0;
      }
    const double det = quu(0, 0) * quu(1, 1) - quu(0, 1) * quu(1, 0);
    if (!(quu(0, 0) > 0.0 && det > 0.0)) return false;
    Eigen::Matrix2d inv;
    inv << quu(1, 1) / det, -quu(0, 1) / det, -quu(1, 0) / det, quu(0, 0) / det;
    const Eigen::Matrix<double, 2, 4> kx = -inv * qux;
    const Eigen::Matrix2d ku = -inv * quv;
    const Eigen::Vector2d kf = -inv * qu;
    gain_x_[static_cast<size_t>(j)] = kx;
    gain_u_[static_cast<size_t>(j)] = ku;
    ff_[static_cast<size_t>(j)] = kf;
    const Eigen::Matrix4d p11_next = a_.transpose() * p11 * a_ + qux.transpose() * kx;
    p11 = 0.5 * (p11_next + p11_next.transpose());
    p12 = qux.transpose() * ku;
    const Eigen::Matrix2d p22_next = s2 + quv.transpose() * ku;
    p22 = 0.5 * (p22_next + p22_next.transpose());
    p1 = a_.transpose() * p1 + qux.transpose() * kf;
    p2 = quv.transpose() * kf;
    if (j >= 1) {
      p11 += m_hess[static_cast<size_t>(j)];
      p1 += m_grad[static_cast<size_t>(j)];
    }
  }
  step->resize(2 * n);
  Eigen::Vector4d dx = Eigen::Vector4d::Zero();
  Eigen::Vector2d du_prev = Eigen::Vector2d::Zero();
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector2d du =
        gain_x_[static_cast<size_t>(j)] * dx + gain_u_[static_cast<size_t>(j)] * du_prev + ff_[static_cast<size_t>(j)];
    step->segment<2>(2 * j) = du;
    dx = a_ * dx + b_ * du;
    du_prev = du;
  }
  return step->allFinite();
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
  Eigen::VectorXd step;
  for (double w : {1e2, 1e3, 1e4}) {
    double f_old = merit(u, w);  // at u, kept from the accepted line-search trial
    for (int it = 0; it < 15; ++it, ++its) {
      if (!newton_step(u, w, lo, hi, &step)) break;
      double alpha = 1.0;
      bool accepted = false;
      for (int ls = 0; ls < 10; ++ls, alpha *= 0.5) {
        const Eigen::VectorXd cand = (u + alpha * step).cwiseMax(lo).cwiseMin(hi);
        const double f_cand = merit(cand, w);
        if (f_cand < f_old) {
          accepted = (cand - u).lpNorm<Eigen::Infinity>() > 1e-5;
          u = cand;
          f_old = f_cand;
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
