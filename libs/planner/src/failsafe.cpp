#include "failsafe.hpp"

#include <algorithm>
#include <cmath>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::planner::internal {

// Why: when the chance constraints cannot all be met, the soft optimum minimises cost + rho *
// (ellipse deficit), and the deficit shrinks fastest by driving *through* the obstacle; what
// matters then is whether and how hard the EV hits it.
ContactOutcome contact_outcome(const ContactCheck& check, double t, const std::vector<Eigen::Vector2d>& u,
                               const std::vector<Eigen::Vector4d>& xi, const std::vector<TrafficParticipant>& tps) {
  ContactOutcome out;
  const int n = static_cast<int>(u.size());
  BFTSMPC_CHECK(xi.size() == u.size() + 1, "inputs " << u.size() << ", states " << xi.size());
  const int sub = check.substeps;
  for (const auto& tp : tps) {
    bool tp_in_contact = false;
    const double hx = 0.5 * (check.ev_length_m + tp.length_m) + check.margin_m;
    const double hy = 0.5 * (check.ev_width_m + tp.width_m) + check.margin_m;
    for (size_t c = 0; c < tp.candidates.size(); ++c) {
      const auto& cand = tp.candidates[c];
      if (!cand.risk.active) continue;
      const auto& pos = cand.prediction.positions_m;
      const auto& cov = cand.prediction.position_covariance_m2;
      double worst = -1.0;  // largest relative speed while in contact, -1: no contact
      double first = std::numeric_limits<double>::infinity();  // first contact with this candidate
      double impact = 0.0;  // relative speed then
      for (int k = 0; k < n; ++k) {
        // TP centre at k*T and (k+1)*T; k = 0 extrapolated back from steps 1 and 2.
        const Eigen::Vector2d p1 = pos[static_cast<size_t>(k)];
        const Eigen::Vector2d p0 =
            k > 0 ? pos[static_cast<size_t>(k - 1)] : (n > 1 ? Eigen::Vector2d(2.0 * pos[0] - pos[1]) : pos[0]);
        const Eigen::Vector2d v_tp = (p1 - p0) / t;
        const Eigen::Matrix2d& s1 = cov[static_cast<size_t>(k)];
        const double gx = hx + check.sigma * std::sqrt(std::max(0.0, s1(0, 0)));
        const double gy = hy + check.sigma * std::sqrt(std::max(0.0, s1(1, 1)));
        const Eigen::Vector4d& e = xi[static_cast<size_t>(k)];
        const Eigen::Vector2d& a = u[static_cast<size_t>(k)];
        for (int j = 1; j <= sub; ++j) {
          const double tau = t * j / sub;
          if (k * t + tau > check.horizon_s + 1e-9) break;
          const Eigen::Vector2d pe(e(0) + e(1) * tau + 0.5 * a(0) * tau * tau, e(2) + e(3) * tau + 0.5 * a(1) * tau * tau);
          const Eigen::Vector2d ve(e(1) + a(0) * tau, e(3) + a(1) * tau);
          const Eigen::Vector2d pt = p0 + (p1 - p0) * (tau / t);
          if (std::abs(pe(0) - pt(0)) >= gx || std::abs(pe(1) - pt(1)) >= gy) continue;
          const double rel = (ve - v_tp).norm();
          if (worst < 0.0) impact = rel;
          worst = std::max(worst, rel);
          first = std::min(first, k * t + tau);
        }
      }
      if (worst < 0.0) continue;
      out.contact = true;
      out.speed_sum_mps += worst;
      out.earliest_contact_s = std::min(out.earliest_contact_s, first);
      tp_in_contact = true;
      out.expected_impact_mps += std::clamp(cand.risk.beta, 0.0, 1.0) * impact;
      if (impact > out.impact_speed_mps || out.impact_tp_id < 0) {
        out.impact_speed_mps = impact;
        out.impact_tp_id = tp.id;
        out.impact_candidate_index = static_cast<int>(c);
        out.impact_distance_k1_m = (Eigen::Vector2d(xi[1](0), xi[1](2)) - pos[0]).norm();
      }
      if (worst > out.speed_mps) {  // the candidate named in the reason, with its own first contact
        out.speed_mps = worst;
        out.tp_id = tp.id;
        out.candidate_index = static_cast<int>(c);
        out.first_contact_s = first;
      }
    }
    out.tps_in_contact += tp_in_contact ? 1 : 0;
  }
  return out;
}

