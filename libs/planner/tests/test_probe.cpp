// The basin probe's Riccati Gauss-Newton step against the dense reference it replaced: the same
// model (cost (10) plus the quadratic penalty of the violated rows and state bounds) assembled as
// one 2N x 2N matrix over the inputs and solved by Cholesky, with the inputs that sit at a bound
// with the gradient pushing outwards kept fixed.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cstdio>
#include <random>
#include <string>

#include "ocp.hpp"
#include "ocp_test_data.hpp"
#include "probe.hpp"

using namespace bftsmpc::planner;
using namespace bftsmpc::planner::internal;

namespace {

// A highway-like problem: the EV at 27 m/s, rows of three TPs' candidates around its path (some
// violated by the rolled-out inputs), tight lateral-speed bounds so that some are violated too.
OcpData make_data(int n, unsigned seed) {
  OcpData d = test::highway_like_ocp(n);
  d.state_lo.assign(static_cast<size_t>(n), Eigen::Vector3d(20, 1, -0.5));
  d.state_hi.assign(static_cast<size_t>(n), Eigen::Vector3d(30, 9.5, 0.5));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int r = 0; r < 3 * n; ++r) {
    CollisionRow row;
    row.k = 1 + r % n;
    row.law = r % 2 == 0 ? SizeLaw::confidence_region : SizeLaw::linearized_gaussian;
    row.mu = Eigen::Vector2d(27.0 * 0.2 * row.k + 6.0 * uni(rng), 2.0 + 2.0 * uni(rng));
    const double a = 5.0 + uni(rng), b = 2.5 + 0.5 * uni(rng);
    row.a = Eigen::Vector2d(1.0 / (a * a), 1.0 / (b * b)).asDiagonal();
    Eigen::Matrix2d cov;
    cov << 0.3 + 0.1 * uni(rng), 0.0, 0.0, 0.03;
    row.w = 4.0 * row.a * cov * row.a;
    row.c = 1.0;
    d.rows.push_back(row);
  }
  return d;
}

// The reference: dense Gauss-Newton matrix over the inputs (states = free response + Gamma u).
Eigen::VectorXd dense_step(const OcpData& d, const Eigen::VectorXd& u, double w, const Eigen::VectorXd& lo,
                           const Eigen::VectorXd& hi) {
  const int n = d.n, nu = 2 * n;
  const double t = d.t;
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(4 * n, nu);
  Eigen::VectorXd free = Eigen::VectorXd::Zero(4 * n), qbar(4 * n), rref(4 * n);
  for (int k = 1; k <= n; ++k) {
    const double tk = k * t;
    free.segment<4>(4 * (k - 1)) = Eigen::Vector4d(d.xi0(0) + tk * d.xi0(1), d.xi0(1), d.xi0(2) + tk * d.xi0(3), d.xi0(3));
    for (int j = 0; j < k; ++j) {
      const double g = t * t * (k - j - 0.5);
      gamma(4 * (k - 1) + 0, 2 * j) = g;
      gamma(4 * (k - 1) + 1, 2 * j) = t;
      gamma(4 * (k - 1) + 2, 2 * j + 1) = g;
      gamma(4 * (k - 1) + 3, 2 * j + 1) = t;
    }
    qbar.segment<4>(4 * (k - 1)) = (k == n) ? d.p : d.q;
    rref.segment<4>(4 * (k - 1)) = d.ref;
  }
  Eigen::MatrixXd dm = Eigen::MatrixXd::Identity(nu, nu);
  for (int i = 2; i < nu; ++i) dm(i, i - 2) = -1.0;
  Eigen::VectorXd rbar(nu), sbar(nu), d0 = Eigen::VectorXd::Zero(nu);
  for (int j = 0; j < n; ++j) rbar.segment<2>(2 * j) = d.r, sbar.segment<2>(2 * j) = d.s;
  d0.segment<2>(0) = d.u_prev;
  const Eigen::VectorXd e0 = free - rref;
  const Eigen::MatrixXd h_cost = 2.0 * (gamma.transpose() * qbar.asDiagonal() * gamma + Eigen::MatrixXd(rbar.asDiagonal()) +
                                        dm.transpose() * sbar.asDiagonal() * dm);
  const Eigen::VectorXd c_cost = 2.0 * (gamma.transpose() * qbar.asDiagonal() * e0 - dm.transpose() * sbar.asDiagonal() * d0);
  const Eigen::VectorXd xi = free + gamma * u;
  Eigen::VectorXd grad = h_cost * u + c_cost;
  Eigen::MatrixXd hess = h_cost;
  for (const auto& row : d.rows) {
    const int b = 4 * (row.k - 1);
    const RowEval e = eval_row(row, Eigen::Vector2d(xi(b), xi(b + 2)));
    if (e.h >= 0.0) continue;
    const Eigen::VectorXd gh = e.grad(0) * gamma.row(b).transpose() + e.grad(1) * gamma.row(b + 2).transpose();
    grad += w * e.h * gh;
    hess += w * gh * gh.transpose();
  }
  for (int k = 1; k <= n; ++k)
    for (int c = 0; c < 3; ++c) {
      const int r = 4 * (k - 1) + 1 + c;
      const double l = d.state_lo[static_cast<size_t>(k - 1)](c), h = d.state_hi[static_cast<size_t>(k - 1)](c);
      const double viol = xi(r) < l ? xi(r) - l : (xi(r) > h ? xi(r) - h : 0.0);
      if (viol == 0.0) continue;
      grad += w * viol * gamma.row(r).transpose();
      hess += w * gamma.row(r).transpose() * gamma.row(r);
    }
  for (int i = 0; i < nu; ++i)
    if ((u(i) <= lo(i) && grad(i) > 0.0) || (u(i) >= hi(i) && grad(i) < 0.0)) {
      hess.row(i).setZero();
      hess.col(i).setZero();
      hess(i, i) = 1.0;
      grad(i) = 0.0;
    }
  return -Eigen::LLT<Eigen::MatrixXd>(hess).solve(grad);
}

