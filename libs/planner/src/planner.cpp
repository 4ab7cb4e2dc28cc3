#include "bftsmpc/planner/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/planner/size_law.hpp"
#include "failsafe.hpp"
#include "ipopt_adapter.hpp"
#include "ocp.hpp"
#include "probe.hpp"

namespace bftsmpc::planner {

using internal::CollisionRow;
using internal::ContactOutcome;
using internal::OcpData;

namespace {

bool finite2(const Eigen::Vector2d& v) { return std::isfinite(v(0)) && std::isfinite(v(1)); }

// Why: the planner must never act on garbage; the message names the first bad value.
std::string find_invalid_input(const EgoState& ego, const std::vector<TrafficParticipant>& tps,
                               const PlanReference& ref, int n) {
  std::ostringstream os;
  if (!ego.as_vector().allFinite()) {
    os << "ego state not finite: x_m=" << ego.x_m << " vx_mps=" << ego.vx_mps << " y_m=" << ego.y_m
       << " vy_mps=" << ego.vy_mps;
    return os.str();
  }
  if (!std::isfinite(ref.v_ref_mps) || !std::isfinite(ref.lane_centre_y_m)) {
    os << "reference not finite: v_ref_mps=" << ref.v_ref_mps << " lane_centre_y_m=" << ref.lane_centre_y_m;
    return os.str();
  }
  for (double c : ref.lane_centres_m)
    if (!std::isfinite(c)) {
      os << "reference lane centre not finite: " << c;
      return os.str();
    }
  for (size_t i = 0; i < tps.size(); ++i) {
    const auto& tp = tps[i];
    if (!(std::isfinite(tp.length_m) && tp.length_m > 0.0 && std::isfinite(tp.width_m) && tp.width_m > 0.0)) {
      os << "TP id " << tp.id << ": length_m=" << tp.length_m << " width_m=" << tp.width_m << " must be > 0";
      return os.str();
    }
    for (size_t c = 0; c < tp.candidates.size(); ++c) {
      const auto& cand = tp.candidates[c];
      const auto& r = cand.risk;
      if (!(r.beta >= 0.0 && r.beta <= 1.0)) {
        os << "TP id " << tp.id << " candidate " << c << ": beta=" << r.beta << " must be in [0, 1]";
        return os.str();
      }
      if (!(std::isfinite(r.scale) && r.scale > 0.0)) {
        os << "TP id " << tp.id << " candidate " << c << ": scale=" << r.scale << " must be finite and > 0";
        return os.str();
      }
      if (!r.active) continue;
      const auto& p = cand.prediction;
      if (static_cast<int>(p.positions_m.size()) < n || static_cast<int>(p.position_covariance_m2.size()) < n) {
        os << "TP id " << tp.id << " candidate " << c << ": " << p.positions_m.size() << " positions and "
           << p.position_covariance_m2.size() << " covariances, horizon needs " << n;
        return os.str();
      }
      for (int k = 0; k < n; ++k) {
        const auto& cov = p.position_covariance_m2[static_cast<size_t>(k)];
        if (!finite2(p.positions_m[static_cast<size_t>(k)]) || !cov.allFinite() || cov(0, 0) < 0.0 || cov(1, 1) < 0.0) {
          os << "TP id " << tp.id << " candidate " << c << " step " << (k + 1)
             << ": position or covariance not finite (or negative variance)";
          return os.str();
        }
      }
    }
  }
  return {};
}

// What a degraded plan is: Ipopt's soft optimum from a guess, a probed basin, or an evasive
// manoeuvre evaluated for its collision outcome only.
enum class DegradedSource { ipopt, probe, emergency_brake, brake_swerve };

struct Candidate {
  InitialGuess guess = InitialGuess::lane_keeping;
  DegradedSource source = DegradedSource::ipopt;
  std::vector<Eigen::Vector2d> u;
  std::vector<Eigen::Vector4d> xi;
  double cost = 0.0;
  double row_violation = 0.0;
  int worst_row = -1;
  double state_violation = 0.0;
  bool finite = false;
  internal::SolveOutcome outcome = internal::SolveOutcome::failed;
  std::string ipopt_status;
  int iterations = 0;
  std::vector<double> z;
  internal::Duals duals;
  // The step deadline stopped this solve: the plan is the rollout of Ipopt iterate `iterate`
  // (0 = the starting point) of it.
  bool interrupted = false;
  int iterate = -1;
};

// What the step deadline did this step (PlanResult::deadline_hit).
struct DeadlineHit {
  bool hit = false;
  InitialGuess guess = InitialGuess::lane_keeping;  // of the stopped solve
  int iterations = 0;                               // Ipopt iterations when it stopped
  double elapsed_ms = 0.0;                          // step time at the clock reading that stopped it
};

struct WarmStart {
  std::vector<uint64_t> var_keys, con_keys;
  std::vector<double> z_l, z_u, lambda;
};

// Shifts the previous step's multipliers onto the new problem: entry (.., k) takes the previous
// (.., k + 1), the last step keeps its own; entries without a counterpart start at small values.
internal::Duals shift_duals(const WarmStart& w, const internal::Ocp& ocp) {
  std::unordered_map<uint64_t, size_t> var_index, con_index;
  for (size_t i = 0; i < w.var_keys.size(); ++i) var_index.emplace(w.var_keys[i], i);
  for (size_t i = 0; i < w.con_keys.size(); ++i) con_index.emplace(w.con_keys[i], i);
  auto find = [](const std::unordered_map<uint64_t, size_t>& index, uint64_t key) -> long {
    const int k = internal::key_step(key);
    auto it = index.find(internal::key_with_step(key, k + 1));
    if (it == index.end()) it = index.find(key);
    return it == index.end() ? -1 : static_cast<long>(it->second);
  };
  internal::Duals d;
  const auto vk = ocp.var_keys();
  const auto ck = ocp.con_keys();
  d.z_l.assign(vk.size(), 1e-2);
  d.z_u.assign(vk.size(), 1e-2);
  d.lambda.assign(ck.size(), 0.0);
  for (size_t i = 0; i < vk.size(); ++i)
    if (long j = find(var_index, vk[i]); j >= 0) d.z_l[i] = w.z_l[static_cast<size_t>(j)], d.z_u[i] = w.z_u[static_cast<size_t>(j)];
  for (size_t i = 0; i < ck.size(); ++i)
    if (long j = find(con_index, ck[i]); j >= 0) d.lambda[i] = w.lambda[static_cast<size_t>(j)];
  return d;
}

}  // namespace

// A probed basin counts as nearly feasible (worth an Ipopt safety-net solve) below this violation
// in ellipse-function units; the penalty probe ends slightly inside binding ellipses.
constexpr double kProbeNearFeasible = 0.05;
// Barrier parameter of the shifted warm start: it sits next to the solution (monotone strategy).
constexpr double kShiftedWarmMuInit = 1e-5;
// A probed plan whose positions stay within this distance of the shifted solution's is taken to
// be in the same basin and not polished again [m].
constexpr double kSameBasinDistance_m = 0.5;

struct Planner::Impl {
  PlannerConfig cfg;
  const Clock* clock = nullptr;
  SteadyClock own_clock;
  std::unique_ptr<internal::IpoptSolver> solver;
  std::vector<Eigen::Vector2d> last_inputs;
  Eigen::Vector2d u_prev = Eigen::Vector2d::Zero();
  WarmStart warm;  // multipliers of the last winning solve (empty: none)
  int64_t step_start_ns = 0;
  DeadlineHit deadline;  // of the current step

