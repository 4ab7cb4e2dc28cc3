#include "graph.hpp"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace bftsmpc::monitor {

namespace {
using transport::Durability;
using transport::EndpointKind;
using transport::Reliability;

std::string kind_text(EndpointKind k) { return k == EndpointKind::publisher ? "writer" : "reader"; }

nlohmann::ordered_json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}
}  // namespace

std::string endpoint_label(const transport::DiscoveredParticipant& p, const transport::DiscoveredEndpoint& e) {
  return p.pid != 0 ? fmt::format("{}[{}]/{}", p.name.empty() ? "?" : p.name, p.pid, e.guid)
                    : fmt::format("{}/{}", p.name.empty() ? "?" : p.name, e.guid);
}

std::vector<std::string> incompatible_policies(const transport::Qos& writer, const transport::Qos& reader) {
  std::vector<std::string> out;
  if (reader.reliability == Reliability::reliable && writer.reliability == Reliability::best_effort)
    out.emplace_back("reliability");
  if (reader.durability == Durability::transient_local && writer.durability == Durability::volatile_)
    out.emplace_back("durability");
  // 0 = infinite. The reader's requested period must be >= the writer's offered period.
  if (reader.deadline_ns > 0 && (writer.deadline_ns == 0 || writer.deadline_ns > reader.deadline_ns))
    out.emplace_back("deadline");
  return out;
}

std::vector<QosMismatch> find_qos_mismatches(const std::vector<transport::DiscoveredParticipant>& participants) {
  struct Ref {
    const transport::DiscoveredParticipant* p;
    const transport::DiscoveredEndpoint* e;
  };
  std::map<std::string, std::pair<std::vector<Ref>, std::vector<Ref>>> by_topic;  // writers, readers
  for (const auto& p : participants)
    for (const auto& e : p.endpoints) {
      auto& slot = by_topic[e.topic];
      (e.kind == EndpointKind::publisher ? slot.first : slot.second).push_back({&p, &e});
    }
  std::vector<QosMismatch> out;
  for (const auto& [topic, ends] : by_topic)
    for (const auto& w : ends.first)
      for (const auto& r : ends.second)
        for (auto& policy : incompatible_policies(w.e->qos, r.e->qos))
          out.push_back({topic, endpoint_label(*w.p, *w.e), endpoint_label(*r.p, *r.e), std::move(policy)});
  std::sort(out.begin(), out.end(), [](const QosMismatch& a, const QosMismatch& b) {
    return std::tie(a.topic, a.writer, a.reader, a.policy) < std::tie(b.topic, b.writer, b.reader, b.policy);
  });
  return out;
}

// ---------------------------------------------------------------------------------------------

BeliefRow& BeliefTable::row_for(int32_t tp_id, uint32_t run_id) {
  auto [it, fresh] = rows_.try_emplace(tp_id);
  if (fresh || it->second.run_id != run_id) {
    it->second = BeliefRow{};
    it->second.tp_id = tp_id;
    it->second.run_id = run_id;
  }
  return it->second;
}

void BeliefTable::update(const msg::Opinion& o) {
  std::lock_guard<std::mutex> lk(mutex_);
  BeliefRow& r = row_for(o.tp_id, o.run_id);
  if (r.has_opinion && o.step < r.opinion_step) return;
  r.has_opinion = true;
  r.opinion_step = o.step;
  r.mu = o.uncertainty;
  r.conflict = o.conflict;
  r.bel = o.belief;
  r.pl = o.plausibility;
}

void BeliefTable::update(const msg::RiskAssessment& a) {
  std::lock_guard<std::mutex> lk(mutex_);
  BeliefRow& r = row_for(a.tp_id, a.run_id);
  if (r.has_risk && a.step < r.risk_step) return;
  r.has_risk = true;
  r.risk_step = a.step;
  r.method = a.method;
  size_t n = 0;
  for (const auto& c : a.candidates)
    if (c.candidate_index >= 0) n = std::max(n, static_cast<size_t>(c.candidate_index) + 1);
  r.beta.assign(n, std::numeric_limits<double>::quiet_NaN());
  r.scale.assign(n, std::numeric_limits<double>::quiet_NaN());
  r.active.assign(n, false);
  for (const auto& c : a.candidates) {
    if (c.candidate_index < 0) continue;
    const auto i = static_cast<size_t>(c.candidate_index);
    r.beta[i] = c.beta;
    r.scale[i] = c.ellipse_scale;
    r.active[i] = c.active;
  }
}

std::vector<BeliefRow> BeliefTable::rows() const {
  std::lock_guard<std::mutex> lk(mutex_);
  std::vector<BeliefRow> out;
  for (const auto& [id, r] : rows_) out.push_back(r);
  return out;
}

// ---------------------------------------------------------------------------------------------

nlohmann::ordered_json qos_to_json(const transport::Qos& qos) {
  nlohmann::ordered_json j;
  j["reliability"] = qos.reliability == Reliability::reliable ? "reliable" : "best_effort";
  j["durability"] = qos.durability == Durability::transient_local ? "transient_local" : "volatile";
  j["history"] = qos.history_depth > 0 ? nlohmann::ordered_json(qos.history_depth) : nlohmann::ordered_json(nullptr);
  j["deadline_s"] = qos.deadline_ns > 0 ? nlohmann::ordered_json(static_cast<double>(qos.deadline_ns) * 1e-9)
                                        : nlohmann::ordered_json(nullptr);
  return j;
}

