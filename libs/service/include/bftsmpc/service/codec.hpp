#pragma once
// Conversions between the cores' types (libs/scenario, libs/belief, libs/planner) and the wire
// messages (bftsmpc/msg/messages.hpp). Doubles are copied, never recomputed, so a value crosses
// the wire bit-exact and a DDS run computes exactly what the in-process run computes.
//
// Every decode_* validates the sample against the run's scenario and returns an Error naming the
// topic, the key (tp_id/source_id), the step and the offending value; the services log it, count
// it and put it on the heartbeat, and keep running.
//
// Wire conventions (docs/services.md, "Wire conventions"):
//  - Evidence of a scripted source: focal_sets = the M singletons {θ_i} in candidate order (mass 0
//    allowed) followed by Θ with μ; discount_rate 0.
//  - Evidence of a measurement source: focal_sets = the M singletons with the likelihood beliefs
//    b_j ∝ N(z; ŷ_j, σ²) of MATH.md §2 (the sensor model, computed by the scenario player with
//    belief::likelihood_beliefs); discount_rate = the source's. The fusion service adds the
//    perturbation uncertainty, the discounting and the fusion.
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
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/scenario/world.hpp"

namespace bftsmpc::service {

// --- Evidence (scenario player -> perception_fusion)

/// Encodes one evidence sample of step `step`. Error: likelihood_beliefs rejects the offsets
/// (non-finite offset, names the TP and source).
Result<msg::Evidence> encode_evidence(const scenario::EvidenceSample& sample, const scenario::Scenario& scenario,
                                      int64_t step);

/// A decoded evidence sample: scripted → masses + uncertainty; measurement → beliefs; exactly
/// the input of scenario::FusionStage::fuse_sources.
using DecodedEvidence = scenario::SourceEvidence;
/// Errors: tp_id / source_id unknown to the scenario, frame_size differing from the TP's candidate
/// count, focal sets not as the convention above, a non-finite or negative mass, a
/// discount_rate differing from the source's.
Result<DecodedEvidence> decode_evidence(const msg::Evidence& e, const scenario::Scenario& scenario);

// --- Opinion (perception_fusion -> belief, scenario player)

/// `sources` are the opinions that were fused (for the conflict field: mean pairwise degree of
/// conflict, 0 for one source).
msg::Opinion encode_opinion(const belief::Opinion& fused, int64_t step, int tp_id, double conflict,
                            uint32_t num_sources);
/// Errors: frame_size outside 1..16, a focal set outside the frame or empty, masses not a valid
/// opinion (MassFunction::create's messages).
Result<belief::Opinion> decode_opinion(const msg::Opinion& o);

// --- Risk (belief -> planner, scenario player)

msg::RiskAssessment encode_risk(const std::vector<belief::CandidateRisk>& risk, belief::RiskMethod method,
                                int64_t step, int tp_id);
/// Errors: candidate_index not 0..M-1 in order, non-finite beta/scale, `expected_candidates`
/// (if >= 0) differing from the count.
Result<std::vector<belief::CandidateRisk>> decode_risk(const msg::RiskAssessment& r, int expected_candidates = -1);

// --- Ego state and candidates (scenario player -> planner)

msg::EgoState encode_ego(const scenario::EgoState& ego, const scenario::Command& last_u, int64_t step, double time_s,
                         const scenario::Scenario& scenario);
/// Error: a non-finite state.
Result<scenario::EgoState> decode_ego(const msg::EgoState& e);

msg::CandidateTrajectories encode_candidates(const scenario::TpObservation& tp, const scenario::Scenario& scenario,
                                             int64_t step);
/// Errors: unknown tp_id, a candidate count differing from the scenario's, fewer than N+1 points,
/// non-finite numbers, a covariance that is not symmetric (beyond 1e-9 relative).
Result<scenario::TpObservation> decode_candidates(const msg::CandidateTrajectories& c,
                                                  const scenario::Scenario& scenario);

// --- Command (planner -> scenario player)

msg::ControlCommand encode_command(const planner::PlanResult& plan, int64_t step, int64_t input_step,
                                   int64_t input_source_timestamp_ns, double step_s);
/// Fills command, status, reason, solve_ms, iterations and plan of a Decision. Errors: non-finite
/// command, unknown solver_status.
Result<scenario::Decision> decode_command(const msg::ControlCommand& c);

/// planner::PlanStatus by its to_string() name. Error: unknown name.
Result<planner::PlanStatus> parse_plan_status(const std::string& name);

}  // namespace bftsmpc::service
