#include "ipopt_adapter.hpp"

#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpOrigIpoptNLP.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <IpTNLPAdapter.hpp>
#include <dlfcn.h>
#include <time.h>

#include <cmath>

#include "bftsmpc/common/check.hpp"
#include "kkt_ldlt.h"

// Ipopt 3.11 times every sub-task (TimedTask::Start/End: ~100 calls per iteration) with
// Ipopt::CpuTime() and Ipopt::SysTime(), i.e. getrusage(RUSAGE_SELF) system calls: ~21 % of the
// planner's time on this VM (perf, bench_planner 2x2x8; a per-thread CPU clock is a system call
// too and saved little). libipopt calls both through its PLT, so these definitions in the
// executable take their place for Ipopt, and only for Ipopt (nothing else calls them):
//  - CpuTime(): the steady clock, read in user space (vDSO). Ipopt uses it for max_cpu_time and
//    its timing statistics, so PlannerConfig::max_cpu_time_s is a wall-time limit per solve
//    (the solve runs on one thread holding the process-wide solver lock; a real-time step has a
//    wall-clock deadline anyway). It no longer runs out early while other threads of the process
//    (DDS, logging) use CPU, which the process-wide CPU time did.
//  - SysTime(): 0 (only Ipopt's timing statistics use it; the planner never prints them).
namespace Ipopt {
Number CpuTime() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Number>(ts.tv_sec) + 1e-9 * static_cast<Number>(ts.tv_nsec);
}
Number SysTime() { return 0.0; }
}  // namespace Ipopt

namespace bftsmpc::planner::internal {

std::unique_lock<std::mutex> lock_process_solver() {
  static std::mutex mutex;
  return std::unique_lock<std::mutex>(mutex);
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Primal iterates recorded by intermediate_callback; the vectors keep their capacity from solve
// to solve (a solve only overwrites the first `count`), so recording allocates nothing per step.
struct IterateLog {
  std::vector<std::vector<double>> x;
  size_t count = 0;
};

class OcpTnlp final : public Ipopt::TNLP {
 public:
  explicit OcpTnlp(const Ocp& ocp) : ocp_(&ocp) {}
  // The problem the next solve sees. Ipopt re-reads everything from the TNLP at the start of every
  // (re-)solve (dimensions and sparsity in TNLPAdapter::GetSpaces, bounds, starting point), so the
  // problem may change between solves of one application, structure included.
  void set_ocp(const Ocp& ocp) { ocp_ = &ocp; }
  void set_start(const std::vector<double>* z0, const Duals* warm) {
    z0_ = z0;
    warm_ = warm;
  }
  void set_deadline(const SolveDeadline* deadline, IterateLog* log) {
    deadline_ = deadline;
    log_ = log;
    deadline_hit_ = false;
    deadline_seen_ns_ = 0;
    if (log_ != nullptr) log_->count = 0;
  }
  bool deadline_hit() const { return deadline_hit_; }
  int64_t deadline_seen_ns() const { return deadline_seen_ns_; }

  // The step deadline inside the solve: Ipopt calls this once per iteration as part of its
  // convergence check (the restoration phase's check calls it too, mode RestorationPhaseMode);
  // false ends the solve with User_Requested_Stop, and finalize_solution still receives the
  // current iterate. The iterate is read first, so the point the deadline stops at is among the
  // recorded ones.
  // Ipopt 3.11's callback has no x argument: the current x lives in ip_data in Ipopt's internal
  // space and TNLPAdapter::ResortX maps it back to ours. In the restoration phase ip_cq belongs to
  // the restoration problem (not an OrigIpoptNLP), whose x is not ours: nothing is recorded.
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index, Number, Number, Number, Number, Number, Number,
                             Number, Number, Index, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    if (deadline_ == nullptr) return true;
    if (log_ != nullptr && mode == Ipopt::RegularMode && ip_data != nullptr && ip_cq != nullptr) {
      auto* orig = dynamic_cast<Ipopt::OrigIpoptNLP*>(Ipopt::GetRawPtr(ip_cq->GetIpoptNLP()));
      auto* adapter = orig != nullptr ? dynamic_cast<Ipopt::TNLPAdapter*>(Ipopt::GetRawPtr(orig->nlp())) : nullptr;
      if (adapter != nullptr && Ipopt::IsValid(ip_data->curr())) {
        if (log_->x.size() <= log_->count) log_->x.emplace_back();
        std::vector<double>& x = log_->x[log_->count];
        x.resize(static_cast<size_t>(ocp_->n_vars()));
        adapter->ResortX(*ip_data->curr()->x(), x.data());
        ++log_->count;
      }
    }
    const int64_t now = deadline_->clock->now_ns();
    if (now < deadline_->deadline_ns) return true;
    deadline_hit_ = true;
    deadline_seen_ns_ = now;
    return false;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = ocp_->n_vars();
    m = ocp_->n_cons();
    nnz_jac_g = ocp_->nnz_jac();
    nnz_h_lag = ocp_->nnz_hess();
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    ocp_->bounds(x_l, x_u, g_l, g_u);
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l, Number* z_u, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_x) std::copy(z0_->begin(), z0_->begin() + n, x);
    if (init_z) {
      if (warm_ == nullptr) return false;
      std::copy(warm_->z_l.begin(), warm_->z_l.begin() + n, z_l);
      std::copy(warm_->z_u.begin(), warm_->z_u.begin() + n, z_u);
    }
    if (init_lambda) {
      if (warm_ == nullptr) return false;
      std::copy(warm_->lambda.begin(), warm_->lambda.begin() + m, lambda);
    }
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& obj) override {
    obj = ocp_->f(x);
    return std::isfinite(obj);
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* grad) override {
    ocp_->grad_f(x, grad);
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    ocp_->g(x, g);
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* i_row, Index* j_col, Number* values) override {
    if (values == nullptr)
      ocp_->jac_structure(i_row, j_col);
    else
      ocp_->jac_values(x, values);
    return true;
  }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool, Index, Index* i_row,
              Index* j_col, Number* values) override {
    if (values == nullptr)
      ocp_->hess_structure(i_row, j_col);
    else
      ocp_->hess_values(x, obj_factor, lambda, values);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_l, const Number* z_u, Index m,
                         const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    z_.clear();
    duals_ = Duals{};
    if (x != nullptr) z_.assign(x, x + n);
    if (z_l != nullptr && z_u != nullptr && lambda != nullptr) {
      duals_.z_l.assign(z_l, z_l + n);
      duals_.z_u.assign(z_u, z_u + n);
      duals_.lambda.assign(lambda, lambda + m);
    }
  }

  std::vector<double> z_;
  Duals duals_;
  const Ocp* ocp() const { return ocp_; }

 private:
  const Ocp* ocp_;
  const std::vector<double>* z0_ = nullptr;
  const Duals* warm_ = nullptr;
  const SolveDeadline* deadline_ = nullptr;
  IterateLog* log_ = nullptr;
  bool deadline_hit_ = false;
  int64_t deadline_seen_ns_ = 0;
};

