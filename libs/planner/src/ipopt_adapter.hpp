#pragma once
// Internal: the only place that sees Ipopt (its headers stay out of the public API, as Drake's
// ipopt_solver_internal.h). Ipopt 3.11 + MUMPS is not thread-safe: every call of solve() must hold
// the lock returned by lock_process_solver().

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/planner/config.hpp"
#include "ocp.hpp"

namespace bftsmpc::planner::internal {

/// deadline: the step deadline stopped the solve (intermediate_callback returned false, Ipopt's
/// User_Requested_Stop); the point is an unfinished iterate.
enum class SolveOutcome { success, acceptable, limit, deadline, failed };

/// Wall-time deadline of a solve, checked in Ipopt's intermediate_callback, which Ipopt calls
/// once per iteration (iteration 0 = the starting point). clock is not owned.
struct SolveDeadline {
  const Clock* clock = nullptr;
  int64_t deadline_ns = 0;  ///< stop at the first iteration with clock->now_ns() >= deadline_ns
};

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
  /// With a deadline: the primal iterates of the regular (non-restoration) iterations in order,
  /// each of size n_vars(), read in intermediate_callback; the last is the current iterate when
  /// the deadline stopped the solve. Empty without a deadline.
  std::vector<std::vector<double>> iterates;
  bool deadline_hit = false;
  int64_t deadline_seen_ns = 0;  ///< clock reading that stopped the solve (deadline_hit only)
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
  /// is used. Ipopt's algorithm objects are built once per kind of start (cold / warm) and
  /// re-solved (ReOptimizeTNLP) whatever ocp is; ocp must outlive the call only. same_problem:
  /// a later solve of the same control step, which continues with the algorithm of the previous
  /// call whatever its kind. max_cpu_time_s: Ipopt's
  /// time limit for this solve (Ipopt's max_cpu_time; its clock is the steady wall clock here). warm_mu_init: the barrier parameter a warm
  /// start begins with (monotone strategy).
  /// Precondition: the caller holds lock_process_solver(). Never throws for solver failures
  /// (outcome failed, status in ipopt_status).
  /// deadline (nullptr: none) stops the solve at the first iteration that reads the clock at or
  /// past deadline_ns (outcome deadline); the iterates seen are returned in SolveResult::iterates.
  SolveResult solve(const Ocp& ocp, const std::vector<double>& z0, const Duals* warm, bool same_problem,
                    double max_cpu_time_s, double warm_mu_init = 1e-5, const SolveDeadline* deadline = nullptr);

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
