// libpardiso.so (kkt/kkt_ldlt.cpp) through its PARDISO entry points, called as Ipopt 3.11 calls
// them: upper-triangle CSR, 1-based, mtype -2, phases 11 / 22 / 33 / -1.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "kkt_ldlt.h"

namespace {

struct Csr {
  int n = 0;
  std::vector<int> ia, ja;
  std::vector<double> a;
};

// Upper triangle (row i, columns j >= i) of a dense symmetric matrix, every diagonal entry kept
// (Ipopt always passes the diagonal), zeros off the diagonal dropped.
Csr upper_csr(const Eigen::MatrixXd& m) {
  Csr c;
  c.n = static_cast<int>(m.rows());
  c.ia.push_back(1);
  for (int i = 0; i < c.n; ++i) {
    for (int j = i; j < c.n; ++j) {
      if (j == i || m(i, j) != 0.0) {
        c.ja.push_back(j + 1);
        c.a.push_back(m(i, j));
      }
    }
    c.ia.push_back(static_cast<int>(c.ja.size()) + 1);
  }
  return c;
}

class Handle {
 public:
  Handle() {
    const int mtype = -2, solver = 0;
    pardisoinit(pt_, &mtype, &solver, iparm_, dparm_, &init_error_);
    iparm_[5] = 1;  // as Ipopt: solution overwrites b
  }
  ~Handle() { call(-1, nullptr, nullptr); }
  int call(int phase, const Csr* c, double* b, int nrhs = 1, double* x = nullptr) {
    const int maxfct = 1, mnum = 1, mtype = -2, msglvl = 0;
    const int n = c != nullptr ? c->n : 0;
    int perm = 0, error = 12345;
    pardiso(pt_, &maxfct, &mnum, &mtype, &phase, &n, c != nullptr ? c->a.data() : nullptr,
            c != nullptr ? c->ia.data() : nullptr, c != nullptr ? c->ja.data() : nullptr, &perm, &nrhs, iparm_, &msglvl,
            b, x, &error, dparm_);
    return error;
  }
  int positive() const { return iparm_[21]; }
  int negative() const { return iparm_[22]; }
  int init_error() const { return init_error_; }
  void* state() const { return pt_[0]; }
  int* iparm() { return iparm_; }

 private:
  void* pt_[64];
  int iparm_[64];
  double dparm_[64];
  int init_error_ = 12345;
};

// Ipopt-like KKT matrix [H + reg, J^T; J, -delta I] with H = M M^T + I (np x np), J (m x np).
Eigen::MatrixXd quasi_definite(int np, int m, double delta, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd mm(np, np), j(m, np);
  for (int r = 0; r < np; ++r)
    for (int c = 0; c < np; ++c) mm(r, c) = g(rng);
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < np; ++c) j(r, c) = (c % 3 == r % 3) ? g(rng) : 0.0;  // sparse-ish rows
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(np + m, np + m);
  k.topLeftCorner(np, np) = mm * mm.transpose() + Eigen::MatrixXd::Identity(np, np);
  k.bottomLeftCorner(m, np) = j;
  k.topRightCorner(np, m) = j.transpose();
  k.bottomRightCorner(m, m) = -delta * Eigen::MatrixXd::Identity(m, m);
  return k;
}

