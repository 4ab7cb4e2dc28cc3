#include "ocp.hpp"

#include <array>
#include <cmath>
#include <map>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::planner::internal {

namespace {
constexpr double kInf = 2e19;            // Ipopt treats |bound| >= 1e19 as infinite
constexpr double kSqrtRegularisation = 1e-8;  // keeps sqrt(d^T W d) differentiable at d = 0
}  // namespace

RowEval eval_row(const CollisionRow& row, const Eigen::Vector2d& p) {
  RowEval e;
  const Eigen::Vector2d d = p - row.mu;
  const Eigen::Vector2d ad = row.a * d;
  e.h = d.dot(ad) - 1.0;
  e.grad = 2.0 * ad;
  e.hess = 2.0 * row.a;
  if (row.law == SizeLaw::linearized_gaussian) {
    const Eigen::Vector2d wd = row.w * d;
    const double q = d.dot(wd) + kSqrtRegularisation;
    const double sq = std::sqrt(q);
    e.h -= row.c * sq;
    e.grad -= row.c * wd / sq;
    e.hess -= row.c * (row.w / sq - wd * wd.transpose() / (q * sq));
  }
  return e;
}

namespace {

// rollout() into xi (resized to u.size() + 1), so that a caller can keep the buffer.
void rollout_into(const Eigen::Vector4d& xi0, const std::vector<Eigen::Vector2d>& u, double t,
                  std::vector<Eigen::Vector4d>& xi) {
  xi.resize(u.size() + 1);
  xi[0] = xi0;
  const double h = 0.5 * t * t;
  for (size_t k = 0; k < u.size(); ++k) {
    const Eigen::Vector4d& s = xi[k];
    const Eigen::Vector2d& uk = u[k];
    xi[k + 1] = Eigen::Vector4d(s(0) + t * s(1) + h * uk(0), s(1) + t * uk(0), s(2) + t * s(3) + h * uk(1), s(3) + t * uk(1));
  }
}

}  // namespace

std::vector<Eigen::Vector4d> rollout(const Eigen::Vector4d& xi0, const std::vector<Eigen::Vector2d>& u, double t) {
  std::vector<Eigen::Vector4d> xi;
  rollout_into(xi0, u, t, xi);
  return xi;
}

double cost10(const OcpData& d, const std::vector<Eigen::Vector2d>& u, const std::vector<Eigen::Vector4d>& xi) {
  double j = 0.0;
  for (int k = 0; k < d.n; ++k) {
    const Eigen::Vector4d dx = xi[static_cast<size_t>(k)] - d.ref;
    const Eigen::Vector2d& uk = u[static_cast<size_t>(k)];
    const Eigen::Vector2d du = uk - (k == 0 ? d.u_prev : u[static_cast<size_t>(k - 1)]);
    j += dx.dot(d.q.cwiseProduct(dx)) + uk.dot(d.r.cwiseProduct(uk)) + du.dot(d.s.cwiseProduct(du));
  }
  const Eigen::Vector4d dn = xi[static_cast<size_t>(d.n)] - d.ref;
  j += dn.dot(d.p.cwiseProduct(dn));
  return j;
}

