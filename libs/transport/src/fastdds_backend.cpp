// Fast DDS 2.9 backend. Types come from fastddsgen (no -typeobject, no -typeros2) and the type
// support never announces TypeInformation/TypeObject: Cyclone DDS 0.10 rejects Fast DDS 2.9's
// TYPE_INFORMATION parameter and would never match (platform-check REPORT.md §4).

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <unistd.h>

#include <climits>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include "backend.hpp"
#include "bftsmpc_wire_fastdds_ops.hpp"

namespace bftsmpc::transport::detail {
namespace {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

std::string rc_text(const ReturnCode& rc) {
  switch (rc()) {
    case ReturnCode::RETCODE_OK: return "ok";
    case ReturnCode::RETCODE_ERROR: return "generic error";
    case ReturnCode::RETCODE_UNSUPPORTED: return "unsupported";
    case ReturnCode::RETCODE_BAD_PARAMETER: return "bad parameter";
    case ReturnCode::RETCODE_PRECONDITION_NOT_MET: return "precondition not met";
    case ReturnCode::RETCODE_OUT_OF_RESOURCES: return "out of resources";
    case ReturnCode::RETCODE_NOT_ENABLED: return "not enabled";
    case ReturnCode::RETCODE_IMMUTABLE_POLICY: return "immutable policy";
    case ReturnCode::RETCODE_INCONSISTENT_POLICY: return "inconsistent policy";
    case ReturnCode::RETCODE_ALREADY_DELETED: return "already deleted";
    case ReturnCode::RETCODE_TIMEOUT: return "timeout";
    case ReturnCode::RETCODE_NO_DATA: return "no data";
    case ReturnCode::RETCODE_ILLEGAL_OPERATION: return "illegal operation";
    case ReturnCode::RETCODE_NOT_ALLOWED_BY_SECURITY: return "not allowed by security";
  }
  return "return code " + std::to_string(rc());
}

Error fail(std::string_view topic, const std::string& what) {
  return make_error("fastdds: topic '" + std::string(topic) + "': " + what);
}

std::string to_text(const eprosima::fastrtps::rtps::GUID_t& g) {
  unsigned char b[16];
  std::copy(std::begin(g.guidPrefix.value), std::end(g.guidPrefix.value), b);
  std::copy(std::begin(g.entityId.value), std::end(g.entityId.value), b + 12);
  return guid_text(b);
}

int64_t deadline_ns(const eprosima::fastrtps::Duration_t& d) {
  if (d.seconds == eprosima::fastrtps::Time_t::INFINITE_SECONDS ||
      d.nanosec == eprosima::fastrtps::Time_t::INFINITE_NANOSECONDS)
    return 0;
  return static_cast<int64_t>(d.seconds) * 1000000000LL + d.nanosec;
}

/// The announced QoS of a remote endpoint (ReaderQos / WriterQos of the proxy data).
template <typename RtpsQos>
Qos announced_qos(const RtpsQos& q, EndpointKind kind) {
  Qos out;
  out.reliability = q.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS ? Reliability::reliable
                                                                           : Reliability::best_effort;
  out.durability = q.m_durability.kind == fdds::VOLATILE_DURABILITY_QOS ? Durability::volatile_
                                                                        : Durability::transient_local;
  // HISTORY is not part of the discovery data; a transient-local writer announces the depth it
  // keeps for late joiners in DURABILITY_SERVICE.
  out.history_depth = kind == EndpointKind::publisher && out.durability == Durability::transient_local
                          ? q.m_durabilityService.history_depth
                          : 0;
  out.deadline_ns = deadline_ns(q.m_deadline.period);
  return out;
}

/// Keeps the discovered participants and endpoints as the participant listener reports them.
/// Runs on Fast DDS's discovery threads; a plain mutex is fine (no user code, no vendor call).
class DiscoveryListener final : public fdds::DomainParticipantListener {
 public:
  Result<std::vector<DiscoveredParticipant>> snapshot() const {
    std::lock_guard<std::mutex> lk(mutex_);
    std::vector<DiscoveredParticipant> out;
    std::map<std::string, size_t> index;
    for (const auto& [guid, p] : participants_) {
      index[guid] = out.size();
      out.push_back(p);
    }
    for (const auto& [guid, e] : endpoints_) {
      auto it = index.find(e.participant_guid);
      if (it != index.end()) out[it->second].endpoints.push_back(e);
    }
    sort_discovered(out);
    return out;
  }