  Eigen::Vector2d clamp_u(const Eigen::Vector2d& u) const {
    return {std::clamp(u(0), cfg.ax_min_mps2, cfg.ax_max_mps2), std::clamp(u(1), cfg.ay_min_mps2, cfg.ay_max_mps2)};
  }

  // Rolls a simple feedback policy out: a_x from ax_of(v_x), a_y a PD law towards target_y. The
  // inputs respect the input bounds and, where possible, the velocity bounds.
  // From `start` at step k0 (default: xi0 at 0) to step N: N - k0 inputs.
  template <typename AxPolicy>
  std::vector<Eigen::Vector2d> policy_inputs(const OcpData& d, AxPolicy ax_of, double target_y, double omega) const {
    return policy_inputs(d, d.xi0, 0, ax_of, target_y, omega);
  }
  // With `coupling`, a_y is further clamped so that the lateral speed does not grow beyond the
  // coupling's limit at the next step's v_x (it is not forced down to it: the PD law and the
  // lateral damping of braking do that).
  template <typename AxPolicy>
  std::vector<Eigen::Vector2d> policy_inputs(const OcpData& d, const Eigen::Vector4d& start, int k0, AxPolicy ax_of,
                                             double target_y, double omega,
                                             const internal::LateralCoupling* coupling = nullptr) const {
    std::vector<Eigen::Vector2d> u;
    Eigen::Vector4d s = start;
    const double t = d.t;
    for (int k = k0; k < d.n; ++k) {
      const Eigen::Vector3d& lo = d.state_lo[static_cast<size_t>(k)];
      const Eigen::Vector3d& hi = d.state_hi[static_cast<size_t>(k)];
      double ax = ax_of(s(1));
      ax = std::clamp(ax, std::max(cfg.ax_min_mps2, std::min((lo(0) - s(1)) / t, cfg.ax_max_mps2)),
                      std::min(cfg.ax_max_mps2, std::max((hi(0) - s(1)) / t, cfg.ax_min_mps2)));
      double ay = -omega * omega * (s(2) - target_y) - 2.0 * omega * s(3);
      ay = std::clamp(ay, std::max(cfg.ay_min_mps2, std::min((lo(2) - s(3)) / t, cfg.ay_max_mps2)),
                      std::min(cfg.ay_max_mps2, std::max((hi(2) - s(3)) / t, cfg.ay_min_mps2)));
      if (coupling != nullptr) {
        const double vy_max = coupling->limit_mps(s(1) + ax * t);
        const double lo_ay = std::min(std::clamp((-vy_max - s(3)) / t, cfg.ay_min_mps2, cfg.ay_max_mps2), 0.0);
        const double hi_ay = std::max(std::clamp((vy_max - s(3)) / t, cfg.ay_min_mps2, cfg.ay_max_mps2), 0.0);
        ay = std::clamp(ay, lo_ay, hi_ay);
      }
      u.emplace_back(ax, ay);
      s = internal::rollout(s, {u.back()}, t).back();
    }
    return u;
  }

  std::vector<Eigen::Vector2d> lane_inputs(const OcpData& d, double v_ref, double target_y, double omega) const {
    return policy_inputs(d, [v_ref](double vx) { return 1.0 * (v_ref - vx); }, target_y, omega);
  }

  // Emergency braking with lateral damping (used for fallback_brake).
  std::vector<Eigen::Vector2d> brake_inputs(const Eigen::Vector4d& xi0, int n) const {
    std::vector<Eigen::Vector2d> u;
    Eigen::Vector4d s = xi0;
    for (int k = 0; k < n; ++k) {
      u.push_back(emergency_brake_input(cfg, EgoState::from_vector(s)));
      s = internal::rollout(s, {u.back()}, cfg.sample_time_s).back();
    }
    return u;
  }

  // Full braking (down to vx_min) while steering with a PD law to target_y: the evasive
  // manoeuvres of a degraded step. Under fail_safe the swerve keeps to the lateral coupling (no
  // sideways slide while braking to a stop); collision_outcome keeps the uncoupled swerve it was
  // measured with (A/B).
  std::vector<Eigen::Vector2d> brake_swerve_inputs(const OcpData& d, double target_y) const {
    return brake_swerve_inputs(d, d.xi0, 0, target_y);
  }
  std::vector<Eigen::Vector2d> brake_swerve_inputs(const OcpData& d, const Eigen::Vector4d& start, int k0,
                                                   double target_y) const {
    const internal::LateralCoupling coupling;
    return policy_inputs(
        d, start, k0, [this](double vx) { return std::max(cfg.ax_min_mps2, (cfg.vx_min_mps - vx) / cfg.sample_time_s); },
        target_y, 2.0, cfg.degraded_choice == DegradedChoice::fail_safe ? &coupling : nullptr);
  }