namespace {

double slack_sum(const double* s, int nr) {
  double sum = 0.0;
  for (int r = 0; r < nr; ++r) sum += s[r];
  return sum;
}

// ---------------------------------------------------------------------------------------------
// Single shooting: z = [a_x0, a_y0, ..., a_x,N-1, a_y,N-1, s_0..s_{nr-1}]. The dynamics are linear,
// so position p_k = p_free,k + G_k u with G_k(x, a_x,j) = G_k(y, a_y,j) = gamma_kj = T^2 (k - j - 1/2)
// for j < k; the cost is a constant-Hessian quadratic in u.
// Constraints: [collision rows (nr)] [v_x,k, y_k, v_y,k for k = 1..N (3N linear rows)].
class SingleShooting final : public Ocp {
 public:
  explicit SingleShooting(const OcpData& d) : d_(d), n_(d.n), nr_(static_cast<int>(d.rows.size())), nu_(2 * d.n) {
    gamma_.assign(static_cast<size_t>((n_ + 1) * n_), 0.0);
    for (int k = 1; k <= n_; ++k)
      for (int j = 0; j < k; ++j) gamma_[static_cast<size_t>(k * n_ + j)] = d.t * d.t * (k - j - 0.5);
    // Constant cost Hessian H = 2 (Gamma^T Qbar Gamma + Rbar + D^T Sbar D).
    Eigen::MatrixXd gam = Eigen::MatrixXd::Zero(4 * n_, nu_);
    for (int k = 1; k <= n_; ++k)
      for (int j = 0; j < k; ++j) {
        gam(4 * (k - 1) + 0, 2 * j) = gamma(k, j);
        gam(4 * (k - 1) + 1, 2 * j) = d.t;
        gam(4 * (k - 1) + 2, 2 * j + 1) = gamma(k, j);
        gam(4 * (k - 1) + 3, 2 * j + 1) = d.t;
      }
    Eigen::VectorXd qbar(4 * n_);
    for (int k = 1; k <= n_; ++k) qbar.segment<4>(4 * (k - 1)) = (k == n_) ? d.p : d.q;
    Eigen::MatrixXd dmat = Eigen::MatrixXd::Identity(nu_, nu_);
    for (int i = 2; i < nu_; ++i) dmat(i, i - 2) = -1.0;
    Eigen::VectorXd rbar(nu_), sbar(nu_);
    for (int j = 0; j < n_; ++j) {
      rbar.segment<2>(2 * j) = d.r;
      sbar.segment<2>(2 * j) = d.s;
    }
    hcost_ = 2.0 * (gam.transpose() * qbar.asDiagonal() * gam + Eigen::MatrixXd(rbar.asDiagonal()) +
                    dmat.transpose() * sbar.asDiagonal() * dmat);
    rows_at_k_.assign(static_cast<size_t>(n_ + 1), {});
    for (int r = 0; r < nr_; ++r) {
      const int k = d.rows[static_cast<size_t>(r)].k;
      BFTSMPC_CHECK(k >= 1 && k <= n_, "row " << r << " k=" << k << " N=" << n_);
      rows_at_k_[static_cast<size_t>(k)].push_back(r);
    }
    nnz_jac_ = 0;
    for (const auto& row : d.rows) nnz_jac_ += 2 * row.k + 1;
    for (int k = 1; k <= n_; ++k) nnz_jac_ += 3 * k;
  }

  int n_vars() const override { return nu_ + nr_; }
  int n_cons() const override { return nr_ + 3 * n_; }
  int nnz_jac() const override { return nnz_jac_; }
  int nnz_hess() const override { return nu_ * (nu_ + 1) / 2; }
  bool linear_equalities() const override { return true; }
  bool has_equalities() const override { return false; }

  void bounds(double* zl, double* zu, double* gl, double* gu) const override {
    for (int j = 0; j < n_; ++j)
      for (int a = 0; a < 2; ++a) {
        zl[2 * j + a] = d_.u_lo(a);
        zu[2 * j + a] = d_.u_hi(a);
      }
    for (int r = 0; r < nr_; ++r) {
      zl[nu_ + r] = 0.0;
      zu[nu_ + r] = kInf;
      gl[r] = 0.0;
      gu[r] = kInf;
    }
    for (int k = 1; k <= n_; ++k)
      for (int c = 0; c < 3; ++c) {
        gl[nr_ + 3 * (k - 1) + c] = d_.state_lo[static_cast<size_t>(k - 1)](c);
        gu[nr_ + 3 * (k - 1) + c] = d_.state_hi[static_cast<size_t>(k - 1)](c);
      }
  }

  double f(const double* z) const override {
    const auto& xi = rollout_of(z);
    return cost10(d_, u_buf_, xi) + d_.slack_penalty * slack_sum(z + nu_, nr_);
  }

