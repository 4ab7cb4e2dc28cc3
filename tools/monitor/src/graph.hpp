#pragma once
// The discovery graph, its QoS mismatches and the per-TP beliefs view of bftsmpc-monitor
// (docs/monitor.md). DDS-free: the graph comes in as the transport's vendor-free discovery
// snapshot (transport::Participant::discovered()), the beliefs as the msg structs.
//
// Thread-safety: BeliefTable is thread-safe (updated from middleware callbacks); the free
// functions are pure.

#include <cstdint>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bftsmpc/msg/messages.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::monitor {

// ---------------------------------------------------------------------------------------------
// QoS mismatches

/// A writer and a reader of one topic that DDS will not match because the reader requests more
/// than the writer offers (DDS "requested/offered incompatible QoS").
struct QosMismatch {
  std::string topic;
  std::string writer;  ///< endpoint_label() of the writer
  std::string reader;  ///< endpoint_label() of the reader
  /// "reliability" (reliable reader, best-effort writer), "durability" (transient-local reader,
  /// volatile writer) or "deadline" (reader's deadline shorter than the writer's, an infinite
  /// writer deadline included).
  std::string policy;
};

/// "planner[4711]/010f...00000103": participant name, pid when announced, endpoint guid.
std::string endpoint_label(const transport::DiscoveredParticipant& p, const transport::DiscoveredEndpoint& e);

/// The policies (in the order reliability, durability, deadline) for which `reader` requests
/// more than `writer` offers; empty = compatible.
std::vector<std::string> incompatible_policies(const transport::Qos& writer, const transport::Qos& reader);

/// Every incompatible (writer, reader) pair on the same topic, sorted by (topic, writer, reader,
/// policy); one entry per policy.
std::vector<QosMismatch> find_qos_mismatches(const std::vector<transport::DiscoveredParticipant>& participants);

// ---------------------------------------------------------------------------------------------
// Beliefs: the newest opinion and risk assessment per TP

struct BeliefRow {
  int32_t tp_id = 0;
  uint32_t run_id = 0;
  bool has_opinion = false;
  int64_t opinion_step = -1;
  double mu = 0, conflict = 0;
  std::vector<double> bel, pl;  ///< per candidate, as published
  bool has_risk = false;
  int64_t risk_step = -1;
  std::string method;
  std::vector<double> beta, scale;  ///< per candidate index (missing indices: NaN)
  std::vector<bool> active;         ///< per candidate index (missing: false)
};

/// Newest opinion and newest risk assessment per TP. A sample of a newer run (another run_id)
/// than the TP's current one replaces it; samples of an older step of the same run are ignored.
class BeliefTable {
 public:
  void update(const msg::Opinion& o);
  void update(const msg::RiskAssessment& r);
  /// Rows sorted by tp_id.
  std::vector<BeliefRow> rows() const;

 private:
  BeliefRow& row_for(int32_t tp_id, uint32_t run_id);  // mutex_ held
  mutable std::mutex mutex_;
  std::map<int32_t, BeliefRow> rows_;
};

// ---------------------------------------------------------------------------------------------
// Renderings (parts of the report's JSON and table)

nlohmann::ordered_json qos_to_json(const transport::Qos& qos);
/// `participants` of the --json snapshot (docs/monitor.md).
nlohmann::ordered_json participants_to_json(const std::vector<transport::DiscoveredParticipant>& participants);
nlohmann::ordered_json mismatches_to_json(const std::vector<QosMismatch>& mismatches);
nlohmann::ordered_json beliefs_to_json(const std::vector<BeliefRow>& rows);

/// Text blocks of the table, each ending with a newline.
std::string render_graph(const std::vector<transport::DiscoveredParticipant>& participants,
                         const std::vector<QosMismatch>& mismatches);
std::string render_beliefs(const std::vector<BeliefRow>& rows);

}  // namespace bftsmpc::monitor