  // State bounds for k = 1..N, widened where even a recovery manoeuvre from xi0 cannot meet them
  // (initial state outside the bounds, or moving out too fast). Returns a reason when widened.
  std::string make_state_bounds(OcpData& d) const {
    const int n = d.n;
    d.state_lo.assign(static_cast<size_t>(n), Eigen::Vector3d(cfg.vx_min_mps, cfg.y_min_m, cfg.vy_min_mps));
    d.state_hi.assign(static_cast<size_t>(n), Eigen::Vector3d(cfg.vx_max_mps, cfg.y_max_m, cfg.vy_max_mps));
    // Recovery: hold v_x inside its bounds with full authority; PD towards the lateral corridor.
    const double y_mid = 0.5 * (cfg.y_min_m + cfg.y_max_m);
    const double y_target = std::clamp(d.xi0(2), cfg.y_min_m + 0.1 * (y_mid - cfg.y_min_m),
                                       cfg.y_max_m - 0.1 * (cfg.y_max_m - y_mid));
    const auto u = policy_inputs(
        d,
        [this](double vx) {
          if (vx < cfg.vx_min_mps) return cfg.ax_max_mps2;
          if (vx > cfg.vx_max_mps) return cfg.ax_min_mps2;
          return 0.0;
        },
        y_target, 2.0);
    const auto xi = internal::rollout(d.xi0, u, d.t);
    const double margin = 1e-3;
    std::ostringstream os;
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector3d v(xi[static_cast<size_t>(k)](1), xi[static_cast<size_t>(k)](2), xi[static_cast<size_t>(k)](3));
      for (int c = 0; c < 3; ++c) {
        auto& lo = d.state_lo[static_cast<size_t>(k - 1)](c);
        auto& hi = d.state_hi[static_cast<size_t>(k - 1)](c);
        if (v(c) < lo) lo = v(c) - margin;
        if (v(c) > hi) hi = v(c) + margin;
      }
    }
    const Eigen::Vector3d lo0(cfg.vx_min_mps, cfg.y_min_m, cfg.vy_min_mps), hi0(cfg.vx_max_mps, cfg.y_max_m, cfg.vy_max_mps);
    bool widened = false;
    for (int k = 0; k < n && !widened; ++k)
      widened = (d.state_lo[static_cast<size_t>(k)] - lo0).cwiseAbs().maxCoeff() > 0 ||
                (d.state_hi[static_cast<size_t>(k)] - hi0).cwiseAbs().maxCoeff() > 0;
    if (!widened) return {};
    os << "initial state cannot meet the state bounds (vx_mps=" << d.xi0(1) << " in [" << cfg.vx_min_mps << ", "
       << cfg.vx_max_mps << "], y_m=" << d.xi0(2) << " in [" << cfg.y_min_m << ", " << cfg.y_max_m
       << "], vy_mps=" << d.xi0(3) << " in [" << cfg.vy_min_mps << ", " << cfg.vy_max_mps << "]): bounds relaxed";
    return os.str();
  }

  void make_rows(OcpData& d, const std::vector<TrafficParticipant>& tps) const {
    const double t = d.t;
    for (size_t i = 0; i < tps.size(); ++i) {
      const auto& tp = tps[i];
      const Eigen::Vector2d fp =
          footprint_semi_axes(cfg.ev_length_m, cfg.ev_width_m, tp.length_m, tp.width_m, cfg.footprint_enclosing_factor);
      for (size_t c = 0; c < tp.candidates.size(); ++c) {
        const auto& cand = tp.candidates[c];
        if (!cand.risk.active) continue;
        const double beta = std::min(cand.risk.beta, cfg.beta_cap);
        if (cfg.size_law == SizeLaw::linearized_gaussian && !cfg.linearized_keep_footprint &&
            beta < cfg.beta_min_linearized)
          continue;
        const double sc = cand.risk.scale;
        for (int k = 1; k <= d.n; ++k) {
          const Eigen::Vector2d mu = cand.prediction.positions_m[static_cast<size_t>(k - 1)];
          const Eigen::Matrix2d cov = cand.prediction.position_covariance_m2[static_cast<size_t>(k - 1)];
          CollisionRow row;
          row.k = k;
          row.mu = mu;
          row.law = cfg.size_law;
          row.tp_index = static_cast<int>(i);
          row.tp_id = tp.id;
          row.candidate_index = static_cast<int>(c);
          Eigen::Vector2d half;  // half extents of the keep-out region's bounding box
          if (cfg.size_law == SizeLaw::confidence_region) {
            const Eigen::Vector2d ab = confidence_region_semi_axes(fp, beta, cov);
            row.a = sc * Eigen::Vector2d(1.0 / (ab(0) * ab(0)), 1.0 / (ab(1) * ab(1))).asDiagonal();
            half = ab / std::sqrt(sc);
          } else {
            row.a = sc * Eigen::Vector2d(1.0 / (fp(0) * fp(0)), 1.0 / (fp(1) * fp(1))).asDiagonal();
            const Eigen::Matrix2d sym = 0.5 * (cov + cov.transpose());
            row.w = 4.0 * row.a * sym * row.a;
            row.c = linearized_quantile(beta, cfg.linearized_keep_footprint);
            // h < 0 only where |v| < rho, v = A^(1/2) d (see docs/planner.md).
            const Eigen::Vector2d sa(std::sqrt(row.a(0, 0)), std::sqrt(row.a(1, 1)));
            Eigen::Matrix2d m = sa.asDiagonal() * sym * sa.asDiagonal();
            const double lmax = 0.5 * (m.trace() + std::sqrt(std::max(0.0, (m(0, 0) - m(1, 1)) * (m(0, 0) - m(1, 1)) + 4.0 * m(0, 1) * m(0, 1))));
            const double cp = row.c * std::sqrt(std::max(0.0, lmax));
            const double rho = cp > 0.0 ? cp + std::sqrt(cp * cp + 1.0) : 1.0;
            half = rho * fp / std::sqrt(sc);
          }
          if (cfg.prune_unreachable) {
            const double tk = k * t;
            const double x_free = d.xi0(0) + d.xi0(1) * tk, y_free = d.xi0(2) + d.xi0(3) * tk;
            const double x_lo = x_free + 0.5 * cfg.ax_min_mps2 * tk * tk, x_hi = x_free + 0.5 * cfg.ax_max_mps2 * tk * tk;
            const double y_lo = std::max(y_free + 0.5 * cfg.ay_min_mps2 * tk * tk, d.state_lo[static_cast<size_t>(k - 1)](1));
            const double y_hi = std::min(y_free + 0.5 * cfg.ay_max_mps2 * tk * tk, d.state_hi[static_cast<size_t>(k - 1)](1));
            const double m = 0.1;  // [m]
            if (mu(0) + half(0) < x_lo - m || mu(0) - half(0) > x_hi + m || mu(1) + half(1) < y_lo - m ||
                mu(1) - half(1) > y_hi + m)
              continue;
          }
          d.rows.push_back(row);
        }
      }
    }
  }

  Candidate evaluate(const OcpData& d, InitialGuess guess, std::vector<Eigen::Vector2d> u) const {
    Candidate c;
    c.guess = guess;
    for (auto& uk : u) uk = clamp_u(uk);
    c.u = std::move(u);
    c.xi = internal::rollout(d.xi0, c.u, d.t);
    c.finite = true;
    for (const auto& s : c.xi) c.finite = c.finite && s.allFinite();
    if (!c.finite) return c;
    c.cost = internal::cost10(d, c.u, c.xi);
    for (size_t r = 0; r < d.rows.size(); ++r) {
      const auto& row = d.rows[r];
      const Eigen::Vector4d& s = c.xi[static_cast<size_t>(row.k)];
      const double v = -internal::eval_row(row, Eigen::Vector2d(s(0), s(2))).h;
      if (v > c.row_violation) c.row_violation = v, c.worst_row = static_cast<int>(r);
    }
    for (int k = 1; k <= d.n; ++k) {
      const Eigen::Vector4d& s = c.xi[static_cast<size_t>(k)];
      const Eigen::Vector3d v(s(1), s(2), s(3));
      c.state_violation = std::max(c.state_violation, (d.state_lo[static_cast<size_t>(k - 1)] - v).maxCoeff());
      c.state_violation = std::max(c.state_violation, (v - d.state_hi[static_cast<size_t>(k - 1)]).maxCoeff());
    }
    c.finite = std::isfinite(c.cost) && std::isfinite(c.row_violation) && std::isfinite(c.state_violation);
    return c;
  }