  void grad_f(const double* z, double* grad) const override {
    const auto& xi = rollout_of(z);
    const auto& u = u_buf_;
    const double t = d_.t, h = 0.5 * t * t;
    Eigen::Vector4d mu = Eigen::Vector4d::Zero();  // costate mu_{k+1}
    for (int k = n_; k >= 1; --k) {
      const Eigen::Vector4d& w = (k == n_) ? d_.p : d_.q;
      // mu_k = 2 W_k dxi_k + A^T mu_{k+1}
      Eigen::Vector4d at_mu(mu(0), t * mu(0) + mu(1), mu(2), t * mu(2) + mu(3));
      mu = 2.0 * w.cwiseProduct(xi[static_cast<size_t>(k)] - d_.ref) + at_mu;
      const int j = k - 1;  // d/du_j = B^T mu_{j+1} + ...
      const Eigen::Vector2d& uj = u[static_cast<size_t>(j)];
      Eigen::Vector2d gj(h * mu(0) + t * mu(1), h * mu(2) + t * mu(3));
      gj += 2.0 * d_.r.cwiseProduct(uj);
      gj += 2.0 * d_.s.cwiseProduct(uj - (j == 0 ? d_.u_prev : u[static_cast<size_t>(j - 1)]));
      if (j + 1 < n_) gj -= 2.0 * d_.s.cwiseProduct(u[static_cast<size_t>(j + 1)] - uj);
      grad[2 * j] = gj(0);
      grad[2 * j + 1] = gj(1);
    }
    for (int r = 0; r < nr_; ++r) grad[nu_ + r] = d_.slack_penalty;
  }

  void g(const double* z, double* g) const override {
    const auto& xi = rollout_of(z);
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      const Eigen::Vector4d& s = xi[static_cast<size_t>(row.k)];
      g[r] = eval_row(row, Eigen::Vector2d(s(0), s(2))).h + z[nu_ + r];
    }
    for (int k = 1; k <= n_; ++k) {
      const Eigen::Vector4d& s = xi[static_cast<size_t>(k)];
      g[nr_ + 3 * (k - 1) + 0] = s(1);
      g[nr_ + 3 * (k - 1) + 1] = s(2);
      g[nr_ + 3 * (k - 1) + 2] = s(3);
    }
  }

  void jac_structure(int* rows, int* cols) const override {
    int i = 0;
    for (int r = 0; r < nr_; ++r) {
      const int k = d_.rows[static_cast<size_t>(r)].k;
      for (int j = 0; j < k; ++j) {
        rows[i] = r, cols[i++] = 2 * j;
        rows[i] = r, cols[i++] = 2 * j + 1;
      }
      rows[i] = r, cols[i++] = nu_ + r;
    }
    for (int k = 1; k <= n_; ++k) {
      const int base = nr_ + 3 * (k - 1);
      for (int j = 0; j < k; ++j) rows[i] = base, cols[i++] = 2 * j;
      for (int j = 0; j < k; ++j) rows[i] = base + 1, cols[i++] = 2 * j + 1;
      for (int j = 0; j < k; ++j) rows[i] = base + 2, cols[i++] = 2 * j + 1;
    }
    BFTSMPC_CHECK(i == nnz_jac_, "i=" << i << " nnz=" << nnz_jac_);
  }