  void on_participant_discovery(fdds::DomainParticipant* self,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const auto& d = info.info;
    if (self && d.m_guid.guidPrefix == self->guid().guidPrefix) return;
    const std::string guid = to_text(d.m_guid);
    std::lock_guard<std::mutex> lk(mutex_);
    if (info.status == S::REMOVED_PARTICIPANT || info.status == S::DROPPED_PARTICIPANT) {
      participants_.erase(guid);
      for (auto it = endpoints_.begin(); it != endpoints_.end();)
        it = it->second.participant_guid == guid ? endpoints_.erase(it) : std::next(it);
      return;
    }
    DiscoveredParticipant p;
    p.guid = guid;
    p.name = d.m_participantName.to_string();
    const auto& ud = d.m_userData.data_vec();
    parse_participant_user_data(std::string(ud.begin(), ud.end()), p);
    participants_[guid] = std::move(p);
  }

  void on_subscriber_discovery(fdds::DomainParticipant* self,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    update(self, info.info.guid(), EndpointKind::subscriber, info.status == S::REMOVED_READER,
           info.info.topicName().to_string(), info.info.typeName().to_string(), announced_qos(info.info.m_qos, EndpointKind::subscriber));
  }

  void on_publisher_discovery(fdds::DomainParticipant* self,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    update(self, info.info.guid(), EndpointKind::publisher,
           info.status == S::REMOVED_WRITER, info.info.topicName().to_string(),
           info.info.typeName().to_string(), announced_qos(info.info.m_qos, EndpointKind::publisher));
  }

 private:
  void update(fdds::DomainParticipant* self, const eprosima::fastrtps::rtps::GUID_t& g, EndpointKind kind,
              bool removed, std::string topic, std::string type, const Qos& qos) {
    if (self && g.guidPrefix == self->guid().guidPrefix) return;
    const std::string guid = to_text(g);
    std::lock_guard<std::mutex> lk(mutex_);
    if (removed) {
      endpoints_.erase(guid);
      return;
    }
    eprosima::fastrtps::rtps::GUID_t pg(g.guidPrefix, eprosima::fastrtps::rtps::c_EntityId_RTPSParticipant);
    endpoints_[guid] = DiscoveredEndpoint{guid, to_text(pg), kind, std::move(topic), std::move(type), qos};
  }

