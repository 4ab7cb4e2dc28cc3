#pragma once
// bftsmpc transport: typed DDS publishers/subscribers behind one vendor-free interface.
//
// Services include this header (and bftsmpc/transport/topics.hpp) only: no Fast DDS or Cyclone
// DDS header, type or return code ever appears here. Two backends sit behind it, chosen at run
// time: "fastdds" (eProsima Fast DDS 2.9, the default) and "cyclonedds" (Eclipse Cyclone DDS 0.10,
// C API). Both speak the same wire types (idl/bftsmpc_wire.idl, @final, XCDR1) and interoperate.
//
// Message types are the plain structs of bftsmpc/msg/messages.hpp, generated from the IDL by the
// build (idl/gen_msg.py): bftsmpc::msg::EgoState etc., with the same field names as the IDL.
//
// Typical use:
//   auto backend = bftsmpc::transport::resolve_backend(cli_transport_option);   // option > env > fastdds
//   auto part = bftsmpc::transport::make_participant(*backend, domain_id, {.name = "planner"});
//   auto pub = (*part)->create_publisher(bftsmpc::topics::control_command);
//   auto sub = (*part)->create_subscriber(bftsmpc::topics::ego_state,
//                                         [](const bftsmpc::msg::EgoState& s, const SampleInfo&) {...});
//
// Thread-safety: Participant, Publisher<T> and Subscriber<T> methods may be called from any thread
// concurrently. Callbacks run on a backend thread (see Subscriber<T>). Destroy publishers and
// subscribers before or after their participant, in any order (they share ownership of it).
//
// Errors: every expected failure comes back as bftsmpc::Error whose message names the backend,
// the topic and the offending value; vendor return codes are translated into that message.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/msg/messages.hpp"

namespace bftsmpc::transport {

// ---------------------------------------------------------------------------------------------
// Backends

enum class Backend { fastdds, cyclonedds };

/// "fastdds" or "cyclonedds".
std::string_view to_string(Backend backend);

/// The names make_participant() accepts, in order: {"fastdds", "cyclonedds"}.
std::vector<std::string> available_backends();

/// Parses a backend name. Error: unknown name; the message lists the available backends, e.g.
/// "unknown transport backend 'zenoh' (available: fastdds, cyclonedds)".
Result<Backend> parse_backend(std::string_view name);

/// Name of the environment variable that selects the backend: "BFTSMPC_TRANSPORT".
inline constexpr const char* kBackendEnvVar = "BFTSMPC_TRANSPORT";

/// Resolves the backend with the precedence command-line option > $BFTSMPC_TRANSPORT > fastdds.
/// An empty option or an empty/unset variable counts as not given. Error: the chosen name is
/// unknown (the message says where it came from and lists the available backends).
Result<Backend> resolve_backend(const std::optional<std::string>& cli_option);

/// Same, with the environment value passed in (for tests): env_value = nullptr means unset.
Result<Backend> resolve_backend(const std::optional<std::string>& cli_option, const char* env_value);

// ---------------------------------------------------------------------------------------------
// QoS

enum class Reliability { best_effort, reliable };
enum class Durability { volatile_, transient_local };

/// The QoS used for one topic endpoint. History is always KEEP_LAST(history_depth) per instance
/// (per key value for keyed types).
/// A default-constructed Qos equals qos_of(QosProfile::reliable).
struct Qos {
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::transient_local;
  /// Samples kept per instance, 1..10000. In a discovered endpoint (DiscoveredEndpoint) 0 means
  /// "not announced": DDS discovery carries no HISTORY for Fast DDS endpoints; a writer's depth is
  /// then taken from its DURABILITY_SERVICE (announced by transient-local writers).
  int32_t history_depth = 32;
  /// DEADLINE period in ns; 0 = infinite (the DDS default, what every canonical topic uses).
  /// A reader requesting a finite deadline does not match a writer offering a longer one.
  int64_t deadline_ns = 0;