nlohmann::ordered_json participants_to_json(const std::vector<transport::DiscoveredParticipant>& participants) {
  auto arr = nlohmann::ordered_json::array();
  for (const auto& p : participants) {
    nlohmann::ordered_json j;
    j["name"] = p.name;
    j["host"] = p.host;
    j["pid"] = p.pid != 0 ? nlohmann::ordered_json(p.pid) : nlohmann::ordered_json(nullptr);
    j["guid"] = p.guid;
    auto eps = nlohmann::ordered_json::array();
    for (const auto& e : p.endpoints) {
      nlohmann::ordered_json ej;
      ej["topic"] = e.topic;
      ej["kind"] = kind_text(e.kind);
      ej["type"] = e.type_name;
      ej["guid"] = e.guid;
      ej["qos"] = qos_to_json(e.qos);
      eps.push_back(std::move(ej));
    }
    j["endpoints"] = std::move(eps);
    arr.push_back(std::move(j));
  }
  return arr;
}

nlohmann::ordered_json mismatches_to_json(const std::vector<QosMismatch>& mismatches) {
  auto arr = nlohmann::ordered_json::array();
  for (const auto& m : mismatches)
    arr.push_back({{"topic", m.topic}, {"writer", m.writer}, {"reader", m.reader}, {"policy", m.policy}});
  return arr;
}

nlohmann::ordered_json beliefs_to_json(const std::vector<BeliefRow>& rows) {
  auto arr = nlohmann::ordered_json::array();
  auto doubles = [](const std::vector<double>& v) {
    auto a = nlohmann::ordered_json::array();
    for (double x : v) a.push_back(number_or_null(x));
    return a;
  };
  for (const auto& r : rows) {
    nlohmann::ordered_json j;
    j["tp_id"] = r.tp_id;
    j["run_id"] = r.run_id;
    j["step"] = r.has_opinion ? nlohmann::ordered_json(r.opinion_step) : nlohmann::ordered_json(nullptr);
    j["mu"] = r.has_opinion ? number_or_null(r.mu) : nlohmann::ordered_json(nullptr);
    j["conflict"] = r.has_opinion ? number_or_null(r.conflict) : nlohmann::ordered_json(nullptr);
    j["bel"] = doubles(r.bel);
    j["pl"] = doubles(r.pl);
    j["method"] = r.has_risk ? nlohmann::ordered_json(r.method) : nlohmann::ordered_json(nullptr);
    j["risk_step"] = r.has_risk ? nlohmann::ordered_json(r.risk_step) : nlohmann::ordered_json(nullptr);
    j["beta"] = doubles(r.beta);
    j["scale"] = doubles(r.scale);
    auto act = nlohmann::ordered_json::array();
    for (bool a : r.active) act.push_back(a);
    j["active"] = std::move(act);
    arr.push_back(std::move(j));
  }
  return arr;
}

std::string render_graph(const std::vector<transport::DiscoveredParticipant>& participants,
                         const std::vector<QosMismatch>& mismatches) {
  auto qos_text = [](const transport::Qos& q) {
    return fmt::format("{} {} {} {}", q.reliability == Reliability::reliable ? "reliable" : "best_effort",
                       q.durability == Durability::transient_local ? "transient_local" : "volatile",
                       q.history_depth > 0 ? "keep_last " + std::to_string(q.history_depth) : "history ?",
                       q.deadline_ns > 0 ? fmt::format("deadline {:.3f}s", static_cast<double>(q.deadline_ns) * 1e-9)
                                         : std::string("deadline inf"));
  };
  std::string out = fmt::format("participants (discovery): {}\n", participants.size());
  for (const auto& p : participants) {
    out += fmt::format("  {}  host {}  pid {}  {} endpoint(s)  guid {}\n", p.name.empty() ? "?" : p.name,
                       p.host.empty() ? "?" : p.host, p.pid != 0 ? std::to_string(p.pid) : std::string("?"),
                       p.endpoints.size(), p.guid);
    for (const auto& e : p.endpoints)
      out += fmt::format("    {:<6} {:<32} {}\n", kind_text(e.kind), e.topic, qos_text(e.qos));
  }
  out += fmt::format("qos mismatches: {}\n", mismatches.size());
  for (const auto& m : mismatches)
    out += fmt::format("  MISMATCH {:<11} {}  writer {}  reader {}\n", m.policy, m.topic, m.writer, m.reader);
  return out;
}

std::string render_beliefs(const std::vector<BeliefRow>& rows) {
  auto list = [](const std::vector<double>& v) {
    std::string s;
    for (double x : v) {
      if (!s.empty()) s += ' ';
      s += std::isfinite(x) ? fmt::format("{:.3f}", x) : std::string("-");
    }
    return s.empty() ? std::string("-") : s;
  };
  std::string out = fmt::format("beliefs (opinion, risk_assessment): {} TP(s)\n", rows.size());
  if (rows.empty()) return out;
  out += fmt::format("{:>5} {:>5} {:>6} {:>8}  {:<20} {:<20} {:<20} {:<20} {:<16} {}\n", "tp", "step", "mu",
                     "conflict", "bel", "pl", "beta", "scale", "active", "method");
  for (const auto& r : rows) {
    std::string active;
    for (bool a : r.active) active += a ? "1" : "0";
    out += fmt::format("{:>5} {:>5} {:>6} {:>8}  {:<20} {:<20} {:<20} {:<20} {:<16} {}\n", r.tp_id,
                       r.has_opinion ? std::to_string(r.opinion_step) : std::string("-"),
                       r.has_opinion ? fmt::format("{:.3f}", r.mu) : std::string("-"),
                       r.has_opinion ? fmt::format("{:.3f}", r.conflict) : std::string("-"), list(r.bel), list(r.pl),
                       list(r.beta), list(r.scale), active.empty() ? std::string("-") : active,
                       r.has_risk ? r.method : std::string("-"));
  }
  return out;
}

}  // namespace bftsmpc::monitor
