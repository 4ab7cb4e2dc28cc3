#include "bftsmpc/scenario/risk_audit.hpp"

#include <algorithm>
#include <cmath>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/planner/size_law.hpp"

namespace bftsmpc::scenario {

RiskAudit empty_risk_audit() {
  RiskAudit a{};
  for (int i = 0; i < kRiskAuditBins; ++i) {
    a[i].beta_lo = static_cast<double>(i) / kRiskAuditBins;
    a[i].beta_hi = static_cast<double>(i + 1) / kRiskAuditBins;
  }
  return a;
}

void merge(RiskAudit& into, const RiskAudit& b) {
  for (int i = 0; i < kRiskAuditBins; ++i) {
    into[i].constraints += b[i].constraints;
    into[i].outside += b[i].outside;
    into[i].sum_allotted_outside += b[i].sum_allotted_outside;
    into[i].sum_scale += b[i].sum_scale;
  }
}

bool inside_beta_region(Vec2 p, Vec2 mu, double sxx, double syy, double beta) {
  const double k = planner::kappa(beta);
  if (k <= 0.0) return false;  // β = 0: the region is the point μ
  const double dx = p.x - mu.x, dy = p.y - mu.y;
  return dx * dx / (k * sxx) + dy * dy / (k * syy) <= 1.0;
}

void RiskAuditAccumulator::add_step(int k, const std::vector<std::vector<planner::CandidatePrediction>>& pred,
                                    const std::vector<std::vector<belief::CandidateRisk>>& risk) {
  BFTSMPC_CHECK(pred.size() == risk.size(), "predictions for " << pred.size() << " TPs, risk for " << risk.size());
  for (std::size_t t = 0; t < pred.size(); ++t) {
    // A decision without this TP's risk (over DDS, when no fresh risk assessment arrived in time)
    // enforced nothing that can be audited.
    if (pred[t].size() != risk[t].size()) continue;
    for (std::size_t c = 0; c < pred[t].size(); ++c) {
      const auto& r = risk[t][c];
      if (!r.active) continue;
      const double beta = std::clamp(r.beta, 0.0, beta_cap_);
      const auto& p = pred[t][c];
      for (std::size_t j = 0; j < p.positions_m.size(); ++j) {
        const double sxx = p.position_covariance_m2[j](0, 0), syy = p.position_covariance_m2[j](1, 1);
        if (sxx <= 1e-12 || syy <= 1e-12) continue;
        pending_.push_back({k + static_cast<int>(j) + 1, t, {p.positions_m[j](0), p.positions_m[j](1)}, sxx, syy,
                            beta, r.scale});
      }
    }
  }
}

void RiskAuditAccumulator::add_truth(int k, const std::vector<Vec2>& pos) {
  BFTSMPC_CHECK(k == static_cast<int>(truth_.size()), "time index " << k << ", expected " << truth_.size());
  truth_.push_back(pos);
}

RiskAudit RiskAuditAccumulator::result() const {
  RiskAudit a = empty_risk_audit();
  for (const Pending& p : pending_) {
    if (p.time_index >= static_cast<int>(truth_.size())) continue;  // after the run's end
    const Vec2 z = truth_[p.time_index][p.tp];
    const int bin = std::min(kRiskAuditBins - 1, static_cast<int>(p.beta * kRiskAuditBins));
    RiskAuditBin& b = a[bin];
    b.constraints += 1;
    b.outside += inside_beta_region(z, p.mu, p.sxx, p.syy, p.beta) ? 0 : 1;
    b.sum_allotted_outside += 1.0 - p.beta;
    b.sum_scale += p.scale;
  }
  return a;
}

}  // namespace bftsmpc::scenario