  bool operator==(const Qos&) const = default;
};

/// Named QoS profiles. A writer and a reader match only with compatible QoS: use the same profile
/// on both sides (a best-effort reader does match a reliable writer; the reverse does not).
enum class QosProfile {
  /// BEST_EFFORT, VOLATILE, KEEP_LAST 4: high-rate state, newest wins, losses tolerated.
  state_stream,
  /// RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 32: every sample matters (e.g. lockstep inputs).
  /// Transient-local on purpose: a Cyclone 0.10 *volatile* reader drops a DATA from a Fast DDS
  /// writer that arrives before the writer's first HEARTBEAT (the first sample written right
  /// after discovery; 3 of 88 fresh Fast DDS -> Cyclone matches here, 0 of 275 with this;
  /// known issue ros2/rmw_cyclonedds#367); a transient-local reader re-requests it. Consequence: a reader
  /// that joins late receives up to the 32 newest samples per instance; filter on `step`.
  reliable,
  /// RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1: the last command is kept and delivered to late joiners.
  latched_command,
  /// RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per key: the newest sample per instance (key value),
  /// late joiners get the newest sample of every instance.
  keyed_latest,
};

/// "state_stream", "reliable", "latched_command", "keyed_latest".
std::string_view to_string(QosProfile profile);
/// Parses a profile name. Error: unknown name (the message lists the profiles).
Result<QosProfile> parse_qos_profile(std::string_view name);
/// The QoS of a profile (the values documented on QosProfile).
Qos qos_of(QosProfile profile);

// ---------------------------------------------------------------------------------------------
// Participant options and endpoint status

/// Fast DDS transports: builtin = shared memory between Fast DDS processes on one host plus UDPv4
/// (the Fast DDS default); udp_only = UDPv4 only. Ignored by the Cyclone backend (Cyclone is
/// configured through $CYCLONEDDS_URI).
enum class FastddsTransport { builtin, udp_only };

/// DDS Security (OMG DDS-Security 1.1 builtin plugins: PKI-DH authentication, Access-Permissions
/// with a signed governance and a signed permissions document, AES-GCM-GMAC encryption), on both
/// backends. Every member is the path of an existing file; docs/security.md shows how
/// scripts/make_security.sh makes them.
struct SecurityFiles {
  std::string identity_ca;           ///< CA certificate (PEM) that signed every identity
  std::string identity_certificate;  ///< this participant's certificate (PEM), signed by identity_ca
  std::string private_key;           ///< its private key (PEM)
  std::string permissions_ca;        ///< CA certificate that signed governance and permissions
  std::string governance;            ///< S/MIME-signed governance document
  std::string permissions;           ///< S/MIME-signed permissions document (one grant per subject)