  bool feasible(const Candidate& c) const {
    return c.finite && c.outcome != internal::SolveOutcome::failed && c.row_violation <= cfg.violation_tolerance &&
           c.state_violation <= 1e-4;
  }

  // The plan a solve stopped by the step deadline contributes: among the iterates Ipopt reached
  // (read in intermediate_callback), the one whose input rollout meets the constraints with the
  // lowest cost (10), a later iterate winning a tie; if none does, the current iterate (the one
  // the deadline stopped at), which then competes as a degraded plan. The plan is always the
  // rollout of the iterate's inputs through the exact dynamics (evaluate()): in single shooting
  // that is the iterate itself, in multiple shooting the iterate's states may still violate the
  // dynamics equalities and are discarded. Ipopt's iterates lie within the (relaxed by 1e-8)
  // bounds; evaluate() clamps the inputs to the exact ones. No multipliers: an unfinished solve's
  // are no warm start for the next step.
  Candidate deadline_candidate(const OcpData& d, InitialGuess g, const internal::SolveResult& sr,
                               const internal::Ocp& ocp) const {
    const size_t n = static_cast<size_t>(ocp.n_vars());
    Candidate best;
    bool have_feasible = false;
    for (size_t i = 0; i < sr.iterates.size(); ++i) {
      if (sr.iterates[i].size() != n) continue;
      Candidate c = evaluate(d, g, ocp.inputs(sr.iterates[i].data()));
      c.outcome = internal::SolveOutcome::deadline;
      c.iterate = static_cast<int>(i);
      if (feasible(c) && (!have_feasible || c.cost <= best.cost)) {
        best = std::move(c);
        have_feasible = true;
      }
    }
    if (!have_feasible) {
      const std::vector<double>* current = sr.z.size() == n ? &sr.z : nullptr;
      if (current == nullptr && !sr.iterates.empty() && sr.iterates.back().size() == n) current = &sr.iterates.back();
      if (current != nullptr) {
        best = evaluate(d, g, ocp.inputs(current->data()));
        best.iterate = sr.iterations;
      } else {
        best.guess = g;
      }
      best.outcome = internal::SolveOutcome::deadline;
    }
    best.interrupted = true;
    best.ipopt_status = sr.ipopt_status;
    best.iterations = sr.iterations;
    return best;
  }

  // "step deadline hit: ..." for the reason of a step the deadline cut short.
  std::string deadline_note() const {
    std::ostringstream os;
    os << "step deadline hit: Ipopt stopped at iteration " << deadline.iterations << " of the solve from guess "
       << to_string(deadline.guess) << ", " << deadline.elapsed_ms << " ms into the step (step_time_budget_s="
       << cfg.step_time_budget_s << ")";
    return os.str();
  }

  PlanResult fill(const Candidate& c, PlanStatus status, std::string reason) const {
    PlanResult r;
    r.u0 = c.u.front();
    r.inputs = c.u;
    for (const auto& s : c.xi) r.states.push_back(EgoState::from_vector(s));
    r.status = status;
    r.reason = std::move(reason);
    r.cost = c.cost;
    r.max_violation = c.row_violation;
    r.winning_guess = c.guess;
    r.iterations = c.iterations;
    return r;
  }

  PlanResult fallback(const EgoState& ego, const PlanReference& ref, std::string reason) const {
    Eigen::Vector4d xi0 = ego.as_vector();
    for (int i = 0; i < 4; ++i)
      if (!std::isfinite(xi0(i))) xi0(i) = 0.0;
    OcpData d;
    d.n = cfg.horizon_steps;
    d.t = cfg.sample_time_s;
    d.xi0 = xi0;
    d.u_prev = u_prev;
    d.ref = Eigen::Vector4d(0.0, std::isfinite(ref.v_ref_mps) ? ref.v_ref_mps : 0.0,
                            std::isfinite(ref.lane_centre_y_m) ? ref.lane_centre_y_m : xi0(2), 0.0);
    d.q = Eigen::Vector4d(cfg.q_diag.data()), d.p = Eigen::Vector4d(cfg.p_diag.data());
    d.r = Eigen::Vector2d(cfg.r_diag.data()), d.s = Eigen::Vector2d(cfg.s_diag.data());
    Candidate c;
    c.u = brake_inputs(xi0, d.n);
    c.xi = internal::rollout(xi0, c.u, d.t);
    c.cost = internal::cost10(d, c.u, c.xi);
    if (!std::isfinite(c.cost)) c.cost = std::numeric_limits<double>::max();
    c.guess = InitialGuess::braking;
    return fill(c, PlanStatus::fallback_brake, std::move(reason));
  }

  PlanResult plan(const EgoState& ego, const std::vector<TrafficParticipant>& tps, const PlanReference& ref) {
    const int64_t t0 = clock->now_ns();
    step_start_ns = t0;
    deadline = DeadlineHit{};
    PlanResult result = plan_impl(ego, tps, ref);
    result.solve_ms = static_cast<double>(clock->now_ns() - t0) * 1e-6;
    BFTSMPC_CHECK(result.u0.allFinite() && result.inputs.size() == static_cast<size_t>(cfg.horizon_steps),
                  "u0=" << result.u0.transpose() << " inputs=" << result.inputs.size());
    last_inputs = result.inputs;
    u_prev = result.u0;
    return result;
  }

