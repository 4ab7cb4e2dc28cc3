#pragma once
// Internal: what both backends share. Never included by services.

#include <atomic>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::transport::detail {

int64_t system_now_ns();

/// Checks topic name and QoS values; error names backend, topic and the bad value.
Status validate_endpoint(Backend backend, std::string_view topic, const Qos& qos);

/// Serialises the user-callback dispatch of one reader without ever blocking a middleware thread:
/// a notification that finds a dispatch running only sets `pending` and returns, the running
/// dispatcher picks it up. This avoids lock-order inversions with the vendor's reader mutex
/// (Fast DDS calls listeners with its reader lock held; our dispatcher calls take(), which needs it).
/// close() waits for a running user callback and guarantees none starts afterwards.
class CallbackGate {
 public:
  explicit CallbackGate(DataCallback callback) : callback_(std::move(callback)) {}
  bool enabled() const { return static_cast<bool>(callback_); }
  /// Any thread (middleware threads included): data arrived.
  void notify(ReaderImpl& reader);
  /// After the reader is fully created: enables dispatch and delivers what arrived meanwhile.
  void open(ReaderImpl& reader);
  /// Before the reader is destroyed.
  void close();

 private:
  void drain(ReaderImpl& reader);

  DataCallback callback_;
  std::atomic<bool> open_{false};
  std::atomic<bool> pending_{false};
  std::atomic<bool> draining_{false};
  std::mutex run_mutex_;
};

/// Topic -> type bookkeeping and the endpoint list of one participant (thread-safe).
class EndpointRegistry {
 public:
  /// Error if `topic` was already used in this participant with another type.
  Status claim_topic(Backend backend, std::string_view topic, msg::TypeId type);
  void add(const std::shared_ptr<EndpointState>& state);
  std::vector<EndpointStatus> snapshot() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, msg::TypeId, std::less<>> topics_;
  std::vector<std::weak_ptr<EndpointState>> endpoints_;
};

std::shared_ptr<EndpointState> make_state(EndpointKind kind, std::string_view topic, msg::TypeId type,
                                          const Qos& qos);

/// The endpoint creation both backends share: validate the name and QoS, claim the topic for the
/// type, get the backend topic, make the endpoint state, let the backend create its entity
/// (`Impl::create(topic, qos)`), register it. `Core` has `registry` and `topic(type, name)`;
/// `Impl` is constructed as Impl(core, type, topic name, state, extra...).
template <typename Base, typename Impl, typename Core, typename... Extra>
Result<std::unique_ptr<Base>> create_endpoint(Backend backend, EndpointKind kind, const std::shared_ptr<Core>& core,
                                              msg::TypeId type, std::string_view topic, const Qos& qos,
                                              Extra&&... extra) {
  if (auto v = validate_endpoint(backend, topic, qos); !v.ok()) return v.error();
  if (auto c = core->registry.claim_topic(backend, topic, type); !c.ok()) return c.error();
  auto t = core->topic(type, topic);
  if (!t.ok()) return t.error();
  auto st = make_state(kind, topic, type, qos);
  auto e = std::make_unique<Impl>(core, type, std::string(topic), st, std::forward<Extra>(extra)...);
  if (auto s = e->create(t.value(), qos); !s.ok()) return s.error();
  core->registry.add(st);
  return std::unique_ptr<Base>(std::move(e));
}

/// Sorts the endpoints of each participant by (topic, kind, guid) and the participants by guid.
void sort_discovered(std::vector<DiscoveredParticipant>& participants);

/// This process's host name and pid, for the participant USER_DATA.
std::string local_host_name();

Result<std::unique_ptr<Participant>> make_fastdds_participant(int domain_id, const ParticipantOptions& options);
Result<std::unique_ptr<Participant>> make_cyclone_participant(int domain_id, const ParticipantOptions& options);

}  // namespace bftsmpc::transport::detail