  mutable std::mutex mutex_;
  std::map<std::string, DiscoveredParticipant> participants_;  // by guid, endpoints empty
  std::map<std::string, DiscoveredEndpoint> endpoints_;        // by guid
};

// ---------------------------------------------------------------------------------------------
// Participant ids: never reuse the shared-memory port of a killed process
//
// Fast DDS 2.9 gives a new participant the lowest participant id whose ports it can open, and a
// participant id fixes its shared-memory (SHM) unicast ports (/dev/shm/fastrtps_portN, N from the
// RTPS port formula). A process killed (SIGKILL, crash) while the receive thread of such a port
// was busy (e.g. in a DDS callback) leaves the port with a listener that never reads again, and
// the Fast DDS of the processes that send to it never notices (it only detects a dead listener
// that was waiting). A participant started later with the same id (a restarted service) opens
// that port and hears nothing over SHM from those processes, for as long as they live: a
// restarted stage never got its run spec (docs/services.md, "Failure modes"). Removing the port's
// files first (`fastdds shm clean`) does not help: the senders keep the old port mapped. So a
// participant that uses SHM takes the lowest id whose SHM unicast ports have no reader lock file
// (which a killed reader leaves behind and a closing one removes), and no id another participant
// of this process holds (Fast DDS refuses a duplicate id within a process).

/// SHM port files of Fast DDS's default SHM domain name ("fastrtps") on Linux.
constexpr const char* kShmPortPrefix = "/dev/shm/fastrtps_port";

/// Whether `q` uses Fast DDS's SHM transport (the builtin transports include it).
bool uses_shared_memory(const fdds::DomainParticipantQos& q) {
  if (q.transport().use_builtin_transports) return true;
  for (const auto& t : q.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) return true;
  return false;
}

/// The participant ids this process's participants hold (process-wide, as Fast DDS checks them).
struct HeldParticipantIds {
  std::mutex mutex;
  std::set<int32_t> ids;
};
HeldParticipantIds& held_participant_ids() {
  static HeldParticipantIds held;
  return held;
}

/// The lowest participant id of `domain_id` whose metatraffic and user SHM unicast ports have no
/// reader lock file (PORT_el: a live reader holds it; a killed one leaves it behind, a reader that
/// closed its port removes it, and its port, if still there, is safe to reuse) and that no
/// participant of this process holds, reserved for the caller (release it with
/// release_participant_id); -1 (let Fast DDS choose) if every id whose ports stay inside the
/// domain's port range is taken.
int32_t reserve_participant_id(int domain_id, const eprosima::fastrtps::rtps::PortParameters& port) {
  const uint32_t base = port.portBase + port.domainIDGain * static_cast<uint32_t>(domain_id);
  const auto exists = [](uint32_t n) {
    std::error_code ec;
    return std::filesystem::exists(kShmPortPrefix + std::to_string(n) + "_el", ec);
  };
  auto& held = held_participant_ids();
  std::lock_guard<std::mutex> lk(held.mutex);
  for (int32_t id = 0; port.offsetd3 + port.participantIDGain * static_cast<uint32_t>(id) < port.domainIDGain; ++id) {
    if (held.ids.count(id)) continue;
    const uint32_t gain = port.participantIDGain * static_cast<uint32_t>(id);
    if (exists(base + port.offsetd1 + gain) || exists(base + port.offsetd3 + gain)) continue;
    held.ids.insert(id);
    return id;
  }
  return -1;
}

void release_participant_id(int32_t id) {
  if (id < 0) return;
  auto& held = held_participant_ids();
  std::lock_guard<std::mutex> lk(held.mutex);
  held.ids.erase(id);
}

/// Owns the DomainParticipant; shared by the Participant object and all its endpoints, so the
/// participant is deleted after the last endpoint whatever the destruction order.
struct Core {
  int domain_id = 0;
  int32_t participant_id = -1;  // reserved by reserve_participant_id (-1: Fast DDS chose)
  bool secured = false;  // DDS Security on: data sharing off, refusals may be access control
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::mutex mutex;  // guards entity creation/deletion and the maps
  std::map<std::string, fdds::Topic*> topics;
  std::set<std::string> types;
  EndpointRegistry registry;
  DiscoveryListener discovery;  // outlives the participant (deleted in ~Core's body)

  ~Core() {
    if (participant) {
      participant->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
    release_participant_id(participant_id);
  }

  Result<fdds::Topic*> topic(msg::TypeId type, std::string_view name) {
    std::lock_guard<std::mutex> lk(mutex);
    const auto& ops = wire_fastdds::type_ops(type);
    if (!types.count(ops.type_name)) {
      fdds::TypeSupport ts(ops.make_type());
      ts->auto_fill_type_information(false);
      ts->auto_fill_type_object(false);
      ReturnCode rc = ts.register_type(participant);
      if (rc != ReturnCode::RETCODE_OK)
        return fail(name, std::string("register_type(") + ops.type_name + ") failed: " + rc_text(rc));
      types.insert(ops.type_name);
    }
    auto it = topics.find(std::string(name));
    if (it != topics.end()) return it->second;
    fdds::Topic* t = participant->create_topic(std::string(name), ops.type_name, fdds::TOPIC_QOS_DEFAULT);
    if (!t) return fail(name, "create_topic failed");
    topics.emplace(std::string(name), t);
    return t;
  }
};

constexpr int32_t kMaxInstances = 4096;

template <typename Q>
void apply_qos(Q& q, const Qos& qos) {
  q.reliability().kind = qos.reliability == Reliability::reliable ? fdds::RELIABLE_RELIABILITY_QOS
                                                                   : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = qos.durability == Durability::transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                      : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = qos.history_depth;
  // The default limits (10 instances) would make writes of the 11th key time out (20 TPs!).
  // LENGTH_UNLIMITED is not honoured by the keyed writer history of 2.9 (writes time out), so
  // give explicit limits that no topic of the system reaches.
  q.resource_limits().max_instances = kMaxInstances;
  q.resource_limits().max_samples_per_instance = qos.history_depth;
  q.resource_limits().max_samples = kMaxInstances * qos.history_depth;
  q.resource_limits().allocated_samples = std::min(qos.history_depth, 100);
  if (qos.deadline_ns > 0)
    q.deadline().period = eprosima::fastrtps::Duration_t(static_cast<int32_t>(qos.deadline_ns / 1000000000LL),
                                                         static_cast<uint32_t>(qos.deadline_ns % 1000000000LL));
}

class FastWriter final : public WriterImpl, public fdds::DataWriterListener {
 public:
  FastWriter(std::shared_ptr<Core> core, msg::TypeId type, std::string topic, std::shared_ptr<EndpointState> st)
      : core_(std::move(core)), type_(type), topic_(std::move(topic)), state_(std::move(st)) {}

