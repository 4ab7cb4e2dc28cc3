#pragma once
// Several ego vehicles (docs/scenarios.md "Several ego vehicles", docs/services.md): every EV is
// planned by its own pipeline and is a traffic participant (TP) for every other EV. As a TP an EV
// has two candidates: "plan", the plan it published with its last command (ξ_1..ξ_N of that plan,
// continued at its last planned velocity), and "deviates", its current velocity held (it does not
// follow its plan). Its evidence is one scripted opinion per step from the source "ev_plans":
// m(plan) = 1 − μ, m(deviates) = 0, m(Θ) = μ, μ the uncertainty the EV stated with its plan
// (OtherEgosSpec: plan_uncertainty after a plan that met every constraint, 1 after a degraded one
// or before its first plan). The belief pipeline (fusion, risk mapping, planner) then treats it
// like any TP: nothing downstream knows it is an EV.
//
// In EV i's view the TPs are the scenario's TPs (indices 0..M−1, the World's), then the other EVs
// in EV order (M..M+E−2); the source "ev_plans" comes after the scenario's sources.
//
// The scenario's TPs do not react to the EVs (the loader refuses yield_to_ev with several EVs), so
// one World per EV with the same seed moves the same traffic; the EVs meet each other only through
// this module. Determinism: as World's; the EVs plan each step in EV order from the states and
// plans of the previous step, so the order does not change the result.
// Thread-safety: pure functions and value types; run_multi_ev is reentrant for distinct scenarios.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/stats.hpp"
#include "bftsmpc/planner/types.hpp"
#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/scenario/world.hpp"

