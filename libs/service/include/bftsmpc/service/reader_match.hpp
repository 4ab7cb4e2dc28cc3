#pragma once
// Whether the writers of a run have matched every reader on the domain (docs/services.md,
// "Start-up"). A recorder or monitor that joined the domain before a run must receive the run
// from its first sample, but Fast DDS makes a participant known to a newcomer only at its next
// announcement: a stage that starts after the recorder may write its first samples before it has
// matched the recorder's readers, and a keyed_latest writer then hands over only the newest
// sample per key. So every process announces, in its heartbeat, how many readers its writers have
// matched per topic (counters "matched_readers:<topic>"), and the scenario player starts a run
// only when each of these counts, and its own, reaches the number of readers of that topic it
// sees on the domain (bounded: a reader that can never match delays the start by at most
// kReaderMatchWait, with a warning naming it).
//
// Thread-safety: values only.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bftsmpc/msg/messages.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

inline constexpr std::string_view kMatchedReadersPrefix = "matched_readers:";
/// How long the player waits, once every stage is ready, for the last readers to be matched.
inline constexpr std::chrono::milliseconds kReaderMatchWait{5000};

/// Readers matched per topic by the publishers among `own` (the fewest where several publish one
/// topic). Subscribers are ignored.
std::map<std::string, int64_t> matched_readers_by_topic(const std::vector<transport::EndpointStatus>& own);

/// Readers per topic on the domain as one participant sees it: the subscribers of `graph` (the
/// other participants) plus its own subscribers among `own`.
std::map<std::string, int64_t> readers_by_topic(const std::vector<transport::DiscoveredParticipant>& graph,
                                                const std::vector<transport::EndpointStatus>& own);

/// One process's writers: who they are (for messages) and the readers they match per topic.
struct WriterMatches {
  std::string who;
  std::map<std::string, int64_t> matched;
};

/// The "matched_readers:" counters of a heartbeat; nullopt when it has none (a build that does
/// not announce them: not checked).
std::optional<WriterMatches> writer_matches_of(const msg::Heartbeat& heartbeat, std::string who);

/// "belief: bftsmpc/risk_assessment 2 of 3 readers", one per (writer, topic) with fewer readers
/// matched than `readers` counts on the domain; empty when every reader is matched.
std::vector<std::string> unmatched_readers(const std::map<std::string, int64_t>& readers,
                                           const std::vector<WriterMatches>& writers);

/// The same, as `self` sees the domain now: its own writers (named `self_name`) and `others` (the
/// writer matches announced in the heartbeats of the run's processes) against every reader it
/// has discovered. Empty when there is no discovery data (nothing to wait for).
std::vector<std::string> unmatched_readers_on_domain(const transport::Participant& self, std::string self_name,
                                                     std::vector<WriterMatches> others);

}  // namespace bftsmpc::service
