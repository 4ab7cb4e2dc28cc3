#pragma once
// Conversions between the cores' types (libs/scenario, libs/belief, libs/planner) and the wire
// messages (bftsmpc/msg/messages.hpp). Doubles are copied, never recomputed, so a value crosses
// the wire bit-exact and a DDS run computes exactly what the in-process run computes.
//
// Every decode_* validates the sample against the run's specification (RunSpec, itself received
// on the wire) and returns an Error naming the topic, the key (tp_id/source_id), the step and the
// offending value; the services log it, count it and put it on the heartbeat, and keep running.
// Every decoder given the spec also rejects a step outside the run (0..total_steps-1): a step
// "from the future" never takes a slot in a service's step assembler.
// The run_id of a sample is checked by the service before decoding (samples of another run are
// counted and ignored, never decoded).
//
// Wire conventions (docs/topics.md):
//  - Evidence kind "mass_function" (a scripted source): focal_sets = the M singletons {θ_i} in
//    candidate order (mass 0 allowed) followed by Θ with μ; candidate_offsets_m empty.
//  - Evidence kind "measurement": candidate_offsets_m = the offsets of the measured position from
//    the M candidate paths; focal_sets empty. The fusion service applies the source's likelihood
//    model from the RunSpec, exactly as the in-process pipeline does (scenario::FusionStage).
//  - CandidateTrajectories: points[0] is the observed TP position at the step (covariance 0),
//    points[k] (k = 1..N) the nominal prediction; length_m / width_m are the footprint's
//    world-axis extents at the measured heading (what the planner's ellipse uses).
//
// Thread-safety: pure functions.

#include <string>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/msg/messages.hpp"
#include "bftsmpc/planner/types.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/scenario/world.hpp"

namespace bftsmpc::service {

// --- Run specification (scenario player -> stage services)

msg::RunSpec encode_run_spec(const scenario::RunSpec& spec);
/// The spec of a run, its planner config = `solver_settings` with the problem of the message
/// (scenario::with_problem), and the lockstep limits when the mode is lockstep
/// (scenario::apply_lockstep_limits). Errors: an unknown name (kind, method, size law, degraded
/// choice, linear solver, mode), a count out of range, and every error of scenario::validate.
Result<scenario::RunSpec> decode_run_spec(const msg::RunSpec& m, const planner::PlannerConfig& solver_settings);

// --- Evidence (scenario player -> perception_fusion)

msg::Evidence encode_evidence(const scenario::EvidenceSample& sample, uint32_t run_id, int64_t step);
/// Errors: tp_id / source_id unknown to the spec, a source that does not report on that TP,
/// a kind differing from the source's, frame_size differing from the TP's candidate count, focal
/// sets or offsets not as the convention above, a non-finite or negative mass, a non-finite offset.
Result<scenario::EvidenceSample> decode_evidence(const msg::Evidence& e, const scenario::RunSpec& spec);

// --- Opinion (perception_fusion -> belief, scenario player)

msg::Opinion encode_opinion(const scenario::FusedOpinion& fused, uint32_t run_id, int64_t step, int tp_id);
/// Errors: frame_size outside 1..16 (or, with `spec`, differing from the TP's candidate count; an
/// unknown tp_id), a focal set outside the frame or empty, masses not a valid opinion
/// (MassFunction::create's messages).
Result<belief::Opinion> decode_opinion(const msg::Opinion& o, const scenario::RunSpec* spec = nullptr);

// --- Risk (belief -> planner, scenario player)

msg::RiskAssessment encode_risk(const std::vector<belief::CandidateRisk>& risk, belief::RiskMethod method,
                                uint32_t run_id, int64_t step, int tp_id);
/// Errors: candidate_index not 0..M-1 in order, non-finite beta/scale, and with `spec`: an
/// unknown tp_id, a count differing from the TP's candidates.
Result<std::vector<belief::CandidateRisk>> decode_risk(const msg::RiskAssessment& r,
                                                       const scenario::RunSpec* spec = nullptr);

// --- Ego state and candidates (scenario player -> planner)

/// The state of EV `ev` (index into spec.evs; 0 and EV kDefaultEvId for a single-EV run): its
/// ev_id and footprint from the spec. Precondition: ev in range (checked).
msg::EgoState encode_ego(const scenario::EgoState& ego, const scenario::Command& last_u, const scenario::RunSpec& spec,
                         int64_t step, double time_s, std::size_t ev = 0);
/// Error: a non-finite state or applied input.
Result<scenario::EgoState> decode_ego(const msg::EgoState& e);

msg::CandidateTrajectories encode_candidates(const scenario::TpObservation& tp, const scenario::RunSpec& spec,
                                             int64_t step);
/// Errors: unknown tp_id, a candidate count differing from the spec's, fewer than N+1 points,
/// non-finite numbers, a covariance that is not symmetric (beyond 1e-9 relative).
Result<scenario::TpObservation> decode_candidates(const msg::CandidateTrajectories& c, const scenario::RunSpec& spec);

// --- Command (planner -> scenario player)

msg::ControlCommand encode_command(const planner::PlanResult& plan, uint32_t run_id, int64_t step, int64_t input_step,
                                   int64_t input_source_timestamp_ns, double step_s,
                                   const std::string& ev_id = scenario::kDefaultEvId);
/// Fills command, status, reason, solve_ms, iterations and plan of a Decision. Errors: non-finite
/// command, unknown solver_status.
Result<scenario::Decision> decode_command(const msg::ControlCommand& c);

/// planner::PlanStatus by its to_string() name. Error: unknown name.
Result<planner::PlanStatus> parse_plan_status(const std::string& name);

}  // namespace bftsmpc::service
