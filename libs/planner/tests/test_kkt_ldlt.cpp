// libpardiso.so (kkt/kkt_ldlt.cpp) through its PARDISO entry points, called as Ipopt 3.11 calls
// them: upper-triangle CSR, 1-based, mtype -2, phases 11 / 22 / 33 / -1.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <thread>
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
  EXPECT_EQ(bftsmpc_kkt_ldlt_abi(), 2);
}

// ---- Quasi-definite mode (bftsmpc_kkt_ldlt_set_dual_rows): multiple shooting's KKT matrices. ----

// Sets the dual-row hint for the scope (as the planner's adapter does around an Ipopt solve).
class DualRows {
 public:
  explicit DualRows(int m) : previous_(bftsmpc_kkt_ldlt_set_dual_rows(m)) {}
  ~DualRows() { bftsmpc_kkt_ldlt_set_dual_rows(previous_); }

 private:
  int previous_;
};

// (positive, negative, zero) eigenvalue counts of a symmetric matrix; |lambda| <= tol counts as 0.
struct Inertia {
  int positive = 0, negative = 0, zero = 0;
};
Inertia dense_inertia(const Eigen::MatrixXd& k, double tol = 1e-9) {
  Inertia in;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(k);
  for (double l : eig.eigenvalues())
    (l > tol ? in.positive : l < -tol ? in.negative : in.zero) += 1;
  return in;
}

// Ipopt's augmented system of a multiple-shooting OCP with stages k = 0..n-1: primal rows
// [u_0, xi_1, u_1, xi_2, ...] (u 2, xi 4: x, v_x, y, v_y), dual rows the 4n dynamics equalities
// xi_{k+1} - A xi_k - B u_k = 0 (zero diagonal, as Ipopt's with delta_c = 0). H = blockdiag(R,
// Q) with Q = diag(0, 1, 1, 1) (the x position has no weight: a zero primal diagonal) plus, if
// `neg_x` != 0, that value on every x-position diagonal (an indefinite H, e.g. a collision row's
// curvature times its multiplier).
Eigen::MatrixXd ms_kkt(int n, double neg_x) {
  const double t = 0.2;
  const int np = 6 * n, m = 4 * n;
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(np + m, np + m);
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  a(0, 1) = a(2, 3) = t;
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(0, 0) = b(2, 1) = 0.5 * t * t;
  b(1, 0) = b(3, 1) = t;
  for (int s = 0; s < n; ++s) {
    const int u = 6 * s, xi = 6 * s + 2, row = np + 4 * s;
    k(u, u) = k(u + 1, u + 1) = 0.2;                          // R
    k(xi + 0, xi + 0) = neg_x;                                 // x position: Q = 0 (+ neg_x)
    for (int c = 1; c < 4; ++c) k(xi + c, xi + c) = 2.0;       // Q for v_x, y, v_y
    k.block<4, 4>(row, xi) = Eigen::Matrix4d::Identity();      // xi_{s+1}
    k.block<4, 2>(row, u) = -b;                                // - B u_s
    if (s > 0) k.block<4, 4>(row, xi - 6) = -a;                // - A xi_s
  }
  k.topRightCorner(np, m) = k.bottomLeftCorner(m, np).transpose();
  return k;
}

TEST(KktLdltQuasiDefinite, ZeroDiagonalKktThatThePlainFactorisationCannotFactor) {
  Eigen::MatrixXd swap(2, 2);  // a primal row with zero diagonal, a dual row with zero diagonal
  swap << 0.0, 1.0, 1.0, 0.0;
  const Csr c = upper_csr(swap);
  {
    Handle plain;
    ASSERT_EQ(plain.call(11, &c, nullptr), 0);
    EXPECT_EQ(plain.call(22, &c, nullptr), -4);
  }
  DualRows hint(1);
  Handle h;
  ASSERT_EQ(h.call(12, &c, nullptr), 0);
  EXPECT_EQ(h.positive(), 1);
  EXPECT_EQ(h.negative(), 1);
  Eigen::Vector2d x(3.0, -5.0);
  ASSERT_EQ(h.call(33, &c, x.data()), 0);
  // Refined against the unregularised matrix: exact, although the factor is of K + diag(1e-8, -1e-8).
  EXPECT_NEAR(x(0), -5.0, 1e-14);
  EXPECT_NEAR(x(1), 3.0, 1e-14);
  EXPECT_GE(h.iparm()[6], 1) << "refinement steps are reported";
}