  PlanResult plan_impl(const EgoState& ego, const std::vector<TrafficParticipant>& tps, const PlanReference& ref) {
    const int n = cfg.horizon_steps;
    if (std::string bad = find_invalid_input(ego, tps, ref, n); !bad.empty()) {
      warm = WarmStart{};  // the next shifted guess is this brake plan: no multipliers fit it
      return fallback(ego, ref, "invalid input: " + bad);
    }

    OcpData d;
    d.n = n;
    d.t = cfg.sample_time_s;
    d.xi0 = ego.as_vector();
    d.u_prev = u_prev;
    d.ref = Eigen::Vector4d(0.0, ref.v_ref_mps, ref.lane_centre_y_m, 0.0);
    d.q = Eigen::Vector4d(cfg.q_diag.data()), d.p = Eigen::Vector4d(cfg.p_diag.data());
    d.r = Eigen::Vector2d(cfg.r_diag.data()), d.s = Eigen::Vector2d(cfg.s_diag.data());
    d.u_lo = Eigen::Vector2d(cfg.ax_min_mps2, cfg.ay_min_mps2);
    d.u_hi = Eigen::Vector2d(cfg.ax_max_mps2, cfg.ay_max_mps2);
    d.slack_penalty = cfg.slack_penalty;
    const std::string relaxed = make_state_bounds(d);
    make_rows(d, tps);
    const Formulation form = effective_formulation(cfg);
    const auto ocp = internal::make_ocp(d, form);

    // Initial guesses (duplicates dropped).
    std::vector<std::pair<InitialGuess, std::vector<Eigen::Vector2d>>> guesses;
    std::vector<double> lanes = ref.lane_centres_m;
    std::sort(lanes.begin(), lanes.end());
    double current = ref.lane_centre_y_m;
    if (!lanes.empty())
      current = *std::min_element(lanes.begin(), lanes.end(),
                                  [&](double a, double b) { return std::abs(a - d.xi0(2)) < std::abs(b - d.xi0(2)); });
    for (InitialGuess g : cfg.initial_guesses) {
      std::vector<Eigen::Vector2d> u;
      switch (g) {
        case InitialGuess::shifted:
          if (last_inputs.size() != static_cast<size_t>(n)) continue;
          u.assign(last_inputs.begin() + 1, last_inputs.end());
          u.push_back(last_inputs.back());
          break;
        case InitialGuess::lane_keeping: u = lane_inputs(d, ref.v_ref_mps, ref.lane_centre_y_m, 1.5); break;
        case InitialGuess::braking:
          u = policy_inputs(d, [this](double) { return cfg.braking_guess_ax_mps2; }, ref.lane_centre_y_m, 1.5);
          break;
        case InitialGuess::swing_left: {
          auto it = std::find_if(lanes.begin(), lanes.end(), [&](double y) { return y > current + 0.5; });
          if (it == lanes.end()) continue;
          u = lane_inputs(d, ref.v_ref_mps, *it, 2.0);
          break;
        }
        case InitialGuess::swing_right: {
          auto it = std::find_if(lanes.rbegin(), lanes.rend(), [&](double y) { return y < current - 0.5; });
          if (it == lanes.rend()) continue;
          u = lane_inputs(d, ref.v_ref_mps, *it, 2.0);
          break;
        }
      }
      for (auto& uk : u) uk = clamp_u(uk);
      bool duplicate = false;
      for (const auto& [g2, u2] : guesses) {
        double diff = 0.0;
        for (int k = 0; k < n; ++k) diff = std::max(diff, (u[static_cast<size_t>(k)] - u2[static_cast<size_t>(k)]).cwiseAbs().maxCoeff());
        duplicate = duplicate || diff < 1e-3;
      }
      if (!duplicate) guesses.emplace_back(g, std::move(u));
    }

    std::vector<Candidate> cands;
    std::vector<Candidate> probe_plans;  // the probed basins, for the degraded choice only
    int iterations_total = 0;
    int solved = 0;
    int probed = 0;
    {
      auto lock = internal::lock_process_solver();
      if (!solver) solver = std::make_unique<internal::IpoptSolver>(cfg);
      std::vector<double> z0(static_cast<size_t>(ocp->n_vars()));
      double best_cost = std::numeric_limits<double>::infinity();
      // Real-time budget of the whole step: no new solve starts after it (the first solve always
      // starts); a running solve is stopped at it (deadline_in_solver) or, without, has its CPU
      // limit cut to what is left.
      auto elapsed_s = [&]() { return static_cast<double>(clock->now_ns() - step_start_ns) * 1e-9; };
      auto over_budget = [&]() { return deadline.hit || (solved > 0 && elapsed_s() >= cfg.step_time_budget_s); };
      // The same deadline inside each solve (PlannerConfig::deadline_in_solver), on the same clock.
      internal::SolveDeadline solve_deadline;
      solve_deadline.clock = clock;
      solve_deadline.deadline_ns = step_start_ns + static_cast<int64_t>(std::llround(cfg.step_time_budget_s * 1e9));
      auto ipopt_from = [&](InitialGuess g, const std::vector<Eigen::Vector2d>& u) {
        ocp->initial_point(u, z0.data());
        internal::Duals warm_duals;
        bool use_warm = g == InitialGuess::shifted && !warm.var_keys.empty();
        if (use_warm) warm_duals = shift_duals(warm, *ocp);
        // probe_then_ipopt: a probed basin is polished from the multipliers of this step's shifted
        // solve (same problem, same layout) and mu = probe_polish_mu_init; a cold start from
        // mu = 0.1 takes 10-20 iterations and set the p99, mu = 1e-5 lost the overtaking basin
        // in 4 of 40 highway runs (docs/BENCHMARKS.md, "Planner benchmark").
        if (!use_warm && cfg.multistart == MultistartMode::probe_then_ipopt && !cands.empty() &&
            cands.front().guess == InitialGuess::shifted && !cands.front().duals.lambda.empty()) {
          warm_duals = cands.front().duals;
          use_warm = true;
        }
        // With the deadline inside the solve, Ipopt's own limit stays max_cpu_time_s: the deadline is
        // then enforced exactly and on the planner's clock, where a limit cut to the rest would be
        // measured on Ipopt's (the steady clock) and, with a 1 ms floor, overshoot it. Without,
        // the cut is all there is (the behaviour before deadline_in_solver).
        const double cpu_limit = cfg.deadline_in_solver
                                     ? cfg.max_cpu_time_s
                                     : std::max(1e-3, std::min(cfg.max_cpu_time_s, cfg.step_time_budget_s - elapsed_s()));
        const double mu = g == InitialGuess::shifted ? kShiftedWarmMuInit : cfg.probe_polish_mu_init;
        internal::SolveResult sr = solver->solve(*ocp, z0, use_warm ? &warm_duals : nullptr, solved > 0, cpu_limit, mu,
                                                 cfg.deadline_in_solver ? &solve_deadline : nullptr);
        ++solved;
        iterations_total += sr.iterations;
        if (sr.deadline_hit) {
          deadline.hit = true;
          deadline.guess = g;
          deadline.iterations = sr.iterations;
          deadline.elapsed_ms = static_cast<double>(sr.deadline_seen_ns - step_start_ns) * 1e-6;
          Candidate c = deadline_candidate(d, g, sr, *ocp);
          if (feasible(c)) best_cost = std::min(best_cost, c.cost);
          cands.push_back(std::move(c));
          return;
        }
        if (sr.z.size() != static_cast<size_t>(ocp->n_vars())) {
          Candidate c;
          c.guess = g;
          c.ipopt_status = sr.ipopt_status;
          cands.push_back(std::move(c));
          return;
        }
        Candidate c = evaluate(d, g, ocp->inputs(sr.z.data()));
        c.outcome = sr.outcome;
        c.ipopt_status = sr.ipopt_status;
        c.iterations = sr.iterations;
        c.duals = std::move(sr.duals);
        if (feasible(c)) best_cost = std::min(best_cost, c.cost);
        cands.push_back(std::move(c));
      };
      auto score = [&](const Candidate& c) { return c.cost + cfg.slack_penalty * (c.row_violation + c.state_violation); };
      std::vector<bool> done(guesses.size(), false);
      std::vector<std::pair<double, size_t>> ranked;
      std::vector<std::vector<Eigen::Vector2d>> probed_u(guesses.size());
      std::vector<double> probe_violation(guesses.size(), std::numeric_limits<double>::infinity());
      if (d.rows.empty() && !guesses.empty()) {
        ipopt_from(guesses[0].first, guesses[0].second);  // convex problem: one solve finds the optimum
        std::fill(done.begin(), done.end(), true);
      } else if (cfg.multistart == MultistartMode::probe_then_ipopt) {
        if (!guesses.empty() && guesses[0].first == InitialGuess::shifted) {
          ipopt_from(guesses[0].first, guesses[0].second);
          done[0] = true;
        }
        const internal::BasinProbe probe(d);
        ranked.clear();
        probed_u.assign(guesses.size(), {});
        for (size_t gi = 0; gi < guesses.size(); ++gi) {
          // No solve follows a stop or, once a solve is done, the deadline (over_budget), so the
          // probes could not be used. Before the first solve they pick its starting basin: they
          // run even past the deadline, which then stops that solve at its first iteration.
          if (deadline.hit || (cfg.deadline_in_solver && solved > 0 && elapsed_s() >= cfg.step_time_budget_s)) break;
          if (done[gi]) continue;
          int its = 0;
          probed_u[gi] = probe.run(guesses[gi].second, &its);
          ++probed;
          Candidate pc = evaluate(d, guesses[gi].first, probed_u[gi]);
          pc.source = DegradedSource::probe;
          probe_violation[gi] = std::max(pc.row_violation, pc.state_violation);
          // The penalty probe ends slightly inside binding ellipses: rank nearly feasible basins
          // by their cost alone (Ipopt removes the small violation), the others with the penalty.
          ranked.emplace_back(probe_violation[gi] <= kProbeNearFeasible ? pc.cost : score(pc), gi);
          if (pc.finite) probe_plans.push_back(std::move(pc));
        }
        std::sort(ranked.begin(), ranked.end());
        const double shifted_cost = best_cost;
        // The shifted solution's trajectory, to recognise probes that fell into its basin.
        std::vector<Eigen::Vector4d> shifted_xi;
        for (const auto& c : cands)
          if (feasible(c) && c.cost == shifted_cost) shifted_xi = c.xi;
        int polished = 0;
        for (size_t i = 0; i < ranked.size() && polished < cfg.probe_polish_count; ++i) {
          if (over_budget()) break;
          const size_t gi = ranked[i].second;
          if (std::isfinite(shifted_cost) && !(ranked[i].first < (1.0 - cfg.probe_improvement) * shifted_cost)) break;
          if (!shifted_xi.empty()) {
            const auto xi = internal::rollout(d.xi0, probed_u[gi], d.t);
            double dist = 0.0;
            for (size_t k = 0; k < xi.size(); ++k)
              dist = std::max(dist, std::hypot(xi[k](0) - shifted_xi[k](0), xi[k](2) - shifted_xi[k](2)));
            if (dist < kSameBasinDistance_m) continue;  // same basin as the shifted solution
          }
          ipopt_from(guesses[gi].first, probed_u[gi]);
          done[gi] = true;
          ++polished;
        }
      }
      if (cfg.multistart == MultistartMode::probe_then_ipopt) {
        // Safety net when nothing met the constraints yet: Ipopt from the other probed basins in
        // score order, but only from those the probe found (nearly) feasible; a step where no
        // basin is feasible (a TP cutting in) is left degraded instead of burning the budget.
        for (const auto& [sc, gi] : ranked) {
          if (std::isfinite(best_cost) || over_budget()) break;
          if (done[gi] || probe_violation[gi] > kProbeNearFeasible) continue;
          ipopt_from(guesses[gi].first, probed_u[gi]);
          done[gi] = true;
        }
        std::fill(done.begin(), done.end(), true);
      }
      // ipopt_every_guess.
      for (size_t gi = 0; gi < guesses.size(); ++gi) {
        if (done[gi]) continue;
        if (over_budget()) break;
        const auto& [g, u] = guesses[gi];
        if (std::isfinite(best_cost) && std::isfinite(cfg.guess_screening_factor)) {
          const Candidate crude = evaluate(d, g, u);
          if (!(score(crude) < cfg.guess_screening_factor * best_cost)) continue;
        }
        ipopt_from(g, u);
      }
    }

    const Candidate* best = nullptr;
    for (const auto& c : cands)
      if (feasible(c) && (best == nullptr || c.cost < best->cost)) best = &c;
    PlanResult r;
    if (best != nullptr) {
      if (!relaxed.empty())
        r = fill(*best, PlanStatus::degraded_soft, deadline.hit ? deadline_note() + "; " + relaxed : relaxed);
      else if (deadline.hit) {
        std::ostringstream os;
        os << deadline_note() << "; plan: ";
        if (best->interrupted)
          os << "iterate " << best->iterate << " of that solve (meets the constraints)";
        else
          os << "the finished solve from guess " << to_string(best->guess) << " (Ipopt " << best->ipopt_status << ")";
        r = fill(*best, PlanStatus::degraded_acceptable, os.str());
      } else if (best->outcome == internal::SolveOutcome::success)
        r = fill(*best, PlanStatus::optimal, "");
      else
        r = fill(*best, PlanStatus::degraded_acceptable, "Ipopt ended with " + best->ipopt_status);
    } else {
      // Degraded: no plan meets the constraints. Choose by collision outcome (docs/planner.md,
      // "Degraded steps"): every finite plan of this step plus the evasive manoeuvres.
      std::vector<Candidate> pool;
      for (const auto& c : cands)
        if (c.finite && !c.u.empty()) pool.push_back(c);
      if (pool.empty()) {
        std::string why = "no initial guess gave a finite solution";
        if (!cands.empty()) why += " (last Ipopt status " + cands.back().ipopt_status + ")";
        if (deadline.hit) why = deadline_note() + "; " + why;
        return finish(fallback(ego, ref, why), iterations_total, solved, probed, d);
      }
      for (auto& c : probe_plans) pool.push_back(std::move(c));
      // The swerve targets: the adjacent lane centre on each side or, without one, the lateral bound.
      std::vector<double> targets;
      {
        auto left = std::find_if(lanes.begin(), lanes.end(), [&](double y) { return y > current + 0.5; });
        auto right = std::find_if(lanes.rbegin(), lanes.rend(), [&](double y) { return y < current - 0.5; });
        targets.push_back(left != lanes.end() ? *left : cfg.y_max_m);
        targets.push_back(right != lanes.rend() ? *right : cfg.y_min_m);
      }
      {
        Candidate b = evaluate(d, InitialGuess::braking, brake_inputs(d.xi0, n));
        b.source = DegradedSource::emergency_brake;
        pool.push_back(std::move(b));
        for (double y : targets) {
          Candidate sw = evaluate(d, InitialGuess::braking, brake_swerve_inputs(d, y));
          sw.source = DegradedSource::brake_swerve;
          pool.push_back(std::move(sw));
        }
      }
      const size_t n_ipopt = static_cast<size_t>(
          std::count_if(cands.begin(), cands.end(), [](const Candidate& c) { return c.finite && !c.u.empty(); }));
      std::string why;
      const size_t bi = choose_degraded(d, tps, pool, n_ipopt, targets, &why);
      const Candidate& chosen = pool[bi];
      std::ostringstream os;
      if (deadline.hit) os << deadline_note() << "; ";
      if (chosen.worst_row >= 0 && chosen.row_violation > cfg.violation_tolerance) {
        const auto& row = d.rows[static_cast<size_t>(chosen.worst_row)];
        os << "collision constraint softened: violation " << chosen.row_violation << " (ellipse units) for TP id "
           << tps[static_cast<size_t>(row.tp_index)].id << " candidate " << row.candidate_index << " at step " << row.k;
      } else {
        os << "no plan met all constraints (state-bound violation " << chosen.state_violation << ", Ipopt "
           << chosen.ipopt_status << ")";
      }
      static constexpr const char* kSource[] = {"Ipopt soft optimum", "probed basin", "emergency braking",
                                                "braking with a swerve"};
      os << "; plan: " << kSource[static_cast<int>(chosen.source)];
      if (chosen.interrupted) os << " (unfinished: the deadline stopped the solve at iterate " << chosen.iterate << ")";
      os << why;
      if (!relaxed.empty()) os << "; " << relaxed;
      r = fill(chosen, PlanStatus::degraded_soft, os.str());
      return finish(std::move(r), iterations_total, solved, probed, d, &chosen, ocp.get());
    }
    return finish(std::move(r), iterations_total, solved, probed, d, best, ocp.get());
  }

