#pragma once
// Internal: the only place that sees Ipopt (its headers stay out of the public API, as Drake's
// ipopt_solver_internal.h). Ipopt 3.11 + MUMPS is not thread-safe: every call of solve() must hold
// the lock returned by lock_process_solver().

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bftsmpc/planner/config.hpp"
#include "ocp.hpp"

namespace bftsmpc::planner::internal {

enum class SolveOutcome { success, acceptable, limit, failed };

/// Bound multipliers and constraint multipliers of a point (for warm starts).
struct Duals {
  std::vector<double> z_l, z_u, lambda;
};

struct SolveResult {
  SolveOutcome outcome = SolveOutcome::failed;
  std::string ipopt_status;  ///< Ipopt's return status, for reasons
  int iterations = 0;
  std::vector<double> z;  ///< final point (empty if Ipopt gave none)
  Duals duals;
};

/// The process-wide lock serialising all Ipopt work (creation and solves).
std::unique_lock<std::mutex> lock_process_solver();

class IpoptSolver {
 public:
  /// Precondition: the caller holds lock_process_solver().
  explicit IpoptSolver(const PlannerConfig& config);
  ~IpoptSolver();
  IpoptSolver(const IpoptSolver&) = delete;
  IpoptSolver& operator=(const IpoptSolver&) = delete;

  /// Solves ocp from z0 (size ocp.n_vars()); with warm duals, Ipopt's warm-start initialisation
  /// is used. same_problem: ocp is the very problem of the previous call (only the starting point
  /// differs), so Ipopt's ReOptimizeTNLP can keep its symbolic factorisation. max_cpu_time_s: Ipopt's
  /// time limit for this solve (Ipopt's max_cpu_time; its clock is the steady wall clock here). warm_mu_init: the barrier parameter a warm
  /// start begins with (monotone strategy).
  /// Precondition: the caller holds lock_process_solver(). Never throws for solver failures
  /// (outcome failed, status in ipopt_status).
  SolveResult solve(const Ocp& ocp, const std::vector<double>& z0, const Duals* warm, bool same_problem,
                    double max_cpu_time_s, double warm_mu_init = 1e-5);

  /// The linear solver the application uses (automatic resolved, see PlannerConfig).
  LinearSolver linear_solver() const;
  /// Why the application cannot solve anything (empty: it can), e.g. an explicit eigen_ldlt
  /// whose libpardiso.so is not ours.
  const std::string& init_error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bftsmpc::planner::internal