TEST(KktLdltQuasiDefinite, MultipleShootingKktInertiaAndSolution) {
  for (int n : {8, 25}) {
    const Eigen::MatrixXd k = ms_kkt(n, 0.0);
    const int m = 4 * n;
    const Csr c = upper_csr(k);
    const Inertia expected = dense_inertia(k);
    ASSERT_EQ(expected.zero, 0);
    ASSERT_EQ(expected.negative, m);  // H is positive definite on the null space of the dynamics
    DualRows hint(m);
    Handle h;
    ASSERT_EQ(h.call(12, &c, nullptr), 0) << "N = " << n;
    EXPECT_EQ(h.positive(), expected.positive) << "N = " << n;
    EXPECT_EQ(h.negative(), expected.negative) << "N = " << n;
    const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(k.rows(), -3.0, 4.0);
    Eigen::VectorXd x = rhs;
    ASSERT_EQ(h.call(33, &c, x.data()), 0);
    const Eigen::VectorXd ref = k.lu().solve(rhs);
    EXPECT_LT((k * x - rhs).lpNorm<Eigen::Infinity>(), 1e-12 * (rhs.lpNorm<Eigen::Infinity>() + k.lpNorm<Eigen::Infinity>() * x.lpNorm<Eigen::Infinity>()))
        << "N = " << n;
    EXPECT_LT((x - ref).norm(), 1e-9 * ref.norm()) << "N = " << n;
  }
}

// An H that is negative on the null space of the constraints: one negative pivot more than
// the m Ipopt requires, which makes Ipopt raise delta_w (its inertia correction).
TEST(KktLdltQuasiDefinite, IndefiniteHessianOnTheNullSpaceShowsInInertia) {
  for (double neg_x : {-5.0, -50.0}) {
    const int n = 8, m = 4 * n;
    const Eigen::MatrixXd k = ms_kkt(n, neg_x);
    const Inertia expected = dense_inertia(k);
    ASSERT_EQ(expected.zero, 0);
    ASSERT_GT(expected.negative, m);
    const Csr c = upper_csr(k);
    DualRows hint(m);
    Handle h;
    ASSERT_EQ(h.call(12, &c, nullptr), 0) << neg_x;
    EXPECT_EQ(h.negative(), expected.negative) << neg_x;
    EXPECT_EQ(h.positive(), expected.positive) << neg_x;
    // Ipopt's correction: H + delta_w I with delta_w large enough restores m negative pivots.
    Eigen::MatrixXd corrected = k;
    corrected.topLeftCorner(6 * n, 6 * n).diagonal().array() += 2.0 * std::abs(neg_x) + 1.0;
    const Csr cc = upper_csr(corrected);
    ASSERT_EQ(h.call(22, &cc, nullptr), 0);
    EXPECT_EQ(h.negative(), m);
    EXPECT_EQ(h.positive(), 6 * n);
  }
}

// Random small KKT matrices [H, J^T; J, 0] (H symmetric indefinite, rows of J random and
// sparse): the reported inertia is the matrix's, for every seed where the matrix is not nearly
// singular.
TEST(KktLdltQuasiDefinite, RandomKktInertiaMatchesEigenvalues) {
  int checked = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g;
    std::bernoulli_distribution keep(0.4);
    const int np = 4 + static_cast<int>(seed % 5), m = 1 + static_cast<int>(seed % 3);
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(np + m, np + m);
    for (int i = 0; i < np; ++i)
      for (int j = 0; j <= i; ++j)
        if (i == j || keep(rng)) k(i, j) = k(j, i) = g(rng);
    for (int r = 0; r < m; ++r)
      for (int c = 0; c < np; ++c)
        if (keep(rng) || c == r) k(np + r, c) = k(c, np + r) = g(rng);
    const Inertia expected = dense_inertia(k, 1e-3);
    if (expected.zero != 0) continue;  // nearly singular: Ipopt would regularise anyway
    const Csr c = upper_csr(k);
    DualRows hint(m);
    Handle h;
    const int e = h.call(12, &c, nullptr);
    ASSERT_EQ(e, 0) << "seed " << seed;
    EXPECT_EQ(h.positive(), expected.positive) << "seed " << seed;
    EXPECT_EQ(h.negative(), expected.negative) << "seed " << seed;
    Eigen::VectorXd x = Eigen::VectorXd::Ones(np + m);
    ASSERT_EQ(h.call(33, &c, x.data()), 0);
    EXPECT_LT((k * x - Eigen::VectorXd::Ones(np + m)).norm(), 1e-9) << "seed " << seed;
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

TEST(KktLdltQuasiDefinite, HintIsPerThreadAndChecked) {
  Eigen::MatrixXd swap(2, 2);
  swap << 0.0, 1.0, 1.0, 0.0;
  const Csr c = upper_csr(swap);
  DualRows hint(1);
  EXPECT_EQ(bftsmpc_kkt_ldlt_set_dual_rows(-1), 1) << "a negative value only reads";
  int other_thread_error = 0;
  std::thread([&] {  // another thread has its own (default) hint: the plain factorisation
    Handle h;
    h.call(11, &c, nullptr);
    other_thread_error = h.call(22, &c, nullptr);
  }).join();
  EXPECT_EQ(other_thread_error, -4);
  {
    DualRows too_many(2);  // as many dual rows as the matrix has rows: not Ipopt's layout
    Handle h;
    EXPECT_EQ(h.call(11, &c, nullptr), -1);
  }
}

}  // namespace
