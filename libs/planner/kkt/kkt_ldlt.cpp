// Eigen sparse LDL^T behind the PARDISO 4.x entry points that Ipopt 3.11 loads (see kkt_ldlt.h).
//
// What Ipopt 3.11's PardisoSolverInterface does with them (Ipopt 3.11 source, checked against the
// Debian binary's strings and its call of LSL_loadPardisoLib(NULL, ...)):
//  - pardisoinit(pt, mtype = -2, solver = 0, iparm, dparm, &error) once per linear solver object;
//    it then overwrites iparm[0..33] with its own choices (ordering, matching, scaling, ...).
//  - pardiso(phase 11) for the symbolic analysis: CSR of the UPPER triangle, 1-based (ia[0] = 1),
//    values present but their numbers irrelevant; error -7 -> "singular", other != 0 -> fatal.
//  - pardiso(phase 22) every factorisation: error -4 or -7 -> SYMSOLVER_SINGULAR (Ipopt then
//    regularises); iparm[22] = number of negative eigenvalues is compared with the number Ipopt
//    needs (as max(iparm[22], required)), iparm[13] != 0 (perturbed pivots) makes it redo phase 11.
//  - pardiso(phase 33) with nrhs right-hand sides in b (column-major, stride n); iparm[5] = 1 asks
//    for the solution in b. iparm[6] (refinement steps done) is read back.
//  - pardiso(phase -1) releases everything (destructor / re-initialisation).
// The other phases PARDISO defines (12, 13, 23, 0) are implemented as their combinations; the
// solve-only variants (331-333) and other matrix types are rejected with error -1. Ipopt's
// ordering/matching/scaling/refinement settings in iparm are not used: the ordering is AMD, no
// scaling, no pivoting, no internal refinement (Ipopt refines on the full system itself).
//
// Regularised quasi-definite mode (bftsmpc_kkt_ldlt_set_dual_rows(m) before the analysis, m > 0:
// the last m rows are Ipopt's constraint rows y_c, y_d, the others x and s): the factor is that of
// A + R, R = diag(+rho_p on the primal rows, -rho_d on the dual rows). The multiple-shooting KKT
// matrix has zero diagonals (dynamics rows; the x position has Q = 0), which an unpivoted
// factorisation may meet as exact zero pivots; with R a dual pivot is <= -rho_d before any
// elimination, a primal one >= +rho_p when the (reduced) Hessian is positive definite, so the
// factorisation exists in any order (Vanderbei's quasi-definite matrices) and AMD's ordering is
// kept. Its inertia is the one Ipopt tests: the dual block contributes m negative pivots, the
// primal Schur complement H + rho_p I + J^T J / rho_d is positive definite iff H is on the
// null space of J (up to O(rho)). The solution is refined against A itself (not A + R):
// x += (A + R)^{-1} (b - A x) until the residual stops falling, so the regularisation does not
// reach Ipopt's step (the contraction factor is |(A + R)^{-1} R| << 1 for rho = 1e-8).
//
// Numerics: P A P^T = L D L^T with unit lower L and diagonal D (Eigen::SimplicialLDLT). Without
// pivoting the factorisation exists iff no pivot is zero; when it exists, D has the inertia of A
// (Sylvester). A pivot that is zero relative to the magnitude of its row of A is reported as
// error -4 (Ipopt: singular, it adds the constraint regularisation delta_c and retries); a wrong
// number of negative pivots makes Ipopt increase the Hessian regularisation delta_w. Both are
// Ipopt's own inertia correction, so an unpivoted factorisation is enough for Ipopt's KKT
// systems once they are regularised; docs/planner.md has the measurement.
//
// State: one heap object per PARDISO handle, stored in pt[0]; the only other state is per
// thread: the layout hint (bftsmpc_kkt_ldlt_set_dual_rows) and the state of the handle released
// last (t_spare), so independent handles may be used from different threads. No C++ exception
// leaves an entry point.

#include "kkt_ldlt.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#define BFTSMPC_KKT_EXPORT __attribute__((visibility("default")))