  ~FastWriter() override {
    if (writer_) {
      std::lock_guard<std::mutex> lk(core_->mutex);
      writer_->set_listener(nullptr);
      core_->publisher->delete_datawriter(writer_);
    }
  }

  Status create(fdds::Topic* t, const Qos& qos) {
    fdds::DataWriterQos q = core_->publisher->get_default_datawriter_qos();
    apply_qos(q, qos);
    // Announced in discovery: what a transient-local writer keeps for late joiners (as Cyclone does).
    q.durability_service().history_kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.durability_service().history_depth = qos.history_depth;
    // A Cyclone reader that got a sample before this writer's first heartbeat only recovers it
    // at the next heartbeat: the default period (3 s) made the first sample after discovery
    // arrive ~3 s late at Cyclone readers (bench_transport "ready_ms"). Heartbeat at once on a
    // match and every 100 ms while samples are unacknowledged.
    q.reliable_writer_qos().times.initialHeartbeatDelay = eprosima::fastrtps::Duration_t(0, 0);
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100000000);
    // No heartbeat piggybacked on every DATA: each one asks every reader for an ACKNACK (a
    // message and a thread wake-up in the writer's process per sample and reader, in the middle
    // of the next steps). The periodic heartbeat above still drives acknowledgement and repair; a reader
    // that misses a sample gets it at the next heartbeat (<= 100 ms). Measured on the lockstep
    // pipeline: DDS overhead per step -12..16 % (docs/BENCHMARKS.md, "DDS overhead per step").
    q.reliable_writer_qos().disable_heartbeat_piggyback = true;
    if (core_->secured) q.data_sharing().off();
    std::lock_guard<std::mutex> lk(core_->mutex);
    writer_ = core_->publisher->create_datawriter(t, q, this, fdds::StatusMask::publication_matched());
    if (!writer_)
      return fail(topic_, core_->secured ? "create_datawriter refused: not permitted to publish this topic by the "
                                           "DDS Security permissions (or QoS rejected)"
                                         : "create_datawriter failed (QoS rejected or out of resources)");
    return Ok{};
  }

  Status write(const void* sample) override {
    ReturnCode rc = wire_fastdds::type_ops(type_).write(writer_, sample);
    std::lock_guard<std::mutex> lk(state_->mutex);
    if (rc != ReturnCode::RETCODE_OK) {
      ++state_->status.lost_or_failed;
      return fail(topic_, "write failed: " + rc_text(rc));
    }
    ++state_->status.samples;
    return Ok{};
  }

  Status unregister_instance(const void* sample) override {
    ReturnCode rc = wire_fastdds::type_ops(type_).unregister(writer_, sample);
    if (rc != ReturnCode::RETCODE_OK) return fail(topic_, "unregister_instance failed: " + rc_text(rc));
    return Ok{};
  }

  std::shared_ptr<EndpointState> state() const override { return state_; }

  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) override {
    const auto ns = timeout.count() * 1000000LL;
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
               static_cast<int32_t>(ns / 1000000000LL), static_cast<uint32_t>(ns % 1000000000LL))) ==
           ReturnCode::RETCODE_OK;
  }

  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& info) override {
    state_->set_matched(info.current_count);
  }

 private:
  std::shared_ptr<Core> core_;
  msg::TypeId type_;
  std::string topic_;
  std::shared_ptr<EndpointState> state_;
  fdds::DataWriter* writer_ = nullptr;
};

