#pragma once
// Is a DDS domain in use by another bftsmpc run? The launcher asks before it starts anything.
//
// How: one participant per probed domain (all created before the common observation window
// starts, so probing N domains costs about one window, not N), each with a `bftsmpc/heartbeat`
// subscriber. Heartbeats are keyed_latest (reliable, transient-local, newest per service), so a
// reader that joins gets every live service's newest heartbeat as soon as discovery matches it,
// and then one every heartbeat period (0.5 s for launcher-started services).
//
// A domain is busy when it carries a heartbeat that is
//   - not in state "stopped" (a service that has said goodbye does not count), and
//   - at most kStaleHeartbeatS old (source_timestamp_ns against this host's clock): a process that
//     was killed leaves its last heartbeat with the other participants until its DDS lease
//     expires (~10-20 s); such a heartbeat is not refreshed and ages out.
//
// Limits: only bftsmpc services are seen (anything else on the domain publishes no heartbeat);
// two launchers that probe the same free domain within the same window both find it free.
//
// Thread-safety: probe_domains() may be called from any thread; it blocks for about `window`.

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::launcher {

/// Heartbeats older than this (s) are ignored.
inline constexpr double kStaleHeartbeatS = 5.0;

/// One live service seen on a domain (the fields of its newest heartbeat).
struct LiveService {
  std::string service_name;
  std::string state;
  std::string transport;
  uint32_t pid = 0;
  int64_t run_id = 0;  ///< counter "run_id", 0 if the service has none
  int64_t step = -1;
};

struct DomainUse {
  int domain = 0;
  std::vector<LiveService> services;  ///< sorted by service name; empty: free
  bool busy() const { return !services.empty(); }
};

/// Observes every domain in `domains` for `window` on `backend` and returns one DomainUse per
/// domain, in the order given. Stops early when every domain has been found busy (plus a short
/// grace so that the other run's services are all listed). Errors: a participant or subscriber
/// could not be created (names the domain and the backend's message).
Result<std::vector<DomainUse>> probe_domains(transport::Backend backend, const std::vector<int>& domains,
                                             std::chrono::milliseconds window);

/// "run 77 (fusion pid 12 idle, planner pid 13 running at step 5)"; several runs joined by "; ".
std::string describe_use(const DomainUse& use);

}  // namespace bftsmpc::launcher
