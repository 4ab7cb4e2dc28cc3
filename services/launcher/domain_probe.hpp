#pragma once
// Is a DDS domain in use by another bftsmpc run? The launcher asks before it starts anything.
//
// How: participants on every probed domain (all created before the common observation window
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
#include <functional>
#include <memory>
#include <mutex>
#include <set>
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

/// Observes every domain in `domains` for `window` through `backend` and (best-effort) the other
/// backend, and returns one DomainUse per domain, in the order given. The window is extended once
/// by 1 s when a heartbeat writer has matched but its sample has not arrived yet. Stops early when every domain has been found busy (plus a short
/// grace so that the other run's services are all listed). Errors: a participant or subscriber
/// could not be created (names the domain and the backend's message).
Result<std::vector<DomainUse>> probe_domains(transport::Backend backend, const std::vector<int>& domains,
                                             std::chrono::milliseconds window);

/// Watches the run's own domain while it runs: a live heartbeat from a process that is not one
/// of ours means another run is on the domain too (its launcher probed in the same window, or
/// discovery was slower than the window: measured up to ~1.8 s under load, see docs/services.md).
/// Thread-safety: allow_pid() from any thread; on_conflict runs once, on a backend thread, and
/// must return quickly (it must not block the middleware).
class DomainGuard {
 public:
  /// Errors: the participant or the subscriber could not be created.
  static Result<std::unique_ptr<DomainGuard>> start(transport::Backend backend, int domain,
                                                    std::function<void(const DomainUse&)> on_conflict);
  ~DomainGuard();
  /// Heartbeats from this pid, or from a descendant of it (/proc), are ours.
  void allow_pid(uint32_t pid);

 private:
  DomainGuard() = default;
  void on_heartbeat(const msg::Heartbeat& h);

  int domain_ = 0;
  std::function<void(const DomainUse&)> on_conflict_;
  std::mutex mutex_;
  std::set<uint32_t> allowed_;
  bool fired_ = false;
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Subscriber<msg::Heartbeat>> subscriber_;
};

/// "run 77 (fusion pid 12 idle, planner pid 13 running at step 5)"; several runs joined by "; ".
std::string describe_use(const DomainUse& use);

}  // namespace bftsmpc::launcher