  void jac_values(const double* z, double* v) const override {
    const auto& xi = rollout_of(z);
    int i = 0;
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      const Eigen::Vector4d& s = xi[static_cast<size_t>(row.k)];
      const RowEval e = eval_row(row, Eigen::Vector2d(s(0), s(2)));
      for (int j = 0; j < row.k; ++j) {
        v[i++] = e.grad(0) * gamma(row.k, j);
        v[i++] = e.grad(1) * gamma(row.k, j);
      }
      v[i++] = 1.0;
    }
    for (int k = 1; k <= n_; ++k) {
      for (int j = 0; j < k; ++j) v[i++] = d_.t;
      for (int j = 0; j < k; ++j) v[i++] = gamma(k, j);
      for (int j = 0; j < k; ++j) v[i++] = d_.t;
    }
  }

  void hess_structure(int* rows, int* cols) const override {
    int i = 0;
    for (int a = 0; a < nu_; ++a)
      for (int b = 0; b <= a; ++b) rows[i] = a, cols[i++] = b;
  }

  void hess_values(const double* z, double obj_factor, const double* lambda, double* v) const override {
    int i = 0;
    for (int a = 0; a < nu_; ++a)
      for (int b = 0; b <= a; ++b) v[i++] = obj_factor * hcost_(a, b);
    if (nr_ == 0) return;
    const auto& xi = rollout_of(z);
    for (int k = 1; k <= n_; ++k) {
      const auto& rs = rows_at_k_[static_cast<size_t>(k)];
      if (rs.empty()) continue;
      const Eigen::Vector4d& s = xi[static_cast<size_t>(k)];
      Eigen::Matrix2d hk = Eigen::Matrix2d::Zero();
      for (int r : rs) hk += lambda[r] * eval_row(d_.rows[static_cast<size_t>(r)], Eigen::Vector2d(s(0), s(2))).hess;
      // (G_k^T H_k G_k)(2 j1 + a1, 2 j2 + a2) = H_k(a1, a2) gamma_k,j1 gamma_k,j2, for j1, j2 < k.
      for (int ia = 0; ia < 2 * k; ++ia) {
        const double ga = gamma(k, ia / 2);
        const int aa = ia % 2;
        const int base = ia * (ia + 1) / 2;
        for (int ib = 0; ib <= ia; ++ib) v[base + ib] += hk(aa, ib % 2) * ga * gamma(k, ib / 2);
      }
    }
  }

  void initial_point(const std::vector<Eigen::Vector2d>& u, double* z) const override {
    for (int j = 0; j < n_; ++j) {
      z[2 * j] = u[static_cast<size_t>(j)](0);
      z[2 * j + 1] = u[static_cast<size_t>(j)](1);
    }
    const auto xi = rollout(d_.xi0, u, d_.t);
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      const Eigen::Vector4d& s = xi[static_cast<size_t>(row.k)];
      z[nu_ + r] = std::max(0.0, -eval_row(row, Eigen::Vector2d(s(0), s(2))).h);
    }
  }

  std::vector<Eigen::Vector2d> inputs(const double* z) const override {
    std::vector<Eigen::Vector2d> u(static_cast<size_t>(n_));
    for (int j = 0; j < n_; ++j) u[static_cast<size_t>(j)] = Eigen::Vector2d(z[2 * j], z[2 * j + 1]);
    return u;
  }
  std::vector<double> slacks(const double* z) const override { return {z + nu_, z + nu_ + nr_}; }

  std::vector<uint64_t> var_keys() const override {
    std::vector<uint64_t> keys;
    for (int j = 0; j < n_; ++j)
      for (int a = 0; a < 2; ++a) keys.push_back(make_key(KeyKind::input, a, 0, 0, j));
    for (const auto& row : d_.rows) keys.push_back(make_key(KeyKind::slack, 0, row.tp_id, row.candidate_index, row.k));
    return keys;
  }
  std::vector<uint64_t> con_keys() const override {
    std::vector<uint64_t> keys;
    for (const auto& row : d_.rows) keys.push_back(make_key(KeyKind::collision, 0, row.tp_id, row.candidate_index, row.k));
    for (int k = 1; k <= n_; ++k)
      for (int c = 0; c < 3; ++c) keys.push_back(make_key(KeyKind::state_bound, c, 0, 0, k));
    return keys;
  }

 private:
  double gamma(int k, int j) const { return gamma_[static_cast<size_t>(k * n_ + j)]; }

  const OcpData& d_;
  int n_, nr_, nu_;
  int nnz_jac_ = 0;
  // The inputs and states of z for the NLP callbacks, in buffers kept from call to call (the
  // callbacks run one at a time, on the thread that solves): no allocation per evaluation.
  const std::vector<Eigen::Vector4d>& rollout_of(const double* z) const {
    u_buf_.resize(static_cast<size_t>(n_));
    for (int j = 0; j < n_; ++j) u_buf_[static_cast<size_t>(j)] = Eigen::Vector2d(z[2 * j], z[2 * j + 1]);
    rollout_into(d_.xi0, u_buf_, d_.t, xi_buf_);
    return xi_buf_;
  }

  std::vector<double> gamma_;
  Eigen::MatrixXd hcost_;
  std::vector<std::vector<int>> rows_at_k_;
  mutable std::vector<Eigen::Vector2d> u_buf_;
  mutable std::vector<Eigen::Vector4d> xi_buf_;
};