namespace {

constexpr int kAbiVersion = 2;  // 2: bftsmpc_kkt_ldlt_set_dual_rows
constexpr int kHandleSize = 64;  // PARDISO's pt: 64 pointers
constexpr int kIparmSize = 64;
constexpr int kDparmSize = 64;

// PARDISO 4.x error codes (manual, "error").
constexpr int kOk = 0;
constexpr int kInconsistentInput = -1;
constexpr int kNotEnoughMemory = -2;
constexpr int kZeroPivot = -4;
constexpr int kInternalError = -5;

// A pivot |d_k| <= this * max |A(k, :)| counts as zero: a handful of roundings of the row's
// largest entry. Relative to the row, not to max |A|: Ipopt's KKT rows span 1e-10..1e10 (bound
// multiplier / slack ratios), a global threshold would flag healthy small rows as singular.
constexpr double kZeroPivotRelative = 64.0 * std::numeric_limits<double>::epsilon();

// Quasi-definite mode: the static regularisation of the primal and dual diagonals (Clarabel's
// static regularisation constant is the same 1e-8) and the iterative refinement against the
// unregularised matrix: at most kMaxRefinement corrections, stopping when the residual
// |b - A x|_inf is <= kRefinementTol * (|b|_inf + |A|_max |x|_inf) or falls by less than half.
constexpr double kRegPrimal = 1e-8;
constexpr double kRegDual = 1e-8;
constexpr int kMaxRefinement = 10;
constexpr double kRefinementTol = 1e-15;

// The layout hint of bftsmpc_kkt_ldlt_set_dual_rows, per thread (Ipopt factorises on the thread
// that called it).
thread_local int t_dual_rows = 0;

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using Ldlt = Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>>;

struct State {
  int n = 0;
  std::vector<int> ia, ja;  // pattern given in phase 11; later phases must pass the same
  std::vector<int> slot;    // entry k of (ia, ja, a) -> index into A.valuePtr() (duplicates add up)
  std::vector<int> row_of;  // entry k -> row index of its slot (lower triangle: max(i, j))
  std::vector<int> col_of;  // entry k -> column index (min(i, j))
  SpMat A;                  // lower triangle (CSC) = the upper-triangle CSR that Ipopt passes
  Ldlt ldlt;
  bool analysed = false;
  bool factorised = false;
  int dual_rows = 0;            // quasi-definite mode when > 0: the last dual_rows rows are dual
  std::vector<int> diag_slot;   // row j -> index of A(j, j) in A.valuePtr() (always in the pattern)
  std::vector<double> row_max;  // max |A(j, :)| of the last factorisation
  double a_max = 0.0;           // max |A| of the last factorisation
  Eigen::VectorXd work, x, r;
};

State* state_of(void** pt) { return static_cast<State*>(pt[0]); }

// The state of the handle this thread released last (phase -1), kept for the next analysis.
// Ipopt releases and re-creates its PARDISO handle at every solve (PardisoSolverInterface::
// InitializeImpl: phase -1, pardisoinit), and a planner's solves mostly repeat the KKT pattern;
// a new handle whose phase 11 brings the spare's pattern and layout takes the spare over and
// skips the analysis, whose result (AMD ordering, elimination tree) depends on nothing else.
thread_local std::unique_ptr<State> t_spare;

bool same_pattern(const State& s, int n, const int* ia, const int* ja) {
  if (n != s.n) return false;
  if (std::memcmp(ia, s.ia.data(), sizeof(int) * static_cast<size_t>(n + 1)) != 0) return false;
  return std::memcmp(ja, s.ja.data(), sizeof(int) * s.ja.size()) == 0;
}

// Phase 1x: checks and stores the pattern, builds the lower-triangle CSC and analyses it
// (AMD ordering, elimination tree, column counts of L).
int analyse(State& s, int n, const int* ia, const int* ja) {
  if (n <= 0 || ia[0] != 1) return kInconsistentInput;
  for (int i = 0; i < n; ++i)
    if (ia[i + 1] < ia[i]) return kInconsistentInput;
  const int nnz = ia[n] - 1;
  struct Entry {
    int col, row, k;
  };
  std::vector<Entry> entries;
  entries.reserve(static_cast<size_t>(nnz) + static_cast<size_t>(n));
  // Every diagonal is in the pattern (k = -1: no entry of a), so that it can be regularised.
  for (int i = 0; i < n; ++i) entries.push_back({i, i, -1});
  for (int i = 0; i < n; ++i) {
    for (int k = ia[i] - 1; k < ia[i + 1] - 1; ++k) {
      const int j = ja[k] - 1;
      if (j < 0 || j >= n) return kInconsistentInput;
      // Upper-triangle row i, column j >= i is the lower-triangle entry (j, i); entries of the
      // other triangle are accepted and mirrored (a symmetric matrix either way).
      entries.push_back({std::min(i, j), std::max(i, j), k});
    }
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& x, const Entry& y) { return x.col != y.col ? x.col < y.col : x.row < y.row; });
  s.slot.assign(static_cast<size_t>(nnz), -1);
  s.row_of.assign(static_cast<size_t>(nnz), -1);
  s.col_of.assign(static_cast<size_t>(nnz), -1);
  std::vector<int> outer(static_cast<size_t>(n) + 1, 0), inner;
  inner.reserve(entries.size());
  for (size_t e = 0; e < entries.size(); ++e) {
    const bool duplicate = e > 0 && entries[e].col == entries[e - 1].col && entries[e].row == entries[e - 1].row;
    if (!duplicate) {
      inner.push_back(entries[e].row);
      ++outer[static_cast<size_t>(entries[e].col) + 1];
    }
    if (entries[e].k < 0) continue;
    const auto k = static_cast<size_t>(entries[e].k);
    s.slot[k] = static_cast<int>(inner.size()) - 1;
    s.row_of[k] = entries[e].row;
    s.col_of[k] = entries[e].col;
  }
  for (int c = 0; c < n; ++c) outer[static_cast<size_t>(c) + 1] += outer[static_cast<size_t>(c)];