  // The fail-safe continuations of a plan: its first step, then full braking (lateral damping),
  // then full braking with a swerve to each of `targets`; N inputs each.
  std::vector<std::vector<Eigen::Vector2d>> continuation_inputs(const OcpData& d, const Candidate& c,
                                                                const std::vector<double>& targets) const {
    const Eigen::Vector4d& x1 = c.xi[1];
    auto after_first = [&](std::vector<Eigen::Vector2d> rest) {
      rest.insert(rest.begin(), c.u.front());
      return rest;
    };
    std::vector<std::vector<Eigen::Vector2d>> out;
    out.push_back(after_first(brake_inputs(x1, d.n - 1)));
    for (double y : targets) out.push_back(after_first(brake_swerve_inputs(d, x1, 1, y)));
    return out;
  }

  // Which plan a degraded step takes (PlannerConfig::degraded_choice; docs/planner.md, "Degraded
  // steps"): an index into `pool` (the step's finite Ipopt plans first, n_ipopt of them, then the
  // probed basins, emergency braking and braking with a swerve to each of `targets`), and the
  // reason's tail in *why (what was checked and found).
  size_t choose_degraded(const OcpData& d, const std::vector<TrafficParticipant>& tps, const std::vector<Candidate>& pool,
                         size_t n_ipopt, const std::vector<double>& targets, std::string* why) const {
    auto soft = [&](const Candidate& c) { return c.cost + cfg.slack_penalty * (c.row_violation + c.state_violation); };
    // The soft optimum: lowest cost + rho * violation among the Ipopt plans.
    size_t bi = 0;
    for (size_t i = 1; i < n_ipopt; ++i)
      if (soft(pool[i]) < soft(pool[bi])) bi = i;
    std::ostringstream os;
    if (cfg.degraded_choice == DegradedChoice::fail_safe) {
      const internal::ContactCheck check{cfg.ev_length_m, cfg.ev_width_m, cfg.failsafe_margin_m, cfg.failsafe_sigma,
                                         d.n * d.t, cfg.contact_substeps};
      std::vector<size_t> index;
      std::vector<internal::FailSafeJudgement> judged;
      for (size_t i = 0; i < pool.size(); ++i) {
        const Candidate& c = pool[i];
        if (!c.finite) continue;
        internal::FailSafeJudgement j;
        j.soft_cost = soft(c);
        j.ellipse_violation = c.row_violation;
        j.slides = internal::slides_sideways(internal::LateralCoupling{}, c.xi, cfg.ay_max_mps2, d.t);
        j.own = internal::contact_outcome(check, d.t, c.u, c.xi, tps);
        if (j.own.contact)  // a contact-free plan is safe whatever follows its first step
          for (const auto& u : continuation_inputs(d, c, targets))
            j.continuations.push_back(internal::contact_outcome(check, d.t, u, internal::rollout(d.xi0, u, d.t), tps));
        index.push_back(i);
        judged.push_back(std::move(j));
      }
      BFTSMPC_CHECK(!judged.empty(), "degraded choice: no finite plan among " << pool.size());
      const internal::FailSafeChoice fc = internal::choose_fail_safe(judged, cfg.contact_speed_tie_mps, d.t / cfg.contact_substeps);
      auto continuation = [&](int j) {
        std::ostringstream c;
        if (j < 0) return std::string("its own trajectory");
        c << "its first step then full braking";
        if (j > 0) c << " with a swerve to y = " << targets[static_cast<size_t>(j - 1)] << " m";
        return c.str();
      };
      switch (fc.basis) {
        case internal::FailSafeBasis::own_trajectory:
        case internal::FailSafeBasis::continuation:
          os << ", fail-safe: " << continuation(fc.continuation) << " is contact-free over " << d.n * d.t << " s";
          break;
        case internal::FailSafeBasis::least_severe:
          os << ", no fail-safe plan, least severe contact (" << continuation(fc.continuation) << "): TP id "
             << fc.outcome.impact_tp_id << " candidate " << fc.outcome.impact_candidate_index << " at impact speed "
             << fc.outcome.impact_speed_mps << " m/s, " << fc.outcome.tps_in_contact << " TP(s) in contact, first at "
             << fc.outcome.earliest_contact_s << " s";
          break;
      }
      *why = os.str();
      return index[fc.index];
    }
    const internal::ContactCheck check{cfg.ev_length_m, cfg.ev_width_m, cfg.contact_margin_m, cfg.contact_sigma,
                                       cfg.contact_horizon_s, cfg.contact_substeps};
    auto outcome = [&](size_t i) {
      return pool[i].finite ? internal::contact_outcome(check, d.t, pool[i].u, pool[i].xi, tps) : ContactOutcome{};
    };
    ContactOutcome chosen = outcome(bi);
    // collision_outcome: the soft optimum stays unless it runs into a TP's predicted path within
    // the contact horizon.
    if (cfg.degraded_choice == DegradedChoice::collision_outcome && chosen.contact) {
      std::vector<ContactOutcome> oc(pool.size());
      for (size_t i = 0; i < pool.size(); ++i) oc[i] = outcome(i);
      const double tie = cfg.contact_speed_tie_mps;
      // Lexicographic with tolerances, filtered in passes (a pairwise "better" with a tolerance
      // is not transitive): contact-free plans; else those within tie of the lowest contact
      // speed, then within tie of the lowest sum; then the lowest soft cost.
      std::vector<size_t> keep;
      for (size_t i = 0; i < pool.size(); ++i)
        if (pool[i].finite && !oc[i].contact) keep.push_back(i);
      if (keep.empty()) {
        double lo = std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < pool.size(); ++i)
          if (pool[i].finite) lo = std::min(lo, oc[i].speed_mps);
        for (size_t i = 0; i < pool.size(); ++i)
          if (pool[i].finite && oc[i].speed_mps <= lo + tie) keep.push_back(i);
        double lo_sum = std::numeric_limits<double>::infinity();
        for (size_t i : keep) lo_sum = std::min(lo_sum, oc[i].speed_sum_mps);
        std::erase_if(keep, [&](size_t i) { return oc[i].speed_sum_mps > lo_sum + tie; });
      }
      BFTSMPC_CHECK(!keep.empty(), "degraded choice: no finite plan among " << pool.size());
      bi = keep.front();
      for (size_t i : keep)
        if (soft(pool[i]) < soft(pool[bi])) bi = i;
      chosen = oc[bi];
    }
    if (chosen.contact)
      os << (cfg.degraded_choice == DegradedChoice::collision_outcome ? ", contact unavoidable: TP id "
                                                                       : ", predicted contact: TP id ")
         << chosen.tp_id << " candidate " << chosen.candidate_index << " at " << chosen.first_contact_s
         << " s, relative speed up to " << chosen.speed_mps << " m/s";
    else
      os << ", no contact with the predicted paths";
    *why = os.str();
    return bi;
  }

  // Common tail of plan_impl: counters, and the multipliers of the winning solve for the next
  // step's warm start (none after a fallback or a plan that did not come from Ipopt).
  PlanResult finish(PlanResult r, int iterations_total, int solved, int probed, const OcpData& d,
                    const Candidate* best = nullptr, const internal::Ocp* ocp = nullptr) {
    r.iterations_total = iterations_total;
    r.deadline_hit = deadline.hit;
    r.guesses_solved = solved;
    r.guesses_probed = probed;
    warm = WarmStart{};
    if (r.status != PlanStatus::fallback_brake && best != nullptr && ocp != nullptr && !best->duals.lambda.empty()) {
      warm.var_keys = ocp->var_keys();
      warm.con_keys = ocp->con_keys();
      warm.z_l = best->duals.z_l;
      warm.z_u = best->duals.z_u;
      warm.lambda = best->duals.lambda;
    }
    r.constraint_rows = static_cast<int>(d.rows.size());
    return r;
  }
};