  bool operator==(const SecurityFiles&) const = default;
};

/// The files of `identity` in a directory laid out by scripts/make_security.sh: ca_cert.pem
/// (identity and permissions CA), IDENTITY_cert.pem, IDENTITY_key.pem, governance.smime,
/// permissions.smime. Nothing is checked here (check_security_files does).
SecurityFiles security_files_in(const std::string& dir, std::string_view identity);

/// Ok if `path` names an existing, readable regular file; else "ROLE 'PATH' does not exist" (or
/// "is empty", "is not a regular file", "cannot be read").
Status check_security_file(std::string_view role, const std::string& path);

/// Ok if every file exists and is a readable regular file; otherwise the error names each
/// missing or unreadable one with its role, e.g. "security: private_key '/x/planner_key.pem' does
/// not exist".
Status check_security_files(const SecurityFiles& files);

struct ParticipantOptions {
  /// Participant name shown in discovery (Fast DDS); any text.
  std::string name = "bftsmpc";
  FastddsTransport fastdds_transport = FastddsTransport::builtin;
  /// How often the participant re-announces itself (SPDP), if not the middleware's default.
  /// Fast DDS re-announces every 3 s and does not answer a new participant's announcement, so a
  /// participant that starts after this one learns of it only at its next announcement: an
  /// observer that joins first (recorder, monitor) and must match what starts later sets
  /// 100 ms. Cyclone DDS answers a new participant's announcement at once; it ignores this.
  std::optional<std::chrono::milliseconds> announce_period = std::nullopt;
  /// DDS Security files; nullopt = an unsecured participant. A secured participant talks only to
  /// participants authenticated by the same CA, with what the permissions grant its certificate's
  /// subject (a writer or reader on a topic it may not use is refused at creation with an error
  /// naming the topic). Fast DDS data-sharing delivery is switched off for it (incompatible with
  /// security).
  std::optional<SecurityFiles> security = std::nullopt;
};

/// ParticipantOptions::announce_period of the observers (recorder, monitor).
inline constexpr std::chrono::milliseconds kObserverAnnouncePeriod{100};

/// Lowest and highest accepted domain id (DDS_NOTES: keep ids in 0..101 so the RTPS port
/// numbers stay valid for many participants per host).
inline constexpr int kMinDomainId = 0;
inline constexpr int kMaxDomainId = 101;

/// What one sample carries besides its data.
struct SampleInfo {
  /// DDS source timestamp set by the writer's middleware (UNIX epoch, ns).
  int64_t dds_source_timestamp_ns = 0;
  /// When take()/read() returned the sample (SystemClock, UNIX epoch, ns).
  int64_t reception_timestamp_ns = 0;
  /// GUID of the writer that wrote the sample, as guid_text() prints it ("" if the backend could
  /// not tell). The same text as DiscoveredEndpoint::guid of that writer.
  std::string writer_guid;
};

template <typename T>
struct Sample {
  T data;
  SampleInfo info;
};

enum class EndpointKind { publisher, subscriber };

/// Counters and match state of one local endpoint (cheap snapshot; for monitors/diagnostics).
struct EndpointStatus {
  EndpointKind kind = EndpointKind::publisher;
  std::string topic;
  /// DDS type name, e.g. "bftsmpc::wire::EgoState".
  std::string type_name;
  Qos qos;
  /// Remote (or local) endpoints currently matched.
  int32_t matched = 0;
  /// Publisher: samples written OK. Subscriber: valid samples delivered to the user.
  uint64_t samples = 0;
  /// Publisher: failed writes. Subscriber: samples lost as reported by DDS (best effort gaps,
  /// history overflow is not a loss in DDS terms).
  uint64_t lost_or_failed = 0;
  /// Subscriber with a callback: exceptions thrown by the callback (caught, never reach DDS).
  uint64_t callback_errors = 0;
  /// Last callback exception message, empty if none.
  std::string last_callback_error;
};

// ---------------------------------------------------------------------------------------------
// Discovery: the other participants of the domain and their endpoints, from the builtin
// discovery topics (Fast DDS: DomainParticipantListener; Cyclone DDS: DCPSParticipant,
// DCPSPublication, DCPSSubscription). Vendor-free: GUIDs are text, QoS is the Qos above.

/// A GUID (12-byte prefix + 4-byte entity id) as 32 lower-case hex digits, "prefix.entity":
/// "010f3a2b0c1d4e5f60718293.00000103".
std::string guid_text(const unsigned char (&bytes)[16]);

/// One reader or writer of another participant, as announced in discovery.
struct DiscoveredEndpoint {
  std::string guid;              ///< guid_text() of the endpoint
  std::string participant_guid;  ///< guid_text() of its participant (entity id 000001c1)
  EndpointKind kind = EndpointKind::publisher;
  std::string topic;
  std::string type_name;
  Qos qos;  ///< history_depth 0 = not announced (see Qos)
};

/// One participant of the domain other than the asking one. bftsmpc participants announce
/// "name=...;host=...;pid=..." in their USER_DATA; for others, name is what the vendor announced
/// (Fast DDS's participant name) and host/pid are empty/0.
struct DiscoveredParticipant {
  std::string guid;
  std::string name;
  std::string host;
  uint32_t pid = 0;
  std::vector<DiscoveredEndpoint> endpoints;  ///< sorted by (topic, kind, guid)
};

/// The USER_DATA text a bftsmpc participant announces, and its parser (tolerant: unknown or
/// malformed fields are ignored, so any participant's user data can be fed to it).
std::string participant_user_data(std::string_view name, std::string_view host, uint32_t pid);
void parse_participant_user_data(std::string_view text, DiscoveredParticipant& into);

// ---------------------------------------------------------------------------------------------
// Implementation interface (backends implement it; services never use it directly)

namespace detail {

/// State shared by an endpoint and the backend threads that notify it.
struct EndpointState {
  mutable std::mutex mutex;
  std::condition_variable changed;  ///< notified on data arrival and match changes
  EndpointStatus status;            ///< guarded by mutex
  uint64_t data_events = 0;         ///< guarded by mutex; bumped on data arrival and match changes