class FastReader final : public ReaderImpl, public fdds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<Core> core, msg::TypeId type, std::string topic, std::shared_ptr<EndpointState> st,
             DataCallback cb)
      : core_(std::move(core)), type_(type), topic_(std::move(topic)), state_(std::move(st)), gate_(std::move(cb)) {}

  ~FastReader() override {
    gate_.close();
    if (reader_) {
      std::lock_guard<std::mutex> lk(core_->mutex);
      reader_->set_listener(nullptr);
      core_->subscriber->delete_datareader(reader_);
    }
  }

  Status create(fdds::Topic* t, const Qos& qos) {
    fdds::DataReaderQos q = core_->subscriber->get_default_datareader_qos();
    apply_qos(q, qos);
    if (core_->secured) q.data_sharing().off();
    {
      std::lock_guard<std::mutex> lk(core_->mutex);
      reader_ = core_->subscriber->create_datareader(
          t, q, this,
          fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched() << fdds::StatusMask::sample_lost());
      if (!reader_)
        return fail(topic_, core_->secured ? "create_datareader refused: not permitted to subscribe to this topic by "
                                             "the DDS Security permissions (or QoS rejected)"
                                           : "create_datareader failed (QoS rejected or out of resources)");
    }
    gate_.open(*this);
    return Ok{};
  }

  Result<size_t> fetch(size_t max_samples, bool take, SampleSink& sink) override {
    if (max_samples == 0) return size_t{0};
    const int32_t max = max_samples >= static_cast<size_t>(INT32_MAX) ? fdds::LENGTH_UNLIMITED
                                                                       : static_cast<int32_t>(max_samples);
    struct Ctx {
      SampleSink* sink;
      int64_t now_ns;
    } ctx{&sink, system_now_ns()};
    auto fn = [](void* c, const fdds::SampleInfo& info) -> void* {
      auto* x = static_cast<Ctx*>(c);
      transport::SampleInfo si;
      si.dds_source_timestamp_ns =
          static_cast<int64_t>(info.source_timestamp.seconds()) * 1000000000LL + info.source_timestamp.nanosec();
      si.reception_timestamp_ns = x->now_ns;
      si.writer_guid = to_text(info.sample_identity.writer_guid());
      return x->sink->next(si);
    };
    size_t count = 0;
    ReturnCode rc = wire_fastdds::type_ops(type_).fetch(reader_, take, max, fn, &ctx, &count);
    if (rc != ReturnCode::RETCODE_OK) return fail(topic_, std::string(take ? "take" : "read") + " failed: " + rc_text(rc));
    if (take && count > 0) {
      std::lock_guard<std::mutex> lk(state_->mutex);
      state_->status.samples += count;
    }
    return count;
  }

  std::shared_ptr<EndpointState> state() const override { return state_; }

  void on_data_available(fdds::DataReader*) override {
    state_->bump_data();
    gate_.notify(*this);
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& info) override {
    state_->set_matched(info.current_count);
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) override {
    if (status.total_count_change > 0) state_->add_lost(static_cast<uint64_t>(status.total_count_change));
  }

 private:
  std::shared_ptr<Core> core_;
  msg::TypeId type_;
  std::string topic_;
  std::shared_ptr<EndpointState> state_;
  CallbackGate gate_;
  fdds::DataReader* reader_ = nullptr;
};

class FastParticipant final : public Participant {
 public:
  explicit FastParticipant(std::shared_ptr<Core> core) : core_(std::move(core)) {}
  Backend backend() const override { return Backend::fastdds; }
  int domain_id() const override { return core_->domain_id; }
  std::vector<EndpointStatus> endpoints() const override { return core_->registry.snapshot(); }
  Result<std::vector<DiscoveredParticipant>> discovered() const override { return core_->discovery.snapshot(); }

  Result<std::unique_ptr<WriterImpl>> create_writer(msg::TypeId type, std::string_view topic,
                                                    const Qos& qos) override {
    return create_endpoint<WriterImpl, FastWriter>(Backend::fastdds, EndpointKind::publisher, core_, type, topic, qos);
  }

  Result<std::unique_ptr<ReaderImpl>> create_reader(msg::TypeId type, std::string_view topic, const Qos& qos,
                                                    DataCallback on_data) override {
    return create_endpoint<ReaderImpl, FastReader>(Backend::fastdds, EndpointKind::subscriber, core_, type, topic, qos,
                                            std::move(on_data));
  }

 private:
  std::shared_ptr<Core> core_;
};

