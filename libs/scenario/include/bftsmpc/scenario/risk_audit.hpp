#pragma once
// Risk audit: is the belief-to-risk mapping over- or under-confident? (docs/scenarios.md, "Risk
// audit".)
//
// At every step k the planner enforces, for every TP and every active candidate c, a keep-out
// constraint at each predicted step j = 1..N, sized with the candidate's risk level β (capped at
// the planner's beta_cap) from the prediction's centre μ_{k+j} and covariance Σ_{k+j}. Its
// β-region is the region that holds the TP with probability β under that prediction: the
// confidence region of size law (a), axis-aligned as the planner sizes it,
//   ((x − μ_x)² / (κ Σ_xx) + (y − μ_y)² / (κ Σ_yy)) <= 1,  κ = −2 ln(1 − β).
// The audit counts, per constraint, whether the TP's realised (true) position at time (k + j) T
// fell inside it. A constraint allots the probability 1 − β to the TP being outside; per β bin the
// mean allotted 1 − β is set against the observed outside frequency. Observed well above allotted:
// the mapping is over-confident (it gives that candidate a region too small for where the TP
// goes). Constraints are not independent (consecutive steps share a prediction), so per-bin
// intervals computed as if they were are too narrow: read them as a lower bound on the spread.
// The same region is used for both size laws: the linearised law (b) applies β as a 1-D quantile
// Φ⁻¹(β) of the constraint's spread, so for it the table audits the predictions' β-regions, not
// the exact margin. Constraints whose prediction has no spread (Σ_xx or Σ_yy <= 1e-12 m²) or whose
// time lies after the run's end are not counted. The tightening scale λ is recorded (mean per
// bin): it enlarges the footprint part of the constraint, not the β-region.
// Thread-safety: value types.

#include <array>
#include <vector>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/planner/types.hpp"
#include "bftsmpc/scenario/geometry.hpp"

namespace bftsmpc::scenario {

/// Width of a β bin: 10 bins over [0, 1).
inline constexpr int kRiskAuditBins = 10;

struct RiskAuditBin {
  double beta_lo = 0.0;                 ///< bin [beta_lo, beta_hi)
  double beta_hi = 0.0;
  long constraints = 0;                 ///< audited (constraint, predicted step) pairs
  long outside = 0;                     ///< of them, the realised position outside the β-region
  double sum_allotted_outside = 0.0;    ///< Σ (1 − β)
  double sum_scale = 0.0;               ///< Σ ellipse scale
};

using RiskAudit = std::array<RiskAuditBin, kRiskAuditBins>;

/// An empty audit with its bin edges set.
RiskAudit empty_risk_audit();

/// Adds `b` into `into` bin by bin.
void merge(RiskAudit& into, const RiskAudit& b);

/// True if `p` lies inside the β-region of the header comment. Precondition 0 <= beta < 1.
bool inside_beta_region(Vec2 p, Vec2 mu, double sigma_xx_m2, double sigma_yy_m2, double beta);

/// Collects the constraints of every step and the realised positions, then audits them.
class RiskAuditAccumulator {
 public:
  explicit RiskAuditAccumulator(double beta_cap) : beta_cap_(beta_cap) {}
  /// The constraints of observation step k: per TP, per candidate its prediction and risk. A TP
  /// whose risk list does not have one entry per prediction (a decision without that TP's risk) is
  /// skipped. Precondition: one prediction list and one risk list per TP (checked).
  void add_step(int k, const std::vector<std::vector<planner::CandidatePrediction>>& predictions,
                const std::vector<std::vector<belief::CandidateRisk>>& risk);
  /// The true TP positions at time index k (k = 0 the initial state).
  void add_truth(int k, const std::vector<Vec2>& tp_positions_m);
  RiskAudit result() const;

 private:
  struct Pending {
    int time_index;
    std::size_t tp;
    Vec2 mu;
    double sxx, syy, beta, scale;
  };
  double beta_cap_;
  std::vector<Pending> pending_;
  std::vector<std::vector<Vec2>> truth_;  // [time index][tp]
};

}  // namespace bftsmpc::scenario