// ---------------------------------------------------------------------------------------------
// Multiple shooting: z = [u_0..u_{N-1} (2N), xi_1..xi_N (4N), s (nr)].
// Constraints: [dynamics xi_{k+1} - A xi_k - B u_k = 0 (4N)] [collision rows (nr)].
class MultipleShooting final : public Ocp {
 public:
  explicit MultipleShooting(const OcpData& d) : d_(d), n_(d.n), nr_(static_cast<int>(d.rows.size())) {
    const double t = d.t;
    // Jacobian entries of the dynamics (constant) and of the collision rows.
    for (int k = 0; k < n_; ++k) {
      for (int c = 0; c < 4; ++c) {
        const int row = 4 * k + c;
        jac_add(row, xi(k + 1, c), 1.0);
        if (k >= 1) {
          jac_add(row, xi(k, c), -1.0);
          if (c == 0) jac_add(row, xi(k, 1), -t);
          if (c == 2) jac_add(row, xi(k, 3), -t);
        }
        const int a = c / 2;
        jac_add(row, u(k, a), (c % 2 == 0) ? -0.5 * t * t : -t);
      }
    }
    n_dyn_jac_ = static_cast<int>(jr_.size());
    for (int r = 0; r < nr_; ++r) {
      const int k = d.rows[static_cast<size_t>(r)].k;
      BFTSMPC_CHECK(k >= 1 && k <= n_, "row " << r << " k=" << k << " N=" << n_);
      jac_add(4 * n_ + r, xi(k, 0), 0.0);
      jac_add(4 * n_ + r, xi(k, 2), 0.0);
      jac_add(4 * n_ + r, s(r), 1.0);
    }
    // Hessian structure (lower triangle) and constant cost part.
    for (int j = 0; j < n_; ++j)
      for (int a = 0; a < 2; ++a) {
        double diag = 2.0 * d.r(a) + 2.0 * d.s(a) + ((j + 1 < n_) ? 2.0 * d.s(a) : 0.0);
        hess_add(u(j, a), u(j, a), diag);
        if (j >= 1) hess_add(u(j, a), u(j - 1, a), -2.0 * d.s(a));
      }
    for (int k = 1; k <= n_; ++k)
      for (int c = 0; c < 4; ++c) hess_add(xi(k, c), xi(k, c), 2.0 * ((k == n_) ? d.p(c) : d.q(c)));
    hess_pos_.assign(static_cast<size_t>(n_ + 1), {0, 0, 0});
    for (int k = 1; k <= n_; ++k) {
      hess_add(xi(k, 0), xi(k, 0), 0.0);
      hess_add(xi(k, 2), xi(k, 0), 0.0);
      hess_add(xi(k, 2), xi(k, 2), 0.0);
      hess_pos_[static_cast<size_t>(k)] = {hidx_.at({xi(k, 0), xi(k, 0)}), hidx_.at({xi(k, 2), xi(k, 0)}),
                                           hidx_.at({xi(k, 2), xi(k, 2)})};
    }
  }

  int n_vars() const override { return 6 * n_ + nr_; }
  int n_cons() const override { return 4 * n_ + nr_; }
  int nnz_jac() const override { return static_cast<int>(jr_.size()); }
  int nnz_hess() const override { return static_cast<int>(hr_.size()); }
  bool linear_equalities() const override { return true; }
  bool has_equalities() const override { return true; }

  void bounds(double* zl, double* zu, double* gl, double* gu) const override {
    for (int j = 0; j < n_; ++j)
      for (int a = 0; a < 2; ++a) zl[u(j, a)] = d_.u_lo(a), zu[u(j, a)] = d_.u_hi(a);
    for (int k = 1; k <= n_; ++k) {
      zl[xi(k, 0)] = -kInf, zu[xi(k, 0)] = kInf;
      for (int c = 1; c < 4; ++c) {
        zl[xi(k, c)] = d_.state_lo[static_cast<size_t>(k - 1)](c - 1);
        zu[xi(k, c)] = d_.state_hi[static_cast<size_t>(k - 1)](c - 1);
      }
    }
    for (int r = 0; r < nr_; ++r) zl[s(r)] = 0.0, zu[s(r)] = kInf;
    for (int i = 0; i < 4 * n_; ++i) gl[i] = gu[i] = 0.0;
    for (int r = 0; r < nr_; ++r) gl[4 * n_ + r] = 0.0, gu[4 * n_ + r] = kInf;
  }

  double f(const double* z) const override {
    return cost10(d_, inputs(z), states(z)) + d_.slack_penalty * slack_sum(z + 6 * n_, nr_);
  }