namespace bftsmpc::scenario {

/// Candidate names of an EV as a TP, and the name of the evidence source about EVs.
inline constexpr const char* kEvPlanCandidate = "plan";
inline constexpr const char* kEvDeviatesCandidate = "deviates";
inline constexpr const char* kEvPlanSource = "ev_plans";

/// Number of EVs: 1 + other_egos.vehicles.
std::size_t ev_count(const Scenario& scenario);
/// "ev0" for the first EV (Scenario::ego), else the vehicle's id. Precondition: ev < ev_count (checked).
const std::string& ev_id(const Scenario& scenario, std::size_t ev);
/// The EV's spec. Precondition: ev < ev_count (checked).
const EgoSpec& ev_spec(const Scenario& scenario, std::size_t ev);
/// The index of the EV with this id, or an error naming the id and the valid ones.
Result<std::size_t> find_ev(const Scenario& scenario, const std::string& id);

/// The scenario as EV `ev` drives it alone: `ego` = that EV, no other EVs, everything else as is.
/// For a single-EV scenario and ev 0 it equals the scenario.
Scenario single_ev_view(const Scenario& scenario, std::size_t ev);

/// The run spec of the whole run, as the services see it on the wire (docs/topics.md, RunSpec.evs):
/// make_run_spec of EV 0's single-EV view, then one RunTp per EV (type vehicle, its footprint,
/// candidates plan and deviates; EV j is TP M + j, M the scenario's TPs), the scripted source
/// ev_plans reporting on them, and `evs`: each EV's id, TP and planning problem (that of
/// make_run_spec of its single-EV view). For a single-EV scenario: make_run_spec, `evs` empty.
RunSpec make_multi_ev_run_spec(const Scenario& scenario, belief::RiskMethod method, SizeLaw size_law,
                               std::uint64_t seed, RunMode mode, std::uint32_t run_id);

/// EV `ev`'s view of a run spec: its own TP left out (the others renumbered in order, the sources'
/// TP lists too), `planner` = its problem, `evs` empty. A single-EV spec (evs empty, ev 0) is
/// returned as is. Precondition: ev < max(1, run.evs.size()) (checked).
RunSpec ev_view(const RunSpec& run, std::size_t ev);
/// For every TP of `run`, its index in ev_view(run, ev), or -1 for EV `ev`'s own TP.
std::vector<int> ev_view_tps(const RunSpec& run, std::size_t ev);
/// The index in run.evs of the EV with this id (a single-EV spec has the one EV kDefaultEvId), or
/// an error naming the id and the run's EVs.
Result<std::size_t> find_run_ev(const RunSpec& run, const std::string& id);

/// The run spec of EV `ev`'s stages: ev_view(make_multi_ev_run_spec(...), ev), i.e. its single-EV
/// view's spec, then one RunTp per other EV and the source ev_plans reporting on them.
RunSpec make_ev_run_spec(const Scenario& scenario, std::size_t ev, belief::RiskMethod method, SizeLaw size_law,
                         std::uint64_t seed, RunMode mode, std::uint32_t run_id);

/// The plan an EV published with its command: ξ_0..ξ_N from the step it was planned at (empty
/// before the first plan) and the uncertainty μ it states about following it.
struct PublishedPlan {
  std::vector<planner::EgoState> states;
  double uncertainty = 1.0;
};

/// μ an EV states with a plan of this status: `plan_uncertainty` when the plan met every
/// constraint (optimal, degraded_acceptable), else 1 (nothing known).
double stated_plan_uncertainty(planner::PlanStatus status, double plan_uncertainty);

/// EV `other` (state `state`, footprint `spec`) as TP number `tp` of another EV at the step after
/// `plan` was published: position and velocity from its state, footprint extents at its heading, and
/// the predictions k = 1..steps of "plan" (ξ_2..ξ_N of the plan, then its last planned velocity held;
/// without a plan: as "deviates") and "deviates" (its current velocity held), both with the TP
/// model's covariance propagation for a vehicle (docs/maths.md §5) in the world frame.
TpObservation ev_as_tp(std::size_t tp, const EgoState& state, const EgoSpec& spec, const PublishedPlan& plan,
                       const TpModelSpec& model, double step_s, int steps);

/// The ev_plans sample about that TP: masses {1 − μ, 0} (plan, deviates), uncertainty μ.
EvidenceSample ev_plan_evidence(std::size_t source, std::size_t tp, const PublishedPlan& plan);

/// Adds the other EVs to EV `ev`'s observation (ev_as_tp and ev_plan_evidence for each, indices as
/// in the header comment). `states` and `plans` hold every EV's, in EV order (checked).
void add_other_evs(Observation& observation, const Scenario& scenario, std::size_t ev,
                   const std::vector<EgoState>& states, const std::vector<PublishedPlan>& plans);
/// Adds every EV as a TP (ev_as_tp, ev_plan_evidence; EV j is TP M + j, as in
/// make_multi_ev_run_spec) to an observation of the scenario's TPs: the run's observation, as the
/// services see it on the wire.
void add_all_evs(Observation& observation, const Scenario& scenario, const std::vector<EgoState>& states,
                 const std::vector<PublishedPlan>& plans);

/// The decision stages of every EV for one step. run_multi_ev calls decide_all once per step.
class MultiEvPipeline {
 public:
  virtual ~MultiEvPipeline() = default;
  /// `views[i]`: EV i's observation (the other EVs added, add_other_evs); `run`: the run's
  /// observation (every EV added, add_all_evs). Returns one decision per EV, in EV order.
  virtual Result<std::vector<Decision>> decide_all(const std::vector<Observation>& views, const Observation& run) = 0;
};

/// One EV's part of a run with several EVs.
struct EvRunSummary {
  std::string id;
  MetricsSummary metrics;  ///< against the scenario's TPs (World's metrics)
  int degraded_steps = 0;
  std::map<std::string, int> status_counts;
  Summary solve_ms;
};

/// Between two EVs (a < b in EV order) over a run.
struct EvPairSummary {
  std::size_t a = 0, b = 0;
  int collisions = 0;  ///< steps with footprint overlap
  double min_distance_m = 0.0;
  /// Time at which the EV that started behind first is ahead (x larger), −1 if never; `overtaker`
  /// is its index.
  double overtake_time_s = -1.0;
  std::size_t overtaker = 0;
};

struct MultiEvSummary {
  std::string scenario;
  std::string method;
  std::uint64_t seed = 0;
  std::vector<EvRunSummary> evs;
  std::vector<EvPairSummary> pairs;
  /// Collision steps over the EVs' TPs and the EV pairs.
  int total_collisions() const;
};

/// Runs a scenario with every EV planned by its own in-process pipeline (make_ev_run_spec) until
/// the end. `record` (may be null) receives JSON Lines: a header, one line per step (every EV's state,
/// command, planner status, plan and stated μ) and the summary (docs/scenarios.md).
/// Errors: an EV's pipeline failed (names the EV and the step).
Result<MultiEvSummary> run_multi_ev(const Scenario& scenario, const RunOptions& options, std::ostream* record);
/// As above with the EVs' decision stages `pipeline` (e.g. the services over DDS): the same loop,
/// recording and metrics, so a lockstep run over DDS gives the in-process result.
Result<MultiEvSummary> run_multi_ev(const Scenario& scenario, const RunOptions& options, MultiEvPipeline& pipeline,
                                    std::ostream* record);

nlohmann::json to_json(const MultiEvSummary& summary);
/// One line per EV and per EV pair.
std::string multi_ev_table(const MultiEvSummary& summary);

}  // namespace bftsmpc::scenario