bool slides_sideways(const LateralCoupling& coupling, const std::vector<Eigen::Vector4d>& xi, double ay_max_mps2,
                     double t) {
  BFTSMPC_CHECK(!xi.empty(), "no states");
  const double vy0 = std::abs(xi.front()(3));
  for (size_t k = 1; k < xi.size(); ++k) {
    const double shed = vy0 - 0.5 * ay_max_mps2 * t * static_cast<double>(k);
    if (std::abs(xi[k](3)) > std::max(coupling.limit_mps(xi[k](1)), shed) + 0.05) return true;
  }
  return false;
}

// Why the order among safe plans (docs/planner.md, "Degraded steps"): contact-free is not enough.
// Judged by soft cost alone, a plan that stays out of the footprint but deeper inside the safety
// ellipse could win on comfort, and so could a plan that keeps clear by sliding sideways at
// standstill, which a car cannot do; in the closed loop both left violations that braking at once
// avoided (safety battery).
namespace {
bool better_safe_plan(const FailSafeJudgement& a, const FailSafeJudgement& b) {
  if (a.slides != b.slides) return !a.slides;
  if (a.ellipse_violation < b.ellipse_violation - 1e-9) return true;
  if (a.ellipse_violation > b.ellipse_violation + 1e-9) return false;
  return a.soft_cost < b.soft_cost;
}
}  // namespace

FailSafeChoice choose_fail_safe(const std::vector<FailSafeJudgement>& plans, double tie_mps, double sample_s) {
  BFTSMPC_CHECK(!plans.empty(), "fail-safe choice among no plans");
  // Safe plans: contact-free themselves, or with a contact-free continuation after their first
  // step. The best of them by better_safe_plan().
  FailSafeChoice best;
  bool have_safe = false;
  for (size_t i = 0; i < plans.size(); ++i) {
    const FailSafeJudgement& p = plans[i];
    int basis_cont = -2;  // -2: not safe, -1: own trajectory, j: continuation j
    if (!p.own.contact)
      basis_cont = -1;
    else
      for (size_t j = 0; j < p.continuations.size() && basis_cont == -2; ++j)
        if (!p.continuations[j].contact) basis_cont = static_cast<int>(j);
    if (basis_cont == -2) continue;
    if (have_safe && !better_safe_plan(p, plans[best.index])) continue;
    have_safe = true;
    best.index = i;
    best.basis = basis_cont == -1 ? FailSafeBasis::own_trajectory : FailSafeBasis::continuation;
    best.continuation = basis_cont;
    best.outcome = basis_cont == -1 ? p.own : p.continuations[static_cast<size_t>(basis_cont)];
  }
  if (have_safe) return best;

  // No safe plan: the least severe contact of the plans' own trajectories (the continuations are
  // what the EV can still do after the first step, not what it intends to do: a swerve whose
  // braking continuation would stay clear of the neighbour lane's traffic is still a plan into
  // that traffic). Lexicographic with tolerances, filtered in passes (a pairwise "milder" with a
  // tolerance is not transitive): contact risk (sum of beta x impact speed) within tie_mps of the
  // lowest; the fewest TPs in contact; the latest first contact within one sample; then the largest distance to the
  // impact's candidate after the first step. Not the soft cost: its violation term is what drives
  // the soft optimum through the obstacle, and with a contact predicted comfort does not count.
  std::vector<size_t> keep(plans.size());
  for (size_t i = 0; i < keep.size(); ++i) keep[i] = i;
  auto filter = [&](auto key, double tol, bool lowest) {
    double ext = lowest ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
    for (size_t i : keep) ext = lowest ? std::min(ext, key(plans[i].own)) : std::max(ext, key(plans[i].own));
    std::erase_if(keep, [&](size_t i) {
      const double v = key(plans[i].own);
      return lowest ? v > ext + tol + 1e-9 : v < ext - tol - 1e-9;
    });
  };
  filter([](const ContactOutcome& o) { return o.expected_impact_mps; }, tie_mps, true);
  filter([](const ContactOutcome& o) { return static_cast<double>(o.tps_in_contact); }, 0.0, true);
  filter([](const ContactOutcome& o) { return o.earliest_contact_s; }, sample_s, false);
  BFTSMPC_CHECK(!keep.empty(), "fail-safe choice: nothing kept of " << plans.size() << " plans");
  size_t bi = keep.front();
  for (size_t i : keep)
    if (plans[i].own.impact_distance_k1_m > plans[bi].own.impact_distance_k1_m) bi = i;
  best.index = bi;
  best.basis = FailSafeBasis::least_severe;
  best.continuation = -1;
  best.outcome = plans[bi].own;
  return best;
}

}  // namespace bftsmpc::planner::internal