  s.A = SpMat(n, n);
  s.A.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), s.A.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), s.A.innerIndexPtr());
  std::fill(s.A.valuePtr(), s.A.valuePtr() + inner.size(), 0.0);

  s.diag_slot.assign(static_cast<size_t>(n), -1);
  for (int c = 0; c < n; ++c)  // the first entry of column c of the lower triangle is (c, c)
    s.diag_slot[static_cast<size_t>(c)] = outer[static_cast<size_t>(c)];

  s.n = n;
  s.dual_rows = t_dual_rows;
  if (s.dual_rows >= n) return kInconsistentInput;  // a layout that cannot be this matrix's
  s.ia.assign(ia, ia + n + 1);
  s.ja.assign(ja, ja + nnz);
  s.analysed = false;
  s.factorised = false;
  s.ldlt.analyzePattern(s.A);
  if (s.ldlt.info() != Eigen::Success) return kInternalError;
  s.analysed = true;
  s.work.resize(n);
  s.x.resize(n);
  s.r.resize(n);
  s.row_max.assign(static_cast<size_t>(n), 0.0);
  return kOk;
}

// Phase 2x: numeric factorisation and inertia.
int factorise(State& s, const double* a, int* iparm) {
  s.factorised = false;
  double* v = s.A.valuePtr();
  std::fill(v, v + s.A.nonZeros(), 0.0);
  std::vector<double>& row_max = s.row_max;
  std::fill(row_max.begin(), row_max.end(), 0.0);
  for (size_t k = 0; k < s.slot.size(); ++k) {
    const double x = a[k];
    if (!std::isfinite(x)) return kInconsistentInput;
    v[s.slot[k]] += x;
    const double ax = std::fabs(x);
    auto& r = row_max[static_cast<size_t>(s.row_of[k])];
    auto& c = row_max[static_cast<size_t>(s.col_of[k])];
    r = std::max(r, ax);
    c = std::max(c, ax);
  }
  s.a_max = row_max.empty() ? 0.0 : *std::max_element(row_max.begin(), row_max.end());
  if (s.dual_rows > 0) {
    // Factor A + R, then restore A's own diagonal (kept exactly, for the refinement).
    const int first_dual = s.n - s.dual_rows;
    for (int j = 0; j < s.n; ++j) s.work(j) = v[s.diag_slot[static_cast<size_t>(j)]];
    for (int j = 0; j < s.n; ++j) v[s.diag_slot[static_cast<size_t>(j)]] += j < first_dual ? kRegPrimal : -kRegDual;
    s.ldlt.factorize(s.A);
    for (int j = 0; j < s.n; ++j) v[s.diag_slot[static_cast<size_t>(j)]] = s.work(j);
  } else {
    s.ldlt.factorize(s.A);
  }
  if (s.ldlt.info() != Eigen::Success) return kZeroPivot;  // Eigen stops at an exact zero pivot
  const auto& d = s.ldlt.vectorD();
  const auto& perm = s.ldlt.permutationP().indices();  // D(perm[j]) is the pivot of original row j
  int positive = 0, negative = 0;
  for (int j = 0; j < s.n; ++j) {
    const double dj = d(perm(j));
    const double floor = kZeroPivotRelative * row_max[static_cast<size_t>(j)];
    if (!std::isfinite(dj) || std::fabs(dj) <= floor || dj == 0.0) return kZeroPivot;
    (dj > 0.0 ? positive : negative) += 1;
  }
  iparm[13] = 0;  // perturbed pivots: none, this factorisation never perturbs
  iparm[21] = positive;
  iparm[22] = negative;
  iparm[17] = static_cast<int>(std::min<Eigen::Index>(s.ldlt.matrixL().nestedExpression().nonZeros() + s.n,
                                                      std::numeric_limits<int>::max()));
  s.factorised = true;
  return kOk;
}

