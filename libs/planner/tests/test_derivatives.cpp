// Derivatives of both NLP formulations against central finite differences.
#include <gtest/gtest.h>

#include <random>

#include "ocp.hpp"
#include "ocp_test_data.hpp"

using namespace bftsmpc::planner;
using namespace bftsmpc::planner::internal;

namespace {

OcpData make_data(SizeLaw law, int n) {
  OcpData d = test::highway_like_ocp(n);
  d.state_lo.assign(static_cast<size_t>(n), Eigen::Vector3d(0, 1, -3));
  d.state_hi.assign(static_cast<size_t>(n), Eigen::Vector3d(40, 9.5, 3));
  d.slack_penalty = 100.0;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int r = 0; r < 3 * n; ++r) {
    CollisionRow row;
    row.k = 1 + r % n;
    row.law = law;
    row.mu = Eigen::Vector2d(27.0 * 0.2 * row.k + 8.0 * uni(rng), 2.0 + 3.0 * uni(rng));
    const double a = 5.0 + uni(rng), b = 2.5 + 0.5 * uni(rng);
    row.a = Eigen::Vector2d(1.0 / (a * a), 1.0 / (b * b)).asDiagonal();
    row.a(0, 1) = row.a(1, 0) = 0.1 * uni(rng) * std::sqrt(row.a(0, 0) * row.a(1, 1));
    Eigen::Matrix2d cov;
    cov << 0.3 + 0.1 * uni(rng), 0.01 * uni(rng), 0.0, 0.03;
    cov(1, 0) = cov(0, 1);
    row.w = 4.0 * row.a * cov * row.a;
    row.c = 1.0364333894937898 * (1.0 + 0.5 * uni(rng));
    d.rows.push_back(row);
  }
  return d;
}

std::vector<double> random_point(const Ocp& ocp, const OcpData& d, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<Eigen::Vector2d> u;
  for (int k = 0; k < d.n; ++k) u.emplace_back(2.0 * uni(rng), 1.0 * uni(rng));
  std::vector<double> z(static_cast<size_t>(ocp.n_vars()));
  ocp.initial_point(u, z.data());
  for (double& v : z) v += 0.3 * uni(rng);  // off the dynamics manifold for MS, positive-ish slacks
  return z;
}

Eigen::MatrixXd dense_jac(const Ocp& ocp, const std::vector<double>& z) {
  std::vector<int> r(static_cast<size_t>(ocp.nnz_jac())), c(r.size());
  std::vector<double> v(r.size());
  ocp.jac_structure(r.data(), c.data());
  ocp.jac_values(z.data(), v.data());
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(ocp.n_cons(), ocp.n_vars());
  for (size_t i = 0; i < r.size(); ++i) j(r[i], c[i]) += v[i];
  return j;
}

Eigen::VectorXd lagrangian_gradient(const Ocp& ocp, const std::vector<double>& z, double sigma,
                                    const Eigen::VectorXd& lambda) {
  Eigen::VectorXd g(ocp.n_vars());
  ocp.grad_f(z.data(), g.data());
  return sigma * g + dense_jac(ocp, z).transpose() * lambda;
}