  void bump_data();
  void set_matched(int32_t current);
  void add_lost(uint64_t n);
  void record_callback_error(const std::string& what);
};

/// Receives converted samples from a backend reader.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  /// Returns storage for the next plain sample (a default-constructed msg type of the reader).
  virtual void* next(const SampleInfo& info) = 0;
};

class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  /// sample points to the plain msg type the writer was created for.
  virtual Status write(const void* sample) = 0;
  /// Unregisters the instance of the sample's key (the other fields are ignored).
  virtual Status unregister_instance(const void* sample) = 0;
  virtual std::shared_ptr<EndpointState> state() const = 0;
  /// Waits until every matched reliable reader has acknowledged every sample written; false at the deadline.
  virtual bool wait_for_acknowledgments(std::chrono::milliseconds timeout) = 0;
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  /// Converts up to max_samples valid samples into sink; take removes them, read leaves them in
  /// the reader cache (read again by the next read). Returns the number delivered.
  virtual Result<size_t> fetch(size_t max_samples, bool take, SampleSink& sink) = 0;
  virtual std::shared_ptr<EndpointState> state() const = 0;
};

/// Called on a backend thread when data is available, with the reader to fetch from. The backend
/// serialises calls per reader, catches every exception (counted as a callback error) and never
/// calls it after the reader impl is destroyed.
using DataCallback = std::function<void(ReaderImpl&)>;

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// Typed endpoints

/// Waits until pred() holds or the deadline passes, re-checking whenever `state` changes (and at
/// least every poll). Returns pred()'s final value. For tests and start-up synchronisation.
bool wait_until(const std::function<bool()>& pred, std::chrono::steady_clock::time_point deadline,
                const std::shared_ptr<detail::EndpointState>& state = nullptr,
                std::chrono::milliseconds poll = std::chrono::milliseconds(5));

namespace detail {
inline EndpointStatus snapshot(const EndpointState& st) {
  std::lock_guard<std::mutex> lk(st.mutex);
  return st.status;
}
/// Waits until the endpoint has at least n matches; false at the deadline.
inline bool wait_for_matched(const std::shared_ptr<EndpointState>& st, int32_t n, std::chrono::milliseconds timeout) {
  return wait_until([&] { return snapshot(*st).matched >= n; }, std::chrono::steady_clock::now() + timeout, st);
}
}  // namespace detail

/// Writes samples of one topic. Thread-safe.
template <typename T>
class Publisher {
 public:
  explicit Publisher(std::unique_ptr<detail::WriterImpl> impl) : impl_(std::move(impl)) {}

  /// Publishes one sample. A volatile reader only receives samples written after it has matched;
  /// transient-local readers also get the writer's history (see QosProfile).
  /// Error: the backend refused it (e.g. a reliable write timed out with a
  /// full history); the message names topic and cause. Never throws for DDS failures.
  Status write(const T& sample) { return impl_->write(&sample); }

  /// Unregisters the instance of `key_sample`'s key fields (the rest is ignored): the writer stops
  /// keeping it for late-joining transient-local readers and frees its slot (Fast DDS: 4 096
  /// instances per writer). Readers receive an unregister notification, which Subscriber drops.
  /// For the instances of a finished run (service/run_publisher.hpp). Error: the backend refused
  /// (e.g. an instance never written); the message names topic and cause.
  Status unregister_instance(const T& key_sample) { return impl_->unregister_instance(&key_sample); }

  /// Currently matched readers.
  int32_t matched_count() const { return status().matched; }
  /// Waits until at least n readers are matched; false at the deadline.
  bool wait_for_matched(int32_t n, std::chrono::milliseconds timeout) const {
    return detail::wait_for_matched(impl_->state(), n, timeout);
  }
  EndpointStatus status() const { return detail::snapshot(*impl_->state()); }
  /// Waits until every matched reliable reader has acknowledged every sample written so far
  /// (before destroying a writer whose last samples must arrive); false at the deadline.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) { return impl_->wait_for_acknowledgments(timeout); }

 private:
  std::unique_ptr<detail::WriterImpl> impl_;
};

