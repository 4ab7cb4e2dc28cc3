#pragma once
// The decision pipeline between World::observe() and World::step(): evidence → opinion per TP
// (fusion, libs/belief), opinion → per-candidate risk (compute_risk, libs/belief), risk +
// predictions → command (SMPC, libs/planner). Each stage is its own class, configured from the
// run spec only, so that the DDS services run them in separate processes (perception_fusion:
// FusionStage; belief: compute_risk; planner: PlanningStage) and the scenario player keeps only
// the World.
//
// Thread-safety: not thread-safe (one pipeline per run); Planner solves are serialised process-wide
// by libs/planner.

#include <memory>
#include <string>
#include <optional>
#include <vector>

#include "bftsmpc/belief/fusion.hpp"
#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/scenario/world.hpp"

namespace bftsmpc::scenario {

/// The fused opinion of one TP at one step.
struct FusedOpinion {
  belief::Opinion opinion;
  double conflict = 0.0;  ///< mean pairwise degree of conflict of the fused sources (0 for one)
  uint32_t num_sources = 0;
};

/// Likelihood beliefs of a measurement sample: b_j ∝ N(z; ŷ_j, σ²) with z − ŷ_j = the offset of
/// the measurement from candidate j's path and σ = the source's likelihood_std_m.
/// Errors: as belief::likelihood_beliefs (names the offending offset).
Result<std::vector<double>> measurement_beliefs(const EvidenceSample& sample, const SourceModel& source);

/// Turns the evidence of one step into one opinion per TP (docs/maths.md §2):
///  - scripted sample (a mass function over singletons and Θ): the opinion as given;
///  - measurement sample (offsets from the candidate paths): likelihood beliefs (σ =
///    likelihood_std_m), perturbation uncertainty over the source's window, Shafer discounting;
///  - several sources about one TP: cumulative belief fusion, then conflict → uncertainty;
///  - with fusion_time_update: WBF of the previous estimate with the fused one (from ω0).
/// The in-process pipeline and the fusion service both call fuse() with the samples as the
/// scenario player makes them, so the two compute the same opinions bit for bit.
class FusionStage {
 public:
  /// Errors: a perturbation config the belief library rejects (names the source). `served`
  /// (one flag per TP of the spec; empty: every TP) limits the stage to some TPs (a shard of a
  /// sharded fusion, docs/services.md "Shards"); each TP's fusion is independent of the others',
  /// so a served TP's opinions are those of the unsharded stage. Precondition: served is empty or
  /// has spec.tps.size() flags (checked).
  static Result<FusionStage> create(const RunSpec& spec, std::vector<bool> served = {});
  /// One step: the samples in any order (processed by source, then TP: World::observe's order).
  /// One result per served TP, in TP order (served_tps()). Errors: a sample the belief library
  /// rejects (names the TP and source); a served TP without any sample this step.
  /// Precondition: tp/source indices in range and the TP served (checked; the wire decoder
  /// rejects others, the service drops other shards' samples).
  Result<std::vector<FusedOpinion>> fuse(std::vector<EvidenceSample> evidence);
  /// The TP indices fuse() returns results for, ascending.
  const std::vector<std::size_t>& served_tps() const { return served_; }

 private:
  FusionStage() = default;
  std::vector<RunTp> tps_;
  std::vector<SourceModel> sources_;
  std::vector<std::size_t> served_;
  bool time_update_ = false;
  std::vector<std::vector<belief::PerturbationEstimator>> estimators_;  // [source][tp]
  std::vector<std::optional<belief::Opinion>> estimate_;               // [tp]
};

/// The planner config of a scenario: its T, N, reference, bounds, EV size and planner section on
/// libs/planner's defaults. `size_law` overrides the scenario's. (make_run_spec adds the lockstep
/// limits.)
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
  /// μ the EV stated with `plan` when it came from a planner over DDS (ControlCommand.
  /// plan_uncertainty); unset in-process, where run_multi_ev computes it (stated_plan_uncertainty).
  std::optional<double> plan_uncertainty;
};

/// Builds the planner input from predictions and risk, and plans.
class PlanningStage {
 public:
  /// Plans with spec.planner for spec's TPs. Errors: the planner config is rejected (names the keys).
  static Result<PlanningStage> create(const RunSpec& spec);
  /// One step. Precondition: risk.size() == observation.tps.size(), each of the TP's candidate
  /// count (checked).
  planner::PlanResult plan(const Observation& observation, const std::vector<std::vector<belief::CandidateRisk>>& risk);
  /// Ipopt's linear solver in use (automatic resolved; for logs).
  planner::LinearSolver linear_solver() const { return planner_.linear_solver(); }

 private:
  explicit PlanningStage(planner::Planner p) : planner_(std::move(p)) {}
  planner::Planner planner_;
  std::vector<RunTp> tps_;
};

/// Anything that maps an observation to a decision (in-process here; DDS topics in issue 6).
class DecisionPipeline {
 public:
  virtual ~DecisionPipeline() = default;
  /// Errors: a stage failed on bad data (names it); the runner stops the run then.
  virtual Result<Decision> decide(const Observation& observation) = 0;
};

/// All three stages in this process, configured from a run spec (as the services are).
class InProcessPipeline final : public DecisionPipeline {
 public:
  /// Errors: validate(spec)'s.
  static Result<std::unique_ptr<InProcessPipeline>> create(const RunSpec& spec);
  Result<Decision> decide(const Observation& observation) override;

 private:
  InProcessPipeline(FusionStage f, PlanningStage p) : fusion_(std::move(f)), planning_(std::move(p)) {}
  FusionStage fusion_;
  PlanningStage planning_;
  belief::RiskMethod method_ = belief::RiskMethod::inverse_plausibility;
  belief::RiskParams params_;
};

}  // namespace bftsmpc::scenario