void check_formulation(SizeLaw law, Formulation form, int n) {
  const OcpData d = make_data(law, n);
  const auto ocp = make_ocp(d, form);
  const int nv = ocp->n_vars(), nc = ocp->n_cons();
  for (unsigned seed : {1u, 2u, 3u}) {
    std::vector<double> z = random_point(*ocp, d, seed);
    const double eps = 1e-6;
    // Gradient.
    Eigen::VectorXd grad(nv);
    ocp->grad_f(z.data(), grad.data());
    for (int i = 0; i < nv; ++i) {
      auto zp = z, zm = z;
      zp[static_cast<size_t>(i)] += eps;
      zm[static_cast<size_t>(i)] -= eps;
      const double fd = (ocp->f(zp.data()) - ocp->f(zm.data())) / (2 * eps);
      EXPECT_NEAR(grad(i), fd, 1e-5 * (1.0 + std::abs(fd))) << "grad i=" << i;
    }
    // Jacobian.
    const Eigen::MatrixXd jac = dense_jac(*ocp, z);
    for (int i = 0; i < nv; ++i) {
      auto zp = z, zm = z;
      zp[static_cast<size_t>(i)] += eps;
      zm[static_cast<size_t>(i)] -= eps;
      Eigen::VectorXd gp(nc), gm(nc);
      ocp->g(zp.data(), gp.data());
      ocp->g(zm.data(), gm.data());
      const Eigen::VectorXd fd = (gp - gm) / (2 * eps);
      for (int r = 0; r < nc; ++r) EXPECT_NEAR(jac(r, i), fd(r), 1e-6 * (1.0 + std::abs(fd(r)))) << "jac " << r << "," << i;
    }
    // Hessian of the Lagrangian (lower triangle from Ipopt's triplets, symmetrised).
    std::mt19937 rng(seed + 100);
    std::uniform_real_distribution<double> uni(-2.0, 2.0);
    Eigen::VectorXd lambda(nc);
    for (int r = 0; r < nc; ++r) lambda(r) = uni(rng);
    const double sigma = 0.7;
    std::vector<int> hr(static_cast<size_t>(ocp->nnz_hess())), hc(hr.size());
    std::vector<double> hv(hr.size());
    ocp->hess_structure(hr.data(), hc.data());
    ocp->hess_values(z.data(), sigma, lambda.data(), hv.data());
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nv, nv);
    for (size_t i = 0; i < hr.size(); ++i) {
      ASSERT_GE(hr[i], hc[i]) << "Hessian entries must be in the lower triangle";
      h(hr[i], hc[i]) += hv[i];
      if (hr[i] != hc[i]) h(hc[i], hr[i]) += hv[i];
    }
    for (int i = 0; i < nv; ++i) {
      auto zp = z, zm = z;
      zp[static_cast<size_t>(i)] += eps;
      zm[static_cast<size_t>(i)] -= eps;
      const Eigen::VectorXd fd =
          (lagrangian_gradient(*ocp, zp, sigma, lambda) - lagrangian_gradient(*ocp, zm, sigma, lambda)) / (2 * eps);
      for (int j = 0; j < nv; ++j) EXPECT_NEAR(h(j, i), fd(j), 1e-5 * (1.0 + std::abs(fd(j)))) << "hess " << j << "," << i;
    }
  }
}

}  // namespace

TEST(Derivatives, SingleShootingConfidenceRegion) { check_formulation(SizeLaw::confidence_region, Formulation::single_shooting, 8); }
TEST(Derivatives, SingleShootingLinearizedGaussian) { check_formulation(SizeLaw::linearized_gaussian, Formulation::single_shooting, 8); }
TEST(Derivatives, MultipleShootingConfidenceRegion) { check_formulation(SizeLaw::confidence_region, Formulation::multiple_shooting, 8); }
TEST(Derivatives, MultipleShootingLinearizedGaussian) { check_formulation(SizeLaw::linearized_gaussian, Formulation::multiple_shooting, 8); }
TEST(Derivatives, SingleShootingShortHorizon) { check_formulation(SizeLaw::linearized_gaussian, Formulation::single_shooting, 3); }

TEST(Derivatives, FormulationsAgreeOnValues) {
  // Same inputs -> same cost and collision-row values in both formulations (MS at a dynamically
  // consistent point).
  const OcpData d = make_data(SizeLaw::linearized_gaussian, 8);
  const auto ss = make_ocp(d, Formulation::single_shooting);
  const auto ms = make_ocp(d, Formulation::multiple_shooting);
  std::vector<Eigen::Vector2d> u;
  for (int k = 0; k < 8; ++k) u.emplace_back(0.3 * k - 1.0, 0.5 - 0.1 * k);
  std::vector<double> zs(static_cast<size_t>(ss->n_vars())), zm(static_cast<size_t>(ms->n_vars()));
  ss->initial_point(u, zs.data());
  ms->initial_point(u, zm.data());
  EXPECT_NEAR(ss->f(zs.data()), ms->f(zm.data()), 1e-9 * std::abs(ss->f(zs.data())));
  Eigen::VectorXd gs(ss->n_cons()), gm(ms->n_cons());
  ss->g(zs.data(), gs.data());
  ms->g(zm.data(), gm.data());
  const int nr = static_cast<int>(d.rows.size());
  for (int r = 0; r < nr; ++r) EXPECT_NEAR(gs(r), gm(4 * 8 + r), 1e-10);
  for (int i = 0; i < 4 * 8; ++i) EXPECT_NEAR(gm(i), 0.0, 1e-10);
}
