#include "bftsmpc/planner/config.hpp"

#include <algorithm>
#include <sstream>

namespace bftsmpc::planner {

const char* to_string(TpType type) {
  switch (type) {
    case TpType::vehicle: return "vehicle";
    case TpType::cyclist: return "cyclist";
    case TpType::pedestrian: return "pedestrian";
  }
  return "unknown";
}

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::optimal: return "optimal";
    case PlanStatus::degraded_acceptable: return "degraded_acceptable";
    case PlanStatus::degraded_soft: return "degraded_soft";
    case PlanStatus::fallback_brake: return "fallback_brake";
  }
  return "unknown";
}

const char* to_string(InitialGuess guess) {
  switch (guess) {
    case InitialGuess::shifted: return "shifted";
    case InitialGuess::lane_keeping: return "lane_keeping";
    case InitialGuess::braking: return "braking";
    case InitialGuess::swing_left: return "swing_left";
    case InitialGuess::swing_right: return "swing_right";
  }
  return "unknown";
}

const char* to_string(SizeLaw law) {
  switch (law) {
    case SizeLaw::confidence_region: return "confidence_region";
    case SizeLaw::linearized_gaussian: return "linearized_gaussian";
  }
  return "unknown";
}

const char* to_string(Formulation formulation) {
  switch (formulation) {
    case Formulation::single_shooting: return "single_shooting";
    case Formulation::multiple_shooting: return "multiple_shooting";
    case Formulation::automatic: return "automatic";
  }
  return "unknown";
}

const char* to_string(DegradedChoice choice) {
  switch (choice) {
    case DegradedChoice::soft_optimum: return "soft_optimum";
    case DegradedChoice::collision_outcome: return "collision_outcome";
    case DegradedChoice::fail_safe: return "fail_safe";
  }
  return "unknown";
}

const char* to_string(MultistartMode mode) {
  switch (mode) {
    case MultistartMode::ipopt_every_guess: return "ipopt_every_guess";
    case MultistartMode::probe_then_ipopt: return "probe_then_ipopt";
  }
  return "unknown";
}

const char* to_string(LinearSolver solver) {
  switch (solver) {
    case LinearSolver::mumps: return "mumps";
    case LinearSolver::eigen_ldlt: return "eigen_ldlt";
    case LinearSolver::automatic: return "automatic";
  }
  return "unknown";
}

Result<LinearSolver> parse_linear_solver(const std::string& name) {
  for (LinearSolver s : kLinearSolvers)
    if (name == to_string(s)) return s;
  return make_error("planner config: linear_solver='" + name + "' must be mumps, eigen_ldlt or automatic");
}

namespace {

class Problems {
 public:
  template <typename T>
  void add(const std::string& key, const T& value, const std::string& requirement) {
    if (!os_.str().empty()) os_ << "; ";
    os_ << key << "=" << value << " " << requirement;
  }
  std::string str() const { return os_.str(); }

 private:
  std::ostringstream os_;
};

bool finite(double v) { return std::isfinite(v); }

}  // namespace

