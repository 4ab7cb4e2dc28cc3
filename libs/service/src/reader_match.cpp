#include "bftsmpc/service/reader_match.hpp"

#include <algorithm>

namespace bftsmpc::service {

std::map<std::string, int64_t> matched_readers_by_topic(const std::vector<transport::EndpointStatus>& own) {
  std::map<std::string, int64_t> out;
  for (const auto& e : own) {
    if (e.kind != transport::EndpointKind::publisher) continue;
    auto [it, inserted] = out.try_emplace(e.topic, e.matched);
    if (!inserted) it->second = std::min<int64_t>(it->second, e.matched);
  }
  return out;
}

std::map<std::string, int64_t> readers_by_topic(const std::vector<transport::DiscoveredParticipant>& graph,
                                                const std::vector<transport::EndpointStatus>& own) {
  std::map<std::string, int64_t> out;
  for (const auto& p : graph)
    for (const auto& e : p.endpoints)
      if (e.kind == transport::EndpointKind::subscriber) ++out[e.topic];
  for (const auto& e : own)
    if (e.kind == transport::EndpointKind::subscriber) ++out[e.topic];
  return out;
}

std::optional<WriterMatches> writer_matches_of(const msg::Heartbeat& heartbeat, std::string who) {
  WriterMatches w{std::move(who), {}};
  for (const auto& c : heartbeat.counters)
    if (std::string_view(c.name).substr(0, kMatchedReadersPrefix.size()) == kMatchedReadersPrefix)
      w.matched[c.name.substr(kMatchedReadersPrefix.size())] = c.value;
  if (w.matched.empty()) return std::nullopt;
  return w;
}

std::vector<std::string> unmatched_readers(const std::map<std::string, int64_t>& readers,
                                           const std::vector<WriterMatches>& writers) {
  std::vector<std::string> out;
  for (const auto& w : writers)
    for (const auto& [topic, matched] : w.matched) {
      const auto it = readers.find(topic);
      const int64_t want = it == readers.end() ? 0 : it->second;
      if (matched < want)
        out.push_back(w.who + ": " + topic + " " + std::to_string(matched) + " of " + std::to_string(want) + " readers");
    }
  return out;
}

std::vector<std::string> unmatched_readers_on_domain(const transport::Participant& self, std::string self_name,
                                                     std::vector<WriterMatches> others) {
  auto graph = self.discovered();
  if (!graph) return {};
  const auto own = self.endpoints();
  others.insert(others.begin(), WriterMatches{std::move(self_name), matched_readers_by_topic(own)});
  return unmatched_readers(readers_by_topic(*graph, own), others);
}

}  // namespace bftsmpc::service