/// Reads samples of one topic. Only valid samples are returned (dispose/unregister notifications
/// are dropped). Thread-safe.
///
/// Two modes, fixed at creation:
/// - polling (no callback): call take()/read(), or the wait_* helpers;
/// - callback: the callback runs on a backend (middleware) thread for every sample, in arrival
///   order per writer; the samples are taken for it, so take()/read() return nothing new. When
///   writer and reader are in the same process and backend, the middleware may deliver
///   synchronously: the callback then runs inside Publisher::write() on the writer's thread
///   (so never hold a lock in the writer that the callback takes). Keep the
///   callback short (enqueue and return, Autoware style): it blocks the middleware's receive
///   thread. An exception thrown by it is caught, counted in status().callback_errors and never
///   reaches the vendor's thread. The callback may call write() on any publisher. It is never
///   called after the Subscriber has been destroyed (the destructor waits for a running call).
///   Calls are serialised per subscriber. Samples that arrived while create_subscriber() was
///   still running (e.g. transient-local history) are delivered once on the creating thread.
template <typename T>
class Subscriber {
 public:
  using Callback = std::function<void(const T&, const SampleInfo&)>;

  explicit Subscriber(std::unique_ptr<detail::ReaderImpl> impl) : impl_(std::move(impl)) {}

  /// Takes (removes) up to max_samples samples, oldest first. Error: backend failure (message).
  Result<std::vector<Sample<T>>> take(size_t max_samples = std::numeric_limits<size_t>::max()) {
    return fetch(max_samples, true);
  }
  /// Like take() but leaves the samples in the reader's cache (KEEP_LAST history still applies).
  Result<std::vector<Sample<T>>> read(size_t max_samples = std::numeric_limits<size_t>::max()) {
    return fetch(max_samples, false);
  }

  /// Takes samples until `count` have been collected (in total, including earlier ones in `out`)
  /// or the timeout passes. Returns true if count was reached. Polling mode only.
  bool wait_for_samples(std::vector<Sample<T>>& out, size_t count, std::chrono::milliseconds timeout) {
    auto st = impl_->state();
    return wait_until(
        [&] {
          auto r = take();
          if (r.ok())
            for (auto& s : r.value()) out.push_back(std::move(s));
          return out.size() >= count;
        },
        std::chrono::steady_clock::now() + timeout, st);
  }

  /// Currently matched writers.
  int32_t matched_count() const { return status().matched; }
  /// Waits until at least n writers are matched; false at the deadline.
  bool wait_for_matched(int32_t n, std::chrono::milliseconds timeout) const {
    return detail::wait_for_matched(impl_->state(), n, timeout);
  }
  EndpointStatus status() const { return detail::snapshot(*impl_->state()); }

  /// The backend callback of callback mode: takes every available sample and hands each to cb;
  /// an exception from cb is caught and counted, the remaining samples are still delivered.
  static detail::DataCallback make_dispatch(Callback cb) {
    return [cb = std::move(cb)](detail::ReaderImpl& reader) {
      std::vector<Sample<T>> samples;
      VectorSink sink(samples);
      auto r = reader.fetch(std::numeric_limits<size_t>::max(), true, sink);
      if (!r.ok()) {
        reader.state()->record_callback_error("take failed: " + r.error().message);
        return;
      }
      for (auto& s : samples) {
        try {
          cb(s.data, s.info);
        } catch (const std::exception& e) {
          reader.state()->record_callback_error(e.what());
        } catch (...) {
          reader.state()->record_callback_error("unknown exception");
        }
      }
    };
  }

 private:
  class VectorSink final : public detail::SampleSink {
   public:
    explicit VectorSink(std::vector<Sample<T>>& v) : v_(v) {}
    void* next(const SampleInfo& info) override {
      v_.push_back(Sample<T>{T{}, info});
      return &v_.back().data;
    }

   private:
    std::vector<Sample<T>>& v_;
  };

  Result<std::vector<Sample<T>>> fetch(size_t max_samples, bool take) {
    std::vector<Sample<T>> out;
    VectorSink sink(out);
    auto r = impl_->fetch(max_samples, take, sink);
    if (!r.ok()) return r.error();
    return out;
  }

  std::unique_ptr<detail::ReaderImpl> impl_;
};

// ---------------------------------------------------------------------------------------------
// Topics

/// A topic: its name and the QoS profile every endpoint of it uses (bftsmpc/transport/topics.hpp
/// defines the system's topics).
template <typename T>
struct Topic {
  using value_type = T;
  std::string_view name;
  QosProfile profile;
};