// r = b - A x for the symmetric A stored as its lower triangle (CSC); returns |r|_inf.
double residual(const State& s, const Eigen::Map<const Eigen::VectorXd>& b, const Eigen::VectorXd& x,
                Eigen::VectorXd& r) {
  r = b;
  const int* outer = s.A.outerIndexPtr();
  const int* inner = s.A.innerIndexPtr();
  const double* v = s.A.valuePtr();
  for (int c = 0; c < s.n; ++c) {
    for (int k = outer[c]; k < outer[c + 1]; ++k) {
      const int i = inner[k];
      r(i) -= v[k] * x(c);
      if (i != c) r(c) -= v[k] * x(i);
    }
  }
  return r.lpNorm<Eigen::Infinity>();
}

// x = (A + R)^{-1} b refined against A (quasi-definite mode); returns the corrections made.
int solve_refined(State& s, const Eigen::Map<const Eigen::VectorXd>& b) {
  s.x = s.ldlt.solve(b);
  const double b_norm = b.lpNorm<Eigen::Infinity>();
  double r_norm = residual(s, b, s.x, s.r);
  int steps = 0;
  while (steps < kMaxRefinement && s.x.allFinite() &&
         r_norm > kRefinementTol * (b_norm + s.a_max * s.x.lpNorm<Eigen::Infinity>())) {
    s.work = s.x + s.ldlt.solve(s.r);
    ++steps;
    const double r_new = residual(s, b, s.work, s.r);
    if (!(r_new < r_norm)) break;  // no progress: keep the better x
    s.x.swap(s.work);
    const bool slow = r_new > 0.5 * r_norm;
    r_norm = r_new;
    if (slow) break;
  }
  return steps;
}

// Phase 33: solves for every right-hand side (column-major, stride n).
int solve(State& s, int nrhs, int* iparm, double* b, double* x) {
  if (!s.factorised || nrhs < 1 || b == nullptr) return kInconsistentInput;
  const bool overwrite_b = iparm[5] != 0;
  if (!overwrite_b && x == nullptr) return kInconsistentInput;
  int refinement_steps = 0;
  for (int c = 0; c < nrhs; ++c) {
    double* bc = b + static_cast<size_t>(c) * static_cast<size_t>(s.n);
    const Eigen::Map<const Eigen::VectorXd> bmap(bc, s.n);
    if (s.dual_rows > 0) {
      refinement_steps = std::max(refinement_steps, solve_refined(s, bmap));
      s.work.swap(s.x);
    } else {
      s.work = s.ldlt.solve(bmap);
    }
    if (!s.work.allFinite()) return kZeroPivot;  // "numerical problem" in PARDISO's terms
    double* out = overwrite_b ? bc : x + static_cast<size_t>(c) * static_cast<size_t>(s.n);
    std::copy(s.work.data(), s.work.data() + s.n, out);
  }
  iparm[6] = refinement_steps;  // iterative refinement steps performed (the most of any column)
  return kOk;
}

