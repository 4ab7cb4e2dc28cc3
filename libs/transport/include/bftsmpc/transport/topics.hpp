#pragma once
// The topics of the system: one name, one type and one QoS profile each. Publishers and
// subscribers of a topic must use the spec below (same profile on both sides), so that Fast DDS
// and Cyclone DDS endpoints of any service match. docs/topics.md describes each topic: key, QoS,
// who publishes and who subscribes, fields with units.
//
// Why everything in the lockstep pipeline is RELIABLE (and TRANSIENT_LOCAL, see QosProfile): a
// lost sample would stall a lockstep step until its timeout and make a DDS run differ from the
// in-process run. Consequence: a service that (re)joins late first receives recent history (up to
// 32 samples per instance on `reliable` topics, the newest per key on the others): ignore samples
// whose step/run_id is not the current one. Every per-run type carries `run_id` as a key, so two
// runs on one domain are separate instances and never overwrite each other's history. state_stream is for consumers that tolerate losses
// (monitors, visualisation): a best-effort volatile reader matches a reliable writer.

#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::topics {

using transport::QosProfile;
using transport::Topic;

/// Scenario player -> all: the tick of step k (lockstep barrier). Unkeyed.
inline constexpr Topic<msg::ScenarioStep> scenario_step{"bftsmpc/scenario_step", QosProfile::reliable};
/// Scenario player -> stage services: the run specification (a run starts with it). Key run_id,
/// latched (the newest per run).
inline constexpr Topic<msg::RunSpec> run_spec{"bftsmpc/run_spec", QosProfile::keyed_latest};
/// Scenario player -> stage services: the end of a run (stop) or of the services (shutdown). Key
/// run_id, latched.
inline constexpr Topic<msg::RunControl> run_control{"bftsmpc/run_control", QosProfile::latched_command};
/// Scenario player -> launcher: the metrics of the finished run. Key run_id, latched.
inline constexpr Topic<msg::RunSummary> run_summary{"bftsmpc/run_summary", QosProfile::latched_command};

/// Scenario player -> planner: EV state after step k, one per EV. Key (run_id, ev_id).
inline constexpr Topic<msg::EgoState> ego_state{"bftsmpc/ego_state", QosProfile::reliable};
/// Scenario player -> perception_fusion: what each source sees of each TP. Key (tp_id, source_id).
inline constexpr Topic<msg::TpObservation> tp_observation{"bftsmpc/tp_observation", QosProfile::reliable};
/// Scenario player -> perception_fusion, belief (for M), planner: candidates per TP. Key tp_id.
inline constexpr Topic<msg::CandidateTrajectories> candidate_trajectories{"bftsmpc/candidate_trajectories",
                                                                          QosProfile::keyed_latest};
/// Scenario player (scripted sources) or perception_fusion -> perception_fusion: per-source mass
/// functions. Key (tp_id, source_id).
inline constexpr Topic<msg::Evidence> evidence{"bftsmpc/evidence", QosProfile::keyed_latest};
/// perception_fusion -> belief: fused opinion per TP. Key tp_id.
inline constexpr Topic<msg::Opinion> opinion{"bftsmpc/opinion", QosProfile::keyed_latest};
/// belief -> planner: per-candidate risk parameters per TP. Key tp_id.
inline constexpr Topic<msg::RiskAssessment> risk_assessment{"bftsmpc/risk_assessment", QosProfile::keyed_latest};
/// planner -> scenario player: the command for step k. Key (run_id, ev_id), latched (the newest per
/// run and EV).
inline constexpr Topic<msg::ControlCommand> control_command{"bftsmpc/control_command",
                                                            QosProfile::latched_command};
/// every service -> monitor/launcher: heartbeat and diagnostics. Key (service_name, pid).
inline constexpr Topic<msg::Heartbeat> heartbeat{"bftsmpc/heartbeat", QosProfile::keyed_latest};

}  // namespace bftsmpc::topics