Result<Planner> Planner::create(const PlannerConfig& config, const Clock* clock) {
  if (Status s = validate(config); !s.ok()) return s.error();
  auto impl = std::make_unique<Impl>();
  impl->cfg = config;
  impl->clock = clock != nullptr ? clock : &impl->own_clock;
  {
    auto lock = internal::lock_process_solver();
    impl->solver = std::make_unique<internal::IpoptSolver>(config);
    // An explicit linear_solver that cannot run is a configuration error, not a planner that
    // brakes every step.
    if (!impl->solver->init_error().empty()) {
      std::string why = "planner: " + impl->solver->init_error();
      impl->solver.reset();
      return make_error(why);
    }
  }
  return Planner(std::move(impl));
}

Planner::Planner(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Planner::Planner(Planner&&) noexcept = default;
Planner& Planner::operator=(Planner&&) noexcept = default;
Planner::~Planner() {
  if (impl_ && impl_->solver) {
    auto lock = internal::lock_process_solver();
    impl_->solver.reset();
  }
}

PlanResult Planner::plan(const EgoState& ego, const std::vector<TrafficParticipant>& tps, const PlanReference& reference) {
  return impl_->plan(ego, tps, reference);
}

PlanResult Planner::plan(const EgoState& ego, const std::vector<TrafficParticipant>& tps) {
  return impl_->plan(ego, tps, default_reference(impl_->cfg));
}

void Planner::set_last_applied_input(const Eigen::Vector2d& u) {
  BFTSMPC_CHECK(u.allFinite(), "u=" << u.transpose());
  impl_->u_prev = u;
}

void Planner::reset() {
  impl_->last_inputs.clear();
  impl_->warm = WarmStart{};
  impl_->u_prev.setZero();
}

const PlannerConfig& Planner::config() const { return impl_->cfg; }

LinearSolver Planner::linear_solver() const { return impl_->solver->linear_solver(); }

Eigen::Vector2d emergency_brake_input(const PlannerConfig& cfg, const EgoState& ego) {
  const double vx = std::isfinite(ego.vx_mps) ? ego.vx_mps : 0.0;
  const double vy = std::isfinite(ego.vy_mps) ? ego.vy_mps : 0.0;
  double ax = std::clamp(std::max(cfg.ax_min_mps2, (cfg.vx_min_mps - vx) / cfg.sample_time_s), cfg.ax_min_mps2,
                         cfg.ax_max_mps2);
  if (vx <= cfg.vx_min_mps) ax = std::clamp(0.0, cfg.ax_min_mps2, cfg.ax_max_mps2);
  const double ay = std::clamp(-2.0 * vy, cfg.ay_min_mps2, cfg.ay_max_mps2);
  return {ax, ay};
}

}  // namespace bftsmpc::planner