struct ProbeCase {
  int n;
  unsigned seed;
};

class ProbeStep : public ::testing::TestWithParam<ProbeCase> {};

TEST_P(ProbeStep, RiccatiStepEqualsDenseGaussNewtonStep) {
  const auto [n, seed] = GetParam();
  const OcpData d = make_data(n, seed);
  const BasinProbe probe(d);
  std::mt19937 rng(seed + 100);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd lo(2 * n), hi(2 * n);
  for (int j = 0; j < n; ++j) lo.segment<2>(2 * j) = d.u_lo, hi.segment<2>(2 * j) = d.u_hi;
  int at_bound = 0, violated_models = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd u(2 * n);
    for (int i = 0; i < 2 * n; ++i) u(i) = 3.0 * uni(rng);
    // Some inputs on a bound, so that the projection fixes some of them.
    for (int i = 0; i < 2 * n; ++i)
      if (uni(rng) > 0.7) u(i) = uni(rng) > 0.0 ? hi(i) : lo(i), ++at_bound;
    for (double w : {1e2, 1e4}) {
      const Eigen::VectorXd ref = dense_step(d, u, w, lo, hi);
      Eigen::VectorXd step;
      ASSERT_TRUE(probe.newton_step(u, w, lo, hi, &step));
      ASSERT_EQ(step.size(), 2 * n);
      EXPECT_LE((step - ref).lpNorm<Eigen::Infinity>(), 1e-8 * (1.0 + ref.lpNorm<Eigen::Infinity>()))
          << "n=" << n << " trial=" << trial << " w=" << w << "\nriccati " << step.transpose() << "\ndense   "
          << ref.transpose();
      // The merit decreases along the step (a descent direction) whenever it is not ~0.
      if (step.lpNorm<Eigen::Infinity>() > 1e-6) {
        const Eigen::VectorXd cand = (u + 1e-4 * step).cwiseMax(lo).cwiseMin(hi);
        EXPECT_LT(probe.merit(cand, w), probe.merit(u, w)) << "n=" << n << " trial=" << trial;
      }
      violated_models += probe.merit(u, w) > probe.merit(u, 0.0);
    }
  }
  EXPECT_GT(at_bound, 0);
  EXPECT_GT(violated_models, 0);  // the penalty terms were exercised
}

INSTANTIATE_TEST_SUITE_P(PlannerProbe, ProbeStep, ::testing::Values(ProbeCase{8, 1}, ProbeCase{8, 2}, ProbeCase{25, 3}, ProbeCase{25, 4}),
                         [](const auto& info) {
                           char name[32];
                           std::snprintf(name, sizeof name, "N%d_seed%u", info.param.n, info.param.seed);
                           return std::string(name);
                         });

}  // namespace