TEST(KktLdlt, SolvesQuasiDefiniteKktAndReportsItsInertia) {
  for (double delta : {1.0, 1e-8}) {
    const Eigen::MatrixXd k = quasi_definite(12, 5, delta, 3);
    const Csr c = upper_csr(k);
    Handle h;
    ASSERT_EQ(h.init_error(), 0);
    ASSERT_EQ(h.call(11, &c, nullptr), 0);
    ASSERT_EQ(h.call(22, &c, nullptr), 0);
    EXPECT_EQ(h.positive(), 12);
    EXPECT_EQ(h.negative(), 5);
    const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(17, -1.0, 2.0);
    Eigen::VectorXd x = rhs;
    ASSERT_EQ(h.call(33, &c, x.data()), 0);
    auto backward_error = [&](const Eigen::VectorXd& y) { return (k * y - rhs).norm() / (k.norm() * y.norm() + rhs.norm()); };
    // Without pivoting, a pivot of size delta grows the error by up to ~1/delta: 1e-16 for
    // delta = 1, up to ~1e-10 for delta = 1e-8 (measured 7e-11). The planner runs Ipopt with
    // min_refinement_steps 0: Ipopt refines only when its residual ratio exceeds
    // residual_ratio_max (1e-10) — so an error like this one is accepted as it is, and a larger
    // one triggers refinement, which this checks restores full accuracy in one step.
    EXPECT_LT(backward_error(x), delta == 1.0 ? 1e-15 : 1e-9) << "delta " << delta;
    Eigen::VectorXd r = rhs - k * x;
    ASSERT_EQ(h.call(33, &c, r.data()), 0);
    x += r;
    EXPECT_LT(backward_error(x), 1e-15) << "delta " << delta << " after one refinement step";
    EXPECT_LT((x - k.lu().solve(rhs)).norm(), 1e-9 * x.norm()) << "delta " << delta;
  }
}

TEST(KktLdlt, InertiaOfIndefiniteDiagonal) {
  Eigen::MatrixXd k = Eigen::Vector4d(3.0, -2.0, 5.0, -1e-3).asDiagonal();
  const Csr c = upper_csr(k);
  Handle h;
  ASSERT_EQ(h.call(12, &c, nullptr), 0);  // 12 = analysis + factorisation in one call
  EXPECT_EQ(h.positive(), 2);
  EXPECT_EQ(h.negative(), 2);
}

TEST(KktLdlt, ZeroPivotIsReportedAsSingular) {
  // Rank one: the second pivot is 1 - 1*1 = 0 whatever the order.
  Eigen::MatrixXd rank_one = Eigen::MatrixXd::Ones(2, 2);
  // Nonsingular but with zero diagonal: without pivoting the first pivot is 0. Reported as
  // singular (-4), which makes Ipopt regularise; PARDISO would pivot 2x2 here instead.
  Eigen::MatrixXd swap(2, 2);
  swap << 0.0, 1.0, 1.0, 0.0;
  // Numerically zero: 1 - (1 + 1e-17) rounds to 0 -> exact zero; 1e-300 on a row of size 1 -> tiny.
  Eigen::MatrixXd tiny(2, 2);
  tiny << 1.0, 0.0, 0.0, 1e-300;
  for (const Eigen::MatrixXd& k : {rank_one, swap}) {
    const Csr c = upper_csr(k);
    Handle h;
    ASSERT_EQ(h.call(11, &c, nullptr), 0);
    EXPECT_EQ(h.call(22, &c, nullptr), -4) << k;
  }
  Csr c = upper_csr(tiny);
  c.ja = {1, 2, 2};  // keep an explicit (zero) off-diagonal so that row 2's scale is its diagonal
  c.ia = {1, 3, 4};
  c.a = {1.0, 0.0, 1e-300};
  Handle h;
  ASSERT_EQ(h.call(11, &c, nullptr), 0);
  EXPECT_EQ(h.call(22, &c, nullptr), 0) << "1e-300 is small but the largest entry of its row";
  c.a = {1.0, 1.0, 1.0 + 1e-15};  // [[1,1],[1,1+1e-15]]: pivot 1e-15 ~ 4.5 eps of its row
  EXPECT_EQ(h.call(22, &c, nullptr), -4);
}