// ---------------------------------------------------------------------------------------------
// Participant

/// One DDS domain participant of one backend. Create with make_participant().
class Participant {
 public:
  virtual ~Participant() = default;
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  virtual Backend backend() const = 0;
  virtual int domain_id() const = 0;

  /// Creates a publisher of T on `topic_name` with `qos`. Errors: empty or invalid topic name
  /// (letters, digits, '_' and '/' only), qos.history_depth outside 1..10000, the topic already
  /// exists in this participant with another type, or a backend failure (message).
  template <typename T>
  Result<std::unique_ptr<Publisher<T>>> create_publisher(std::string_view topic_name, const Qos& qos) {
    auto w = create_writer(msg::TypeTraits<T>::id, topic_name, qos);
    if (!w.ok()) return w.error();
    return std::make_unique<Publisher<T>>(std::move(w.value()));
  }
  template <typename T>
  Result<std::unique_ptr<Publisher<T>>> create_publisher(const Topic<T>& topic) {
    return create_publisher<T>(topic.name, qos_of(topic.profile));
  }

  /// Creates a subscriber of T on `topic_name` with `qos`, in polling mode (no callback) or in
  /// callback mode (see Subscriber<T>). Errors: as create_publisher().
  template <typename T>
  Result<std::unique_ptr<Subscriber<T>>> create_subscriber(std::string_view topic_name, const Qos& qos,
                                                           typename Subscriber<T>::Callback callback = {}) {
    detail::DataCallback on_data;
    if (callback) on_data = Subscriber<T>::make_dispatch(std::move(callback));
    auto r = create_reader(msg::TypeTraits<T>::id, topic_name, qos, std::move(on_data));
    if (!r.ok()) return r.error();
    return std::make_unique<Subscriber<T>>(std::move(r.value()));
  }
  template <typename T>
  Result<std::unique_ptr<Subscriber<T>>> create_subscriber(const Topic<T>& topic,
                                                           typename Subscriber<T>::Callback callback = {}) {
    return create_subscriber<T>(topic.name, qos_of(topic.profile), std::move(callback));
  }

  /// Snapshot of every live endpoint of this participant (for monitors and heartbeats).
  virtual std::vector<EndpointStatus> endpoints() const = 0;

  /// Snapshot of the other participants discovered on the domain and their endpoints, sorted by
  /// guid. A participant disappears when it leaves or its lease expires (Fast DDS 20 s by
  /// default, Cyclone 10 s). Discovery is asynchronous: a new participant takes from a few ms to
  /// about a second to appear. Error: the backend could not read its discovery data (message).
  virtual Result<std::vector<DiscoveredParticipant>> discovered() const = 0;

  /// Implementation hooks (backends).
  virtual Result<std::unique_ptr<detail::WriterImpl>> create_writer(msg::TypeId type, std::string_view topic,
                                                                    const Qos& qos) = 0;
  virtual Result<std::unique_ptr<detail::ReaderImpl>> create_reader(msg::TypeId type, std::string_view topic,
                                                                    const Qos& qos,
                                                                    detail::DataCallback on_data) = 0;


 protected:
  Participant() = default;
};

/// Creates a participant of `backend` in DDS domain `domain_id`. A Fast DDS participant that uses
/// shared memory takes the lowest participant id whose shared-memory ports have no reader lock
/// file (never a port that a killed process left, which the other processes' Fast DDS would keep
/// writing into for its dead reader; docs/services.md, "Shared memory after a kill"), unless a
/// Fast DDS XML profile sets the id. Errors: domain id outside
/// kMinDomainId..kMaxDomainId (names the value), a security file missing (check_security_files),
/// or the middleware failed to create the participant (message from the backend; with security
/// also a certificate or signed document it refused).
Result<std::unique_ptr<Participant>> make_participant(Backend backend, int domain_id,
                                                      const ParticipantOptions& options = {});

/// Same with a backend name ("fastdds" / "cyclonedds"). Error: unknown name (lists the available
/// backends), or as above.
Result<std::unique_ptr<Participant>> make_participant(std::string_view backend_name, int domain_id,
                                                      const ParticipantOptions& options = {});

}  // namespace bftsmpc::transport