int run(void** pt, int maxfct, int mnum, int mtype, int phase, int n, const double* a, const int* ia, const int* ja,
        int nrhs, int* iparm, int msglvl, double* b, double* x) {
  if (phase == -1) {
    std::unique_ptr<State> released(state_of(pt));
    pt[0] = nullptr;
    if (released != nullptr && released->analysed) {
      released->factorised = false;
      t_spare = std::move(released);
    }
    return kOk;
  }
  if (maxfct != 1 || mnum != 1 || mtype != -2 || iparm == nullptr) return kInconsistentInput;
  if (phase == 0) {  // release the numeric factor only
    if (State* s = state_of(pt)) s->factorised = false;
    return kOk;
  }
  const int first = phase / 10, last = phase % 10;
  const bool valid = (phase == 11 || phase == 12 || phase == 13 || phase == 22 || phase == 23 || phase == 33);
  if (!valid) return kInconsistentInput;
  if (ia == nullptr || ja == nullptr) return kInconsistentInput;
  State* s = state_of(pt);
  if (first == 1) {
    if (s == nullptr) {
      const bool reuse = t_spare != nullptr && t_spare->dual_rows == t_dual_rows && same_pattern(*t_spare, n, ia, ja);
      s = reuse ? t_spare.release() : new State;
      pt[0] = s;
      t_spare.reset();
      if (reuse) {
        s->factorised = false;
      } else if (const int e = analyse(*s, n, ia, ja); e != kOk) {
        return e;
      }
    } else if (const int e = analyse(*s, n, ia, ja); e != kOk) {
      return e;
    }
  }
  if (s == nullptr || !s->analysed) return kInconsistentInput;
  if (first > 1 && !same_pattern(*s, n, ia, ja)) return kInconsistentInput;
  if (first <= 2 && last >= 2) {
    if (a == nullptr) return kInconsistentInput;
    if (const int e = factorise(*s, a, iparm); e != kOk) return e;
  }
  if (last == 3) {
    if (const int e = solve(*s, nrhs, iparm, b, x); e != kOk) return e;
  }
  if (msglvl > 0)
    std::fprintf(stderr, "bftsmpc_kkt_ldlt: phase %d n=%d nnz(A)=%ld nnz(L)=%ld inertia +%d -%d\n", phase, n,
                 static_cast<long>(s->A.nonZeros()), static_cast<long>(s->ldlt.matrixL().nestedExpression().nonZeros()),
                 s->factorised ? iparm[21] : -1, s->factorised ? iparm[22] : -1);
  return kOk;
}

}  // namespace

extern "C" {

BFTSMPC_KKT_EXPORT int bftsmpc_kkt_ldlt_abi(void) { return kAbiVersion; }

BFTSMPC_KKT_EXPORT void pardiso_ipopt_newinterface(void) {}

BFTSMPC_KKT_EXPORT int bftsmpc_kkt_ldlt_set_dual_rows(int dual_rows) {
  const int previous = t_dual_rows;
  if (dual_rows >= 0) t_dual_rows = dual_rows;
  return previous;
}

BFTSMPC_KKT_EXPORT void pardisoinit(void* pt, const int* mtype, const int* solver, int* iparm, double* dparm,
                                    int* error) {
  // Only plain stores: nothing here can throw.
  if (pt != nullptr) {
    void** handle = static_cast<void**>(pt);
    for (int i = 0; i < kHandleSize; ++i) handle[i] = nullptr;  // Ipopt passes uninitialised memory
  }
  if (iparm != nullptr) {
    for (int i = 0; i < kIparmSize; ++i) iparm[i] = 0;
    iparm[0] = 1;  // "iparm holds non-default values" (they are the values below)
    iparm[2] = 1;  // one thread
  }
  if (dparm != nullptr)
    for (int i = 0; i < kDparmSize; ++i) dparm[i] = 0.0;
  if (error == nullptr) return;
  const bool supported = pt != nullptr && iparm != nullptr && mtype != nullptr && *mtype == -2 &&
                         (solver == nullptr || *solver == 0);
  *error = supported ? kOk : kInconsistentInput;
}

BFTSMPC_KKT_EXPORT void pardiso(void** pt, const int* maxfct, const int* mnum, const int* mtype, const int* phase,
                                const int* n, const double* a, const int* ia, const int* ja, const int* /*perm*/,
                                const int* nrhs, int* iparm, const int* msglvl, double* b, double* x, int* error,
                                double* /*dparm*/) {
  if (error == nullptr) return;  // nowhere to report anything
  if (pt == nullptr || maxfct == nullptr || mnum == nullptr || mtype == nullptr || phase == nullptr || n == nullptr) {
    *error = kInconsistentInput;
    return;
  }
  try {
    *error = run(pt, *maxfct, *mnum, *mtype, *phase, *n, a, ia, ja, nrhs != nullptr ? *nrhs : 0, iparm,
                 msglvl != nullptr ? *msglvl : 0, b, x);
  } catch (const std::bad_alloc&) {
    *error = kNotEnoughMemory;
  } catch (...) {
    *error = kInternalError;
  }
}

}  // extern "C"