// Sized for the per-step bursts of the keyed topics (one evidence sample per (TP, source), then
// one opinion and one risk per TP, all written back to back): Fast DDS's defaults lose part of a
// 600-sample burst on one host — the shared-memory port of a reader's participant queues 512
// messages and drops the rest, a writer's 512 KiB segment runs out of buffers while a reader
// lags, a UDP socket buffer is 208 KiB — and a lost sample is repaired only at the writer's next
// heartbeat, by when the keyed_latest writer (KEEP_LAST 1 per key) has replaced it with the next
// step's: the step never completes. With these, 200 TPs x 3 sources at 10 Hz complete every step
// (docs/BENCHMARKS.md, "Load: fusion + belief").
constexpr uint32_t kShmPortQueueMessages = kMaxInstances;  // a burst of one sample per key
constexpr uint32_t kShmSegmentBytes = 4u << 20;
constexpr uint32_t kSocketBufferBytes = 4u << 20;  // the kernel caps it at net.core.[rw]mem_max

std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> udp_transport() {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->sendBufferSize = kSocketBufferBytes;
  udp->receiveBufferSize = kSocketBufferBytes;
  return udp;
}

/// Replaces Fast DDS's builtin transports (shared memory and UDPv4) by the same two sized for
/// bursts, or by UDPv4 alone for udp_only. builtin leaves transports that an XML profile
/// ($FASTRTPS_DEFAULT_PROFILES_FILE) set as they are.
void use_burst_sized_transports(FastddsTransport kind, fdds::DomainParticipantQos& pqos) {
  auto& t = pqos.transport();
  if (kind == FastddsTransport::builtin) {
    if (!t.use_builtin_transports || !t.user_transports.empty()) return;
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    shm->port_queue_capacity(kShmPortQueueMessages);
    shm->segment_size(kShmSegmentBytes);
    t.user_transports.push_back(shm);
  }
  t.use_builtin_transports = false;
  t.user_transports.push_back(udp_transport());
}

/// The builtin DDS Security plugins and their files, as participant properties.
void add_security_properties(const SecurityFiles& f, fdds::DomainParticipantQos& pqos) {
  auto& p = pqos.properties().properties();
  const auto url = [](const std::string& path) { return "file://" + path; };
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", url(f.identity_ca));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", url(f.identity_certificate));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", url(f.private_key));
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", url(f.permissions_ca));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", url(f.governance));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", url(f.permissions));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

Result<std::unique_ptr<Participant>> make_fastdds_participant(int domain_id, const ParticipantOptions& options) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // The XML profiles ($FASTRTPS_DEFAULT_PROFILES_FILE, e.g. UDPv4 only) are otherwise loaded only
  // inside create_participant, after this default QoS was read: load them first so they apply.
  factory->load_profiles();
  fdds::DomainParticipantQos pqos = factory->get_default_participant_qos();
  pqos.name(options.name);
  const std::string ud = participant_user_data(options.name, local_host_name(), static_cast<uint32_t>(getpid()));
  pqos.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(ud.begin(), ud.end()));
  use_burst_sized_transports(options.fastdds_transport, pqos);
  if (options.announce_period) {
    const auto ns = std::chrono::nanoseconds(*options.announce_period).count();
    pqos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(static_cast<int32_t>(ns / 1000000000), static_cast<uint32_t>(ns % 1000000000));
  }
  if (options.security) add_security_properties(*options.security, pqos);
  auto core = std::make_shared<Core>();
  core->domain_id = domain_id;
  core->secured = options.security.has_value();
  // An id set by an XML profile is the user's choice; otherwise never a killed process's SHM port.
  if (pqos.wire_protocol().participant_id < 0 && uses_shared_memory(pqos)) {
    core->participant_id = reserve_participant_id(domain_id, pqos.wire_protocol().port);
    pqos.wire_protocol().participant_id = core->participant_id;
  }
  core->participant = factory->create_participant(domain_id, pqos, &core->discovery, fdds::StatusMask::none());
  if (!core->participant)
    return make_error("fastdds: create_participant failed for domain " + std::to_string(domain_id) +
                      (options.security ? " (DDS Security: a certificate, key or signed document was refused, e.g. "
                                          "signed by another CA or no grant for the certificate's subject)"
                                        : ""));
  core->publisher = core->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  core->subscriber = core->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!core->publisher || !core->subscriber)
    return make_error("fastdds: create_publisher/create_subscriber failed in domain " + std::to_string(domain_id));
  return std::unique_ptr<Participant>(std::make_unique<FastParticipant>(std::move(core)));
}

}  // namespace bftsmpc::transport::detail