const char* status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown";
}


// linear_solver eigen_ldlt: Ipopt 3.11 will dlopen("libpardiso.so") itself (AlgorithmBuilder calls
// LSL_loadPardisoLib(NULL, ...) for every new algorithm, ignoring anything loaded before). Our
// libpardiso.so is a link-time dependency of this library's consumers, and glibc answers a dlopen
// by soname with the already loaded object, so Ipopt gets exactly that object. The DT_NEEDED entry
// is kept by a strong reference to `pardiso` (with --as-needed, an unreferenced or only weakly
// referenced library is dropped, and Ipopt's dlopen would then not find it: libipopt has no
// RUNPATH). `pardiso` is defined by every PARDISO library, so a foreign libpardiso.so that comes
// first (LD_LIBRARY_PATH is searched before RUNPATH) still starts the process; the check then
// finds no bftsmpc_kkt_ldlt_abi in it. Empty string = ours is what Ipopt will load.
std::string check_own_pardiso_loaded() {
  void* handle = dlopen("libpardiso.so", RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return "libpardiso.so (bftsmpc_kkt_ldlt) is not loaded in this process";
  void* entry = dlsym(handle, "pardiso");
  void* abi_sym = dlsym(handle, "bftsmpc_kkt_ldlt_abi");
  dlclose(handle);  // NOLOAD handle: only drops the reference count taken above
  if (entry != reinterpret_cast<void*>(&pardiso))
    return "the libpardiso.so Ipopt would load is not the one this program was linked with";
  if (abi_sym == nullptr) return "the loaded libpardiso.so is not bftsmpc_kkt_ldlt (no bftsmpc_kkt_ldlt_abi symbol)";
  const int abi = reinterpret_cast<int (*)()>(abi_sym)();
  if (abi != 2) return "bftsmpc_kkt_ldlt ABI version " + std::to_string(abi) + ", this planner expects 2";
  return {};
}

// bftsmpc_kkt_ldlt_set_dual_rows of the libpardiso.so Ipopt will load, looked up with dlsym
// (not linked: a foreign libpardiso.so first on LD_LIBRARY_PATH lacks it, and the process must
// still start and fall back to MUMPS). nullptr if that library is not ours.
using SetDualRows = int (*)(int);
SetDualRows own_set_dual_rows() {
  void* handle = dlopen("libpardiso.so", RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return nullptr;
  void* sym = dlsym(handle, "bftsmpc_kkt_ldlt_set_dual_rows");
  dlclose(handle);  // NOLOAD handle: only drops the reference count taken above
  return reinterpret_cast<SetDualRows>(sym);
}

// Sets the KKT solver's layout hint for the calling thread for one solve (kkt_ldlt.h).
class DualRowsHint {
 public:
  DualRowsHint(SetDualRows set, int dual_rows) : set_(set), previous_(set != nullptr ? set(dual_rows) : 0) {}
  ~DualRowsHint() {
    if (set_ != nullptr) set_(previous_);
  }
  DualRowsHint(const DualRowsHint&) = delete;
  DualRowsHint& operator=(const DualRowsHint&) = delete;

 private:
  SetDualRows set_;
  int previous_;
};

}  // namespace

// One Ipopt application with its algorithm and problem adapter. Ipopt's AlgorithmBuilder picks
// some of the algorithm's classes from the options when OptimizeTNLP builds it (the barrier update
// from mu_strategy, the starting-point initialiser from warm_start_init_point); ReOptimizeTNLP
// re-initialises the same objects from the current options. An application therefore serves one
// kind of solve (cold or warm) for the solver's lifetime, and the planner's solves are re-solves
// (ReOptimizeTNLP) of the application of their kind once it has been built.
struct IpoptRun {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<OcpTnlp> tnlp;  // null until the first OptimizeTNLP, and after a broken solve
  bool initialized = false;
};

struct IpoptSolver::Impl {
  IpoptRun runs[2];          // [0]: cold starts, [1]: warm starts
  IpoptRun* last = nullptr;  // the run of the previous solve
  double step_origin = 0.0;  // Ipopt::CpuTime() at the step's first solve
  bool initialized = false;
  std::string init_error;  // why initialized is false
  LinearSolver solver = LinearSolver::mumps;  // what the application actually uses
  SetDualRows set_dual_rows = nullptr;        // eigen_ldlt: the KKT solver's layout hint
  double mu_init = 0.1;
  IterateLog iterate_log;
};

namespace {

// The options every solve shares; true when the application initialised.
bool initialize_application(Ipopt::IpoptApplication& app, const PlannerConfig& config, LinearSolver solver) {
  auto opt = app.Options();
  opt->SetIntegerValue("print_level", 0);
  opt->SetStringValue("sb", "yes");
  // Ipopt's name for "the PARDISO entry points in libpardiso.so", which here is kkt/kkt_ldlt.cpp.
  opt->SetStringValue("linear_solver", solver == LinearSolver::eigen_ldlt ? "pardiso" : "mumps");
  opt->SetIntegerValue("max_iter", config.max_iterations);
  opt->SetNumericValue("max_cpu_time", config.max_cpu_time_s);
  opt->SetNumericValue("warm_start_bound_push", 1e-6);
  opt->SetNumericValue("warm_start_mult_bound_push", 1e-6);
  opt->SetNumericValue("warm_start_slack_bound_push", 1e-6);
  opt->SetIntegerValue("mumps_mem_percent", 5);
  opt->SetNumericValue("tol", config.tolerance);
  opt->SetNumericValue("acceptable_tol", std::max(1e-4, 100.0 * config.tolerance));
  opt->SetIntegerValue("acceptable_iter", 5);
  opt->SetStringValue("mu_strategy", "adaptive");
  opt->SetStringValue("hessian_approximation", "exact");
  // Iterative refinement only when the residual asks for it (Ipopt still refines above
  // residual_ratio_max): one back-solve less per iteration, -13% p99 on 2 x 2, N = 8, with the
  // same closed-loop results on 80 scenario runs (docs/BENCHMARKS.md, "Planner benchmark").
  opt->SetIntegerValue("min_refinement_steps", 0);
  // eigen_ldlt: Ipopt takes the KKT solver's step without computing the residual of the full
  // primal-dual system after every solve (which it would use to decide on refinement). The
  // quasi-definite mode already refines against the unregularised matrix (kkt_ldlt.cpp). Measured
  // on all ten bench_planner cases: the same plans and iterations where the closed loop is not
  // chaotic, CPU medians -5..-20 %; MUMPS keeps the check (docs/planner.md, "Step time: where the tail goes").
  if (solver == LinearSolver::eigen_ldlt) opt->SetStringValue("fast_step_computation", "yes");
  // An empty file name: Ipopt 3.11's Initialize() would read "ipopt.opt" from the working
  // directory, so a stray file there would silently change the planner (IpoptApplication skips
  // the file for ""; test IpoptOptionsFileIsIgnored).
  return app.Initialize("") == Ipopt::Solve_Succeeded;
}

}  // namespace

IpoptSolver::IpoptSolver(const PlannerConfig& config) : impl_(std::make_unique<Impl>()) {
  LinearSolver solver = effective_linear_solver(config);
  if (solver == LinearSolver::eigen_ldlt) {
    const std::string why = check_own_pardiso_loaded();
    if (!why.empty() && config.linear_solver == LinearSolver::automatic) {
      solver = LinearSolver::mumps;  // automatic: the always-present solver instead
    } else if (!why.empty()) {
      impl_->init_error = "linear_solver eigen_ldlt unavailable: " + why;
      return;
    }
  }
  impl_->solver = solver;
  if (solver == LinearSolver::eigen_ldlt)
    impl_->set_dual_rows = own_set_dual_rows();  // ours is loaded (checked above): never nullptr
  impl_->initialized = true;
  for (IpoptRun& run : impl_->runs) {
    run.app = IpoptApplicationFactory();
    run.initialized = initialize_application(*run.app, config, solver);
    impl_->initialized = impl_->initialized && run.initialized;
  }
  if (!impl_->initialized) impl_->init_error = "Ipopt Initialize failed";
}

IpoptSolver::~IpoptSolver() = default;

LinearSolver IpoptSolver::linear_solver() const { return impl_->solver; }

const std::string& IpoptSolver::init_error() const { return impl_->init_error; }

SolveResult IpoptSolver::solve(const Ocp& ocp, const std::vector<double>& z0, const Duals* warm, bool same_problem,
                               double max_cpu_time_s, double warm_mu_init, const SolveDeadline* deadline) {
  SolveResult out;
  if (!impl_->initialized) {
    out.ipopt_status = impl_->init_error;
    return out;
  }
  BFTSMPC_CHECK(static_cast<int>(z0.size()) == ocp.n_vars(), "z0=" << z0.size() << " n=" << ocp.n_vars());
  if (warm != nullptr) {
    BFTSMPC_CHECK(static_cast<int>(warm->z_l.size()) == ocp.n_vars() && static_cast<int>(warm->z_u.size()) == ocp.n_vars() &&
                      static_cast<int>(warm->lambda.size()) == ocp.n_cons(),
                  "warm duals sizes " << warm->z_l.size() << "/" << warm->z_u.size() << "/" << warm->lambda.size());
  }
  // same_problem: the later solves of a step continue with the application of its first solve
  // (as they always have: the step's first solve decides the algorithm's kind); a new problem
  // takes the application of its kind.
  const bool continue_last = same_problem && impl_->last != nullptr && Ipopt::IsValid(impl_->last->tnlp);
  IpoptRun& run = continue_last ? *impl_->last : impl_->runs[warm != nullptr ? 1 : 0];
  impl_->last = &run;
  auto opt = run.app->Options();
  opt->SetStringValue("jac_c_constant", ocp.has_equalities() && ocp.linear_equalities() ? "yes" : "no");
  opt->SetStringValue("warm_start_init_point", warm != nullptr ? "yes" : "no");
  // Ipopt measures max_cpu_time from IpoptData::cpu_time_start(), which an application sets once,
  // at its first solve (IpoptData::Initialize keeps it on a re-solve). Shift the limit so that it
  // counts from the step's first solve, as it did when every step built its own algorithm (the
  // later solves of a step keep sharing that origin, as before).
  const double now = Ipopt::CpuTime();
  if (!continue_last) impl_->step_origin = now;
  const bool reoptimize = Ipopt::IsValid(run.tnlp);
  const Ipopt::SmartPtr<Ipopt::IpoptData> data = run.app->IpoptDataObject();
  const double shift = reoptimize && Ipopt::IsValid(data) ? impl_->step_origin - data->cpu_time_start() : 0.0;
  opt->SetNumericValue("max_cpu_time", max_cpu_time_s + shift);
  // A warm start sits next to the solution: start the barrier small and keep it monotone (the
  // adaptive oracle would restart at mu ~ 1 and lose the warm start).
  opt->SetStringValue("mu_strategy", warm != nullptr ? "monotone" : "adaptive");
  opt->SetNumericValue("mu_init", warm != nullptr ? warm_mu_init : impl_->mu_init);
  // After the application's first OptimizeTNLP every solve is a ReOptimizeTNLP of the same TNLP,
  // pointed at this call's problem. OptimizeTNLP builds the whole algorithm anew (AlgorithmBuilder:
  // dozens of objects, option look-ups, the linear solver's library loader) and tears the previous
  // one down; ReOptimizeTNLP re-initialises the same objects from the options and re-reads the
  // problem (dimensions, sparsity, bounds, starting point), so the structure may change from call
  // to call. A solve that ended in an exception or an internal error drops the application's
  // TNLP, and its next solve builds the algorithm again.
  if (reoptimize)
    run.tnlp->set_ocp(ocp);
  else
    run.tnlp = new OcpTnlp(ocp);
  run.tnlp->set_start(&z0, warm);
  BFTSMPC_CHECK(deadline == nullptr || deadline->clock != nullptr, "deadline without a clock");
  run.tnlp->set_deadline(deadline, deadline != nullptr ? &impl_->iterate_log : nullptr);
  // eigen_ldlt with equality rows (multiple shooting's dynamics, zero diagonal): the KKT solver
  // learns which rows of Ipopt's augmented system are dual (the last n_cons(), kkt_ldlt.h) and
  // factorises it as a regularised quasi-definite matrix. Single shooting keeps the plain
  // unpivoted factorisation (measured: the refinement's extra back-solve costs 5 % there and
  // changes nothing; docs/planner.md, "Linear solver").
  const bool quasi_definite = impl_->solver == LinearSolver::eigen_ldlt && ocp.has_equalities();
  const DualRowsHint hint(impl_->set_dual_rows, quasi_definite ? ocp.n_cons() : 0);
  Ipopt::ApplicationReturnStatus st;
  try {
    Ipopt::SmartPtr<Ipopt::TNLP> base(Ipopt::GetRawPtr(run.tnlp));
    st = reoptimize ? run.app->ReOptimizeTNLP(base) : run.app->OptimizeTNLP(base);
  } catch (...) {
    run.tnlp = nullptr;
    out.ipopt_status = "exception from Ipopt";
    return out;
  }
  OcpTnlp* tnlp = Ipopt::GetRawPtr(run.tnlp);
  out.ipopt_status = status_name(st);
  const bool algorithm_broken = st == Ipopt::Unrecoverable_Exception || st == Ipopt::NonIpopt_Exception_Thrown ||
                                st == Ipopt::Internal_Error || st == Ipopt::Insufficient_Memory ||
                                st == Ipopt::Invalid_Option;
  if (Ipopt::IsValid(run.app->Statistics())) out.iterations = run.app->Statistics()->IterationCount();
  out.z = std::move(tnlp->z_);
  out.duals = std::move(tnlp->duals_);
  tnlp->set_start(nullptr, nullptr);
  out.deadline_hit = tnlp->deadline_hit();
  out.deadline_seen_ns = tnlp->deadline_seen_ns();
  if (out.deadline_hit) {
    // Only a stopped solve hands its iterates over (the planner picks among them); otherwise the
    // log keeps its buffers for the next solve.
    IterateLog& log = impl_->iterate_log;
    out.iterates.assign(std::make_move_iterator(log.x.begin()), std::make_move_iterator(log.x.begin() + static_cast<long>(log.count)));
    log.x.erase(log.x.begin(), log.x.begin() + static_cast<long>(log.count));
    log.count = 0;
  }
  tnlp->set_deadline(nullptr, nullptr);
  if (algorithm_broken) run.tnlp = nullptr;  // tnlp is not used below
  switch (st) {
    case Ipopt::Solve_Succeeded: out.outcome = SolveOutcome::success; break;
    case Ipopt::Solved_To_Acceptable_Level:
    case Ipopt::Feasible_Point_Found: out.outcome = SolveOutcome::acceptable; break;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
    case Ipopt::Search_Direction_Becomes_Too_Small: out.outcome = SolveOutcome::limit; break;
    default: out.outcome = SolveOutcome::failed; break;
  }
  // Whatever Ipopt made of the stop (User_Requested_Stop, or a restoration phase reporting its
  // own failure), the point is the iterate the deadline stopped at; the planner judges it by its
  // rollout like any other point.
  if (out.deadline_hit) out.outcome = SolveOutcome::deadline;
  return out;
}

}  // namespace bftsmpc::planner::internal