  void grad_f(const double* z, double* grad) const override {
    const auto uu = inputs(z);
    for (int j = 0; j < n_; ++j) {
      const Eigen::Vector2d& uj = uu[static_cast<size_t>(j)];
      Eigen::Vector2d gj = 2.0 * d_.r.cwiseProduct(uj);
      gj += 2.0 * d_.s.cwiseProduct(uj - (j == 0 ? d_.u_prev : uu[static_cast<size_t>(j - 1)]));
      if (j + 1 < n_) gj -= 2.0 * d_.s.cwiseProduct(uu[static_cast<size_t>(j + 1)] - uj);
      grad[u(j, 0)] = gj(0), grad[u(j, 1)] = gj(1);
    }
    for (int k = 1; k <= n_; ++k) {
      const Eigen::Vector4d& w = (k == n_) ? d_.p : d_.q;
      for (int c = 0; c < 4; ++c) grad[xi(k, c)] = 2.0 * w(c) * (z[xi(k, c)] - d_.ref(c));
    }
    for (int r = 0; r < nr_; ++r) grad[s(r)] = d_.slack_penalty;
  }

  void g(const double* z, double* g) const override {
    const double t = d_.t, h = 0.5 * t * t;
    for (int k = 0; k < n_; ++k) {
      Eigen::Vector4d p = (k == 0) ? d_.xi0 : Eigen::Vector4d(z[xi(k, 0)], z[xi(k, 1)], z[xi(k, 2)], z[xi(k, 3)]);
      const double ax = z[u(k, 0)], ay = z[u(k, 1)];
      g[4 * k + 0] = z[xi(k + 1, 0)] - (p(0) + t * p(1) + h * ax);
      g[4 * k + 1] = z[xi(k + 1, 1)] - (p(1) + t * ax);
      g[4 * k + 2] = z[xi(k + 1, 2)] - (p(2) + t * p(3) + h * ay);
      g[4 * k + 3] = z[xi(k + 1, 3)] - (p(3) + t * ay);
    }
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      g[4 * n_ + r] = eval_row(row, Eigen::Vector2d(z[xi(row.k, 0)], z[xi(row.k, 2)])).h + z[s(r)];
    }
  }

  void jac_structure(int* rows, int* cols) const override {
    for (size_t i = 0; i < jr_.size(); ++i) rows[i] = jr_[i], cols[i] = jc_[i];
  }

  void jac_values(const double* z, double* v) const override {
    for (int i = 0; i < n_dyn_jac_; ++i) v[i] = jv_[static_cast<size_t>(i)];
    int i = n_dyn_jac_;
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      const RowEval e = eval_row(row, Eigen::Vector2d(z[xi(row.k, 0)], z[xi(row.k, 2)]));
      v[i++] = e.grad(0);
      v[i++] = e.grad(1);
      v[i++] = 1.0;
    }
  }

  void hess_structure(int* rows, int* cols) const override {
    for (size_t i = 0; i < hr_.size(); ++i) rows[i] = hr_[i], cols[i] = hc_[i];
  }

  void hess_values(const double* z, double obj_factor, const double* lambda, double* v) const override {
    for (size_t i = 0; i < hv_.size(); ++i) v[i] = obj_factor * hv_[i];
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      const int ix = xi(row.k, 0), iy = xi(row.k, 2);
      const RowEval e = eval_row(row, Eigen::Vector2d(z[ix], z[iy]));
      const auto& pos = hess_pos_[static_cast<size_t>(row.k)];
      v[pos[0]] += lambda[4 * n_ + r] * e.hess(0, 0);
      v[pos[1]] += lambda[4 * n_ + r] * e.hess(1, 0);
      v[pos[2]] += lambda[4 * n_ + r] * e.hess(1, 1);
    }
  }

  void initial_point(const std::vector<Eigen::Vector2d>& uu, double* z) const override {
    const auto x = rollout(d_.xi0, uu, d_.t);
    for (int j = 0; j < n_; ++j) z[u(j, 0)] = uu[static_cast<size_t>(j)](0), z[u(j, 1)] = uu[static_cast<size_t>(j)](1);
    for (int k = 1; k <= n_; ++k)
      for (int c = 0; c < 4; ++c) z[xi(k, c)] = x[static_cast<size_t>(k)](c);
    for (int r = 0; r < nr_; ++r) {
      const CollisionRow& row = d_.rows[static_cast<size_t>(r)];
      const Eigen::Vector4d& sk = x[static_cast<size_t>(row.k)];
      z[s(r)] = std::max(0.0, -eval_row(row, Eigen::Vector2d(sk(0), sk(2))).h);
    }
  }

  std::vector<Eigen::Vector2d> inputs(const double* z) const override {
    std::vector<Eigen::Vector2d> out(static_cast<size_t>(n_));
    for (int j = 0; j < n_; ++j) out[static_cast<size_t>(j)] = Eigen::Vector2d(z[u(j, 0)], z[u(j, 1)]);
    return out;
  }
  std::vector<double> slacks(const double* z) const override { return {z + 6 * n_, z + 6 * n_ + nr_}; }

  std::vector<uint64_t> var_keys() const override {
    std::vector<uint64_t> keys;
    for (int j = 0; j < n_; ++j)
      for (int a = 0; a < 2; ++a) keys.push_back(make_key(KeyKind::input, a, 0, 0, j));
    for (int k = 1; k <= n_; ++k)
      for (int c = 0; c < 4; ++c) keys.push_back(make_key(KeyKind::state, c, 0, 0, k));
    for (const auto& row : d_.rows) keys.push_back(make_key(KeyKind::slack, 0, row.tp_id, row.candidate_index, row.k));
    return keys;
  }
  std::vector<uint64_t> con_keys() const override {
    std::vector<uint64_t> keys;
    for (int k = 0; k < n_; ++k)
      for (int c = 0; c < 4; ++c) keys.push_back(make_key(KeyKind::dynamics, c, 0, 0, k));
    for (const auto& row : d_.rows) keys.push_back(make_key(KeyKind::collision, 0, row.tp_id, row.candidate_index, row.k));
    return keys;
  }

 private:
  int u(int j, int a) const { return 2 * j + a; }
  int xi(int k, int c) const { return 2 * n_ + 4 * (k - 1) + c; }
  int s(int r) const { return 6 * n_ + r; }
  std::vector<Eigen::Vector4d> states(const double* z) const {
    std::vector<Eigen::Vector4d> x(static_cast<size_t>(n_ + 1));
    x[0] = d_.xi0;
    for (int k = 1; k <= n_; ++k) x[static_cast<size_t>(k)] = Eigen::Vector4d(z[xi(k, 0)], z[xi(k, 1)], z[xi(k, 2)], z[xi(k, 3)]);
    return x;
  }
  void jac_add(int r, int c, double v) {
    jr_.push_back(r);
    jc_.push_back(c);
    jv_.push_back(v);
  }
  void hess_add(int r, int c, double v) {
    BFTSMPC_CHECK(r >= c, "r=" << r << " c=" << c);
    auto it = hidx_.find({r, c});
    if (it == hidx_.end()) {
      hidx_[{r, c}] = static_cast<int>(hr_.size());
      hr_.push_back(r);
      hc_.push_back(c);
      hv_.push_back(v);
    } else {
      hv_[static_cast<size_t>(it->second)] += v;
    }
  }

  const OcpData& d_;
  int n_, nr_;
  int n_dyn_jac_ = 0;
  std::vector<int> jr_, jc_, hr_, hc_;
  std::vector<double> jv_, hv_;
  std::map<std::pair<int, int>, int> hidx_;
  std::vector<std::array<int, 3>> hess_pos_;
};

}  // namespace

std::unique_ptr<Ocp> make_ocp(const OcpData& data, Formulation formulation) {
  BFTSMPC_CHECK(data.n >= 1 && static_cast<int>(data.state_lo.size()) == data.n &&
                    static_cast<int>(data.state_hi.size()) == data.n,
                "n=" << data.n << " state_lo=" << data.state_lo.size() << " state_hi=" << data.state_hi.size());
  BFTSMPC_CHECK(formulation != Formulation::automatic, "resolve Formulation::automatic before make_ocp");
  if (formulation == Formulation::single_shooting) return std::make_unique<SingleShooting>(data);
  return std::make_unique<MultipleShooting>(data);
}

}  // namespace bftsmpc::planner::internal
