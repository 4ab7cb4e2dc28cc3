#pragma once
// The decision pipeline between World::observe() and World::step(): evidence → opinion per TP
// (fusion, libs/belief), opinion → per-candidate risk (compute_risk, libs/belief), risk +
// predictions → command (SMPC, libs/planner). Each stage is its own class so that the DDS
// services of issue 6 can run them in separate processes (perception_fusion: FusionStage;
// belief: risk_for; planner: PlanningStage) and the scenario player keeps only the World.
//
// Thread-safety: not thread-safe (one pipeline per run); Planner solves are serialised process-wide
// by libs/planner.

#include <memory>
#include <string>
#include <vector>

#include "bftsmpc/belief/fusion.hpp"
#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/scenario/world.hpp"

namespace bftsmpc::scenario {

/// One source's evidence about one TP at one step, after the sensor model (MATH.md §2 step 1):
/// a scripted profile's singleton masses and μ, or a measurement source's likelihood beliefs.
/// This is what crosses the wire between the scenario player and the fusion service.
struct SourceEvidence {
  std::size_t source = 0;
  std::size_t tp = 0;
  EvidenceKind kind = EvidenceKind::scripted;
  std::vector<double> masses;   ///< scripted: singleton masses, candidate order
  double uncertainty = 0.0;     ///< scripted: μ
  std::vector<double> beliefs;  ///< measurement: likelihood beliefs b_j (Σ = 1)
};

/// The fused opinion of one TP at one step.
struct FusedOpinion {
  belief::Opinion opinion;
  double conflict = 0.0;  ///< mean pairwise degree of conflict of the fused sources (0 for one)
  uint32_t num_sources = 0;
};

/// Likelihood beliefs of a measurement sample: b_j ∝ N(z; ŷ_j, σ²) with z − ŷ_j = the offset of
/// the measurement from candidate j's path and σ = the source's likelihood_std_m.
/// Errors: as belief::likelihood_beliefs (names the offending offset).
Result<std::vector<double>> measurement_beliefs(const EvidenceSample& sample, const EvidenceSource& source);

/// Turns the evidence of one step into one opinion per TP (MATH.md §2):
///  - scripted sample: the opinion as given;
///  - measurement sample: likelihood beliefs from the candidate offsets (σ = likelihood_std_m),
///    perturbation uncertainty over the source's window, Shafer discounting by discount_rate;
///  - several sources about one TP: cumulative belief fusion, then conflict → uncertainty;
///  - with fusion.time_update: WBF of the previous estimate with the fused one (from ω0).
/// The in-process pipeline calls fuse(); the fusion service, which receives the likelihood
/// beliefs over DDS, calls fuse_sources() — the same computation from step 2 on.
class FusionStage {
 public:
  /// Errors: a perturbation config the belief library rejects (names the source).
  static Result<FusionStage> create(const Scenario& scenario);
  /// One opinion per TP, in TP order. Errors: a sample the belief library rejects (names the TP
  /// and source); a TP without any sample this step.
  Result<std::vector<belief::Opinion>> fuse(const std::vector<EvidenceSample>& evidence);
  /// Steps 2–5 on evidence whose likelihood beliefs are already computed, in the order of
  /// World::observe (by source, then TP). One result per TP, in TP order. Errors: as fuse().
  Result<std::vector<FusedOpinion>> fuse_sources(const std::vector<SourceEvidence>& evidence);

 private:
  FusionStage() = default;
  const Scenario* scenario_ = nullptr;
  std::vector<std::vector<belief::PerturbationEstimator>> estimators_;  // [source][tp]
  std::vector<std::optional<belief::Opinion>> estimate_;               // [tp]
  std::vector<int> frame_sizes_;
};

/// The planner config of a scenario: its T, N, reference, bounds, EV size and planner section;
/// every other field is libs/planner's default, except max_cpu_time_s = 10 s and
/// step_time_budget_s = 60 s (a binding CPU- or wall-time limit depends on the machine's load and
/// would make runs non-deterministic; max_iterations still bounds each solve). `size_law`
/// overrides the scenario's.
planner::PlannerConfig planner_config(const Scenario& scenario, SizeLaw size_law);
/// The risk mapping parameters of a scenario's method section.
belief::RiskParams risk_params(const Scenario& scenario);

/// Per TP: what the pipeline decided about it at this step (for recording).
struct TpDecision {
  std::vector<double> masses;  ///< singleton masses of the fused opinion, candidate order
  double uncertainty = 0.0;    ///< μ = m(Θ)
  std::vector<belief::CandidateRisk> risk;
};

struct Decision {
  Command command;
  planner::PlanStatus status = planner::PlanStatus::fallback_brake;
  std::string reason;
  double solve_ms = 0.0;
  int iterations = 0;
  std::vector<TpDecision> tps;
  std::vector<planner::EgoState> plan;  ///< planned ξ_0..ξ_N
};

/// Builds the planner input from predictions and risk, and plans.
class PlanningStage {
 public:
  /// Errors: the planner config is rejected (names the keys).
  static Result<PlanningStage> create(const Scenario& scenario, SizeLaw size_law);
  /// One step. Precondition: risk.size() == observation.tps.size(), each of the TP's candidate
  /// count (checked).
  planner::PlanResult plan(const Observation& observation, const std::vector<std::vector<belief::CandidateRisk>>& risk);
  /// Ipopt's linear solver in use (automatic resolved; for logs).
  planner::LinearSolver linear_solver() const { return planner_.linear_solver(); }

 private:
  explicit PlanningStage(planner::Planner p) : planner_(std::move(p)) {}
  planner::Planner planner_;
  const Scenario* scenario_ = nullptr;
};

/// Anything that maps an observation to a decision (in-process here; DDS topics in issue 6).
class DecisionPipeline {
 public:
  virtual ~DecisionPipeline() = default;
  /// Errors: a stage failed on bad data (names it); the runner stops the run then.
  virtual Result<Decision> decide(const Observation& observation) = 0;
};

/// All three stages in this process. `scenario` must outlive the pipeline.
class InProcessPipeline final : public DecisionPipeline {
 public:
  static Result<std::unique_ptr<InProcessPipeline>> create(const Scenario& scenario, belief::RiskMethod method,
                                                           SizeLaw size_law);
  Result<Decision> decide(const Observation& observation) override;

 private:
  InProcessPipeline(FusionStage f, PlanningStage p) : fusion_(std::move(f)), planning_(std::move(p)) {}
  FusionStage fusion_;
  PlanningStage planning_;
  belief::RiskMethod method_ = belief::RiskMethod::inverse_plausibility;
  belief::RiskParams params_;
};

}  // namespace bftsmpc::scenario