Status validate(const PlannerConfig& c) {
  Problems p;
  if (!(finite(c.sample_time_s) && c.sample_time_s > 0.0)) p.add("sample_time_s", c.sample_time_s, "must be > 0");
  if (c.horizon_steps < 1 || c.horizon_steps > 100) p.add("horizon_steps", c.horizon_steps, "must be in [1, 100]");
  for (int i = 0; i < 4; ++i) {
    if (!(finite(c.q_diag[i]) && c.q_diag[i] >= 0.0))
      p.add("q_diag[" + std::to_string(i) + "]", c.q_diag[i], "must be finite and >= 0");
    if (!(finite(c.p_diag[i]) && c.p_diag[i] >= 0.0))
      p.add("p_diag[" + std::to_string(i) + "]", c.p_diag[i], "must be finite and >= 0");
  }
  for (int i = 0; i < 2; ++i) {
    if (!(finite(c.r_diag[i]) && c.r_diag[i] > 0.0))
      p.add("r_diag[" + std::to_string(i) + "]", c.r_diag[i], "must be finite and > 0");
    if (!(finite(c.s_diag[i]) && c.s_diag[i] >= 0.0))
      p.add("s_diag[" + std::to_string(i) + "]", c.s_diag[i], "must be finite and >= 0");
  }
  if (!finite(c.v_ref_mps)) p.add("v_ref_mps", c.v_ref_mps, "must be finite");
  if (!finite(c.lane_centre_y_m)) p.add("lane_centre_y_m", c.lane_centre_y_m, "must be finite");
  for (size_t i = 0; i < c.lane_centres_m.size(); ++i)
    if (!finite(c.lane_centres_m[i])) p.add("lane_centres_m[" + std::to_string(i) + "]", c.lane_centres_m[i], "must be finite");
  auto check_interval = [&](const char* lo_key, double lo, const char* hi_key, double hi) {
    if (!finite(lo)) p.add(lo_key, lo, "must be finite");
    if (!finite(hi)) p.add(hi_key, hi, "must be finite");
    if (finite(lo) && finite(hi) && !(lo < hi)) p.add(lo_key, lo, std::string("must be < ") + hi_key + "=" + std::to_string(hi));
  };
  check_interval("y_min_m", c.y_min_m, "y_max_m", c.y_max_m);
  check_interval("vx_min_mps", c.vx_min_mps, "vx_max_mps", c.vx_max_mps);
  check_interval("vy_min_mps", c.vy_min_mps, "vy_max_mps", c.vy_max_mps);
  check_interval("ax_min_mps2", c.ax_min_mps2, "ax_max_mps2", c.ax_max_mps2);
  check_interval("ay_min_mps2", c.ay_min_mps2, "ay_max_mps2", c.ay_max_mps2);
  if (finite(c.ax_min_mps2) && c.ax_min_mps2 > 0.0) p.add("ax_min_mps2", c.ax_min_mps2, "must be <= 0 (braking must be possible)");
  if (finite(c.ax_max_mps2) && c.ax_max_mps2 < 0.0) p.add("ax_max_mps2", c.ax_max_mps2, "must be >= 0");
  if (finite(c.ay_min_mps2) && c.ay_min_mps2 > 0.0) p.add("ay_min_mps2", c.ay_min_mps2, "must be <= 0");
  if (finite(c.ay_max_mps2) && c.ay_max_mps2 < 0.0) p.add("ay_max_mps2", c.ay_max_mps2, "must be >= 0");
  if (finite(c.vy_min_mps) && c.vy_min_mps > 0.0) p.add("vy_min_mps", c.vy_min_mps, "must be <= 0");
  if (finite(c.vy_max_mps) && c.vy_max_mps < 0.0) p.add("vy_max_mps", c.vy_max_mps, "must be >= 0");
  if (!(finite(c.ev_length_m) && c.ev_length_m > 0.0)) p.add("ev_length_m", c.ev_length_m, "must be > 0");
  if (!(finite(c.ev_width_m) && c.ev_width_m > 0.0)) p.add("ev_width_m", c.ev_width_m, "must be > 0");
  if (!(finite(c.footprint_enclosing_factor) && c.footprint_enclosing_factor >= 1.0))
    p.add("footprint_enclosing_factor", c.footprint_enclosing_factor, "must be >= 1");
  if (!(c.beta_cap > 0.0 && c.beta_cap < 1.0)) p.add("beta_cap", c.beta_cap, "must be in (0, 1)");
  if (!(c.beta_min_linearized > 0.0 && c.beta_min_linearized < 0.5))
    p.add("beta_min_linearized", c.beta_min_linearized, "must be in (0, 0.5)");
  if (!(finite(c.slack_penalty) && c.slack_penalty > 0.0)) p.add("slack_penalty", c.slack_penalty, "must be > 0");
  if (!(finite(c.violation_tolerance) && c.violation_tolerance > 0.0))
    p.add("violation_tolerance", c.violation_tolerance, "must be > 0");
  if (!(finite(c.contact_margin_m) && c.contact_margin_m >= 0.0))
    p.add("contact_margin_m", c.contact_margin_m, "must be >= 0");
  if (!(finite(c.contact_sigma) && c.contact_sigma >= 0.0)) p.add("contact_sigma", c.contact_sigma, "must be >= 0");
  if (!(finite(c.contact_horizon_s) && c.contact_horizon_s > 0.0 && c.contact_horizon_s <= 60.0))
    p.add("contact_horizon_s", c.contact_horizon_s, "must be in (0, 60]");
  if (std::find(kDegradedChoices.begin(), kDegradedChoices.end(), c.degraded_choice) == kDegradedChoices.end())
    p.add("degraded_choice", static_cast<int>(c.degraded_choice), "is not a DegradedChoice");
  if (!(finite(c.failsafe_margin_m) && c.failsafe_margin_m >= 0.0))
    p.add("failsafe_margin_m", c.failsafe_margin_m, "must be >= 0");
  if (!(finite(c.failsafe_sigma) && c.failsafe_sigma >= 0.0)) p.add("failsafe_sigma", c.failsafe_sigma, "must be >= 0");
  if (c.contact_substeps < 1 || c.contact_substeps > 100)
    p.add("contact_substeps", c.contact_substeps, "must be in [1, 100]");
  if (!(finite(c.contact_speed_tie_mps) && c.contact_speed_tie_mps >= 0.0))
    p.add("contact_speed_tie_mps", c.contact_speed_tie_mps, "must be >= 0");
  if (c.initial_guesses.empty()) p.add("initial_guesses", "[]", "must name at least one guess");
  for (size_t i = 0; i < c.initial_guesses.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (c.initial_guesses[i] == c.initial_guesses[j])
        p.add("initial_guesses[" + std::to_string(i) + "]", to_string(c.initial_guesses[i]), "is a duplicate");
  if (!(finite(c.braking_guess_ax_mps2) && c.braking_guess_ax_mps2 < 0.0 && c.braking_guess_ax_mps2 >= c.ax_min_mps2))
    p.add("braking_guess_ax_mps2", c.braking_guess_ax_mps2, "must be < 0 and >= ax_min_mps2");
  if (!(c.guess_screening_factor > 0.0)) p.add("guess_screening_factor", c.guess_screening_factor, "must be > 0");
  if (c.probe_polish_count < 1) p.add("probe_polish_count", c.probe_polish_count, "must be >= 1");
  if (!(c.probe_improvement >= 0.0 && c.probe_improvement < 1.0))
    p.add("probe_improvement", c.probe_improvement, "must be in [0, 1)");
  if (c.linear_solver != LinearSolver::mumps && c.linear_solver != LinearSolver::eigen_ldlt &&
      c.linear_solver != LinearSolver::automatic)
    p.add("linear_solver", static_cast<int>(c.linear_solver), "must be mumps, eigen_ldlt or automatic");
  if (!(c.probe_polish_mu_init > 0.0 && c.probe_polish_mu_init <= 1.0))
    p.add("probe_polish_mu_init", c.probe_polish_mu_init, "must be in (0, 1]");
  if (c.max_iterations < 1) p.add("max_iterations", c.max_iterations, "must be >= 1");
  if (!(finite(c.max_cpu_time_s) && c.max_cpu_time_s > 0.0)) p.add("max_cpu_time_s", c.max_cpu_time_s, "must be > 0");
  if (!(finite(c.step_time_budget_s) && c.step_time_budget_s > 0.0))
    p.add("step_time_budget_s", c.step_time_budget_s, "must be > 0");
  if (!(finite(c.tolerance) && c.tolerance > 0.0)) p.add("tolerance", c.tolerance, "must be > 0");
  if (p.str().empty()) return Ok{};
  return make_error("planner config: " + p.str());
}

Formulation effective_formulation(const PlannerConfig& config) {
  if (config.formulation != Formulation::automatic) return config.formulation;
  return config.horizon_steps <= 12 ? Formulation::single_shooting : Formulation::multiple_shooting;
}

LinearSolver effective_linear_solver(const PlannerConfig& config) {
  if (config.linear_solver != LinearSolver::automatic) return config.linear_solver;
  return LinearSolver::eigen_ldlt;  // both formulations (multiple shooting: quasi-definite mode)
}

PlanReference default_reference(const PlannerConfig& config) {
  return PlanReference{config.v_ref_mps, config.lane_centre_y_m, config.lane_centres_m};
}

}  // namespace bftsmpc::planner