TEST(KktLdlt, SeveralRightHandSidesAndSolutionInX) {
  const Eigen::MatrixXd k = quasi_definite(6, 3, 0.5, 7);
  const Csr c = upper_csr(k);
  Handle h;
  ASSERT_EQ(h.call(12, &c, nullptr), 0);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Random(9, 2);
  Eigen::MatrixXd b = rhs, x = Eigen::MatrixXd::Zero(9, 2);
  h.iparm()[5] = 0;  // solution into x, b kept
  ASSERT_EQ(h.call(33, &c, b.data(), 2, x.data()), 0);
  EXPECT_EQ((b - rhs).norm(), 0.0);
  EXPECT_LT((k * x - rhs).norm(), 1e-10 * rhs.norm());
}

TEST(KktLdlt, LowerTriangleAndDuplicateEntriesGiveTheSameFactor) {
  const Eigen::MatrixXd k = quasi_definite(5, 2, 0.1, 11);
  const Csr upper = upper_csr(k);
  // Same matrix given as lower triangle rows, with every off-diagonal entry split in two halves.
  Csr lower;
  lower.n = upper.n;
  lower.ia.push_back(1);
  for (int i = 0; i < k.rows(); ++i) {
    for (int j = 0; j <= i; ++j) {
      if (j == i) {
        lower.ja.push_back(j + 1);
        lower.a.push_back(k(i, j));
      } else if (k(i, j) != 0.0) {
        lower.ja.insert(lower.ja.end(), {j + 1, j + 1});
        lower.a.insert(lower.a.end(), {0.5 * k(i, j), 0.5 * k(i, j)});
      }
    }
    lower.ia.push_back(static_cast<int>(lower.ja.size()) + 1);
  }
  Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(7, 1.0, 3.0);
  Eigen::VectorXd b1 = rhs, b2 = rhs;
  Handle h1, h2;
  ASSERT_EQ(h1.call(13, &upper, b1.data()), 0);  // 13 = analysis, factorisation and solve
  ASSERT_EQ(h2.call(13, &lower, b2.data()), 0);
  EXPECT_LT((b1 - b2).norm(), 1e-12 * b1.norm());
  EXPECT_EQ(h1.negative(), 2);
  EXPECT_EQ(h2.negative(), 2);
}

TEST(KktLdlt, InconsistentCallsAreRejected) {
  const Eigen::MatrixXd k = quasi_definite(4, 2, 1.0, 5);
  Csr c = upper_csr(k);
  {
    void* pt[64];
    int iparm[64];
    double dparm[64];
    int error = 0;
    const int unsymmetric = 11, solver = 0;
    pardisoinit(pt, &unsymmetric, &solver, iparm, dparm, &error);
    EXPECT_EQ(error, -1);
  }
  Handle h;
  double b[6] = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(h.call(22, &c, nullptr), -1) << "factorisation before analysis";
  EXPECT_EQ(h.call(33, &c, b), -1) << "solve before analysis";
  ASSERT_EQ(h.call(11, &c, nullptr), 0);
  EXPECT_EQ(h.call(33, &c, b), -1) << "solve before factorisation";
  EXPECT_EQ(h.call(331, &c, b), -1) << "unsupported phase";
  Csr other = c;
  other.ja[1] = other.ja[1] == 2 ? 3 : 2;  // a different pattern than analysed
  EXPECT_EQ(h.call(22, &other, nullptr), -1);
  Csr nan = c;
  nan.a[0] = std::nan("");
  EXPECT_EQ(h.call(22, &nan, nullptr), -1);
  Csr out_of_range = c;
  out_of_range.ja.back() = 99;
  EXPECT_EQ(h.call(11, &out_of_range, nullptr), -1);
  ASSERT_EQ(h.call(22, &c, nullptr), 0) << "a failed call must not break the handle";
  EXPECT_NE(h.state(), nullptr);
  EXPECT_EQ(h.call(-1, nullptr, nullptr), 0);
  EXPECT_EQ(h.state(), nullptr);
  EXPECT_EQ(bftsmpc_kkt_ldlt_abi(), 1);
}

}  // namespace
