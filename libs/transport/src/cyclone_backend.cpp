// Cyclone DDS 0.10 backend, C API (Debian ships no C++ binding). Types and descriptors come from
// idlc (-x final); gen_msg.py's converters map them to and from the msg structs. Cyclone return
// codes are negative; they are turned into messages with dds_strretcode() and never returned.

#include <dds/dds.h>

#include <unistd.h>

#include <algorithm>
#include <map>
#include <tuple>
#include <mutex>
#include <vector>

#include "backend.hpp"
#include "bftsmpc_wire_cyclone_ops.hpp"

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace bftsmpc::transport::detail {
namespace {

/// ThreadSanitizer builds only (scripts/sanitize.sh tsan): the ordering Cyclone gives an
/// endpoint and its listeners, which TSan cannot see inside the uninstrumented libddsc
/// (tsan.supp ignores libddsc's own calls): creation happens before every listener call, every
/// listener call before the next one and before dds_delete() returns. No-ops otherwise.
void tsan_release(void* endpoint) {
#if defined(__SANITIZE_THREAD__)
  __tsan_release(endpoint);
#else
  (void)endpoint;
#endif
}
void tsan_acquire(void* endpoint) {
#if defined(__SANITIZE_THREAD__)
  __tsan_acquire(endpoint);
#else
  (void)endpoint;
#endif
}
/// Runs a listener body between tsan_acquire and tsan_release of its endpoint.
template <typename F>
void listener_call(void* endpoint, F&& body) {
  tsan_acquire(endpoint);
  body();
  tsan_release(endpoint);
}

Error fail(std::string_view topic, const std::string& what, dds_return_t rc) {
  const std::string why = rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY
                              ? "refused: not permitted on this topic by the DDS Security permissions"
                              : dds_strretcode(rc);
  return make_error("cyclonedds: topic '" + std::string(topic) + "': " + what + ": " + why);
}

std::string to_text(const dds_guid_t& g) { return guid_text(g.v); }

/// The announced QoS of a discovered endpoint; the same rules as the Fast DDS backend (history
/// depth only from a transient-local writer's DURABILITY_SERVICE, 0 = not announced), because
/// Cyclone fills policies a remote did not send with its own defaults.
Qos announced_qos(const dds_qos_t* q, EndpointKind kind) {
  Qos out;
  dds_reliability_kind_t rel = DDS_RELIABILITY_BEST_EFFORT;
  dds_duration_t blocking = 0;
  if (dds_qget_reliability(q, &rel, &blocking))
    out.reliability = rel == DDS_RELIABILITY_RELIABLE ? Reliability::reliable : Reliability::best_effort;
  else  // DDS defaults: readers best effort, writers reliable
    out.reliability = kind == EndpointKind::subscriber ? Reliability::best_effort : Reliability::reliable;
  dds_durability_kind_t dur = DDS_DURABILITY_VOLATILE;
  dds_qget_durability(q, &dur);
  out.durability = dur == DDS_DURABILITY_VOLATILE ? Durability::volatile_ : Durability::transient_local;
  out.history_depth = 0;
  dds_duration_t cleanup = 0;
  dds_history_kind_t hkind = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 0, ms = 0, mi = 0, mspi = 0;
  if (kind == EndpointKind::publisher && out.durability == Durability::transient_local &&
      dds_qget_durability_service(q, &cleanup, &hkind, &depth, &ms, &mi, &mspi))
    out.history_depth = depth;
  dds_duration_t deadline = DDS_INFINITY;
  if (dds_qget_deadline(q, &deadline) && deadline != DDS_INFINITY) out.deadline_ns = deadline;
  return out;
}

/// Reads the whole cache of a builtin-topic reader (loaned samples, always the same batch size)
/// and calls f(sample) for each alive instance.
template <typename T, typename F>
Status read_builtin(dds_entity_t reader, const char* what, F&& f) {
  constexpr size_t kBatch = 1024;
  void* buf[kBatch] = {};
  dds_sample_info_t info[kBatch];
  const dds_return_t n = dds_read(reader, buf, info, kBatch, kBatch);
  if (n < 0) return make_error(std::string("cyclonedds: reading ") + what + ": " + dds_strretcode(n));
  for (dds_return_t i = 0; i < n; ++i)
    if (info[i].valid_data && info[i].instance_state == DDS_IST_ALIVE) f(*static_cast<const T*>(buf[i]));
  dds_return_loan(reader, buf, n);
  return Ok{};
}

struct Core {
  int domain_id = 0;
  dds_entity_t participant = 0;
  dds_entity_t builtin_participants = 0, builtin_publications = 0, builtin_subscriptions = 0;
  std::mutex mutex;
  std::map<std::string, dds_entity_t> topics;
  EndpointRegistry registry;

  ~Core() {
    if (participant > 0) dds_delete(participant);
  }

  Result<dds_entity_t> topic(msg::TypeId type, std::string_view name) {
    std::lock_guard<std::mutex> lk(mutex);
    auto it = topics.find(std::string(name));
    if (it != topics.end()) return it->second;
    const auto& ops = wire_cyclone::type_ops(type);
    dds_entity_t t = dds_create_topic(participant, ops.descriptor, std::string(name).c_str(), nullptr, nullptr);
    if (t < 0) return fail(name, "dds_create_topic", t);
    topics.emplace(std::string(name), t);
    return t;
  }
};

struct QosHolder {
  dds_qos_t* q;
  explicit QosHolder(const Qos& qos) : q(dds_create_qos()) {
    dds_qset_reliability(q, qos.reliability == Reliability::reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                         DDS_MSECS(100));
    dds_qset_durability(q, qos.durability == Durability::transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                         : DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, qos.history_depth);
    if (qos.deadline_ns > 0) dds_qset_deadline(q, qos.deadline_ns);
    if (qos.durability == Durability::transient_local)  // what a transient-local writer keeps for late joiners
      dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, qos.history_depth, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  }
  ~QosHolder() { dds_delete_qos(q); }
  QosHolder(const QosHolder&) = delete;
  QosHolder& operator=(const QosHolder&) = delete;
};

struct ListenerHolder {
  dds_listener_t* l;
  explicit ListenerHolder(void* arg) : l(dds_create_listener(arg)) {}
  ~ListenerHolder() { dds_delete_listener(l); }
  ListenerHolder(const ListenerHolder&) = delete;
  ListenerHolder& operator=(const ListenerHolder&) = delete;
};

class CycWriter final : public WriterImpl {
 public:
  CycWriter(std::shared_ptr<Core> core, msg::TypeId type, std::string topic, std::shared_ptr<EndpointState> st)
      : core_(std::move(core)), type_(type), topic_(std::move(topic)), state_(std::move(st)) {}
  ~CycWriter() override {
    if (writer_ > 0) dds_delete(writer_);  // waits for a running listener call
    tsan_acquire(this);
  }

  Status create(dds_entity_t topic, const Qos& qos) {
    QosHolder q(qos);
    ListenerHolder l(this);
    dds_lset_publication_matched(l.l, [](dds_entity_t, const dds_publication_matched_status_t st, void* arg) {
      listener_call(arg, [&] { static_cast<CycWriter*>(arg)->state_->set_matched(static_cast<int32_t>(st.current_count)); });
    });
    tsan_release(this);
    dds_entity_t w = dds_create_writer(core_->participant, topic, q.q, l.l);
    if (w < 0) return fail(topic_, "dds_create_writer", w);
    writer_ = w;
    return Ok{};
  }

  Status write(const void* sample) override {
    dds_return_t rc = wire_cyclone::type_ops(type_).write(writer_, sample);
    std::lock_guard<std::mutex> lk(state_->mutex);
    if (rc != DDS_RETCODE_OK) {
      ++state_->status.lost_or_failed;
      return fail(topic_, "dds_write", rc);
    }
    ++state_->status.samples;
    return Ok{};
  }

  Status unregister_instance(const void* sample) override {
    dds_return_t rc = wire_cyclone::type_ops(type_).unregister(writer_, sample);
    if (rc != DDS_RETCODE_OK) return fail(topic_, "dds_unregister_instance", rc);
    return Ok{};
  }

  std::shared_ptr<EndpointState> state() const override { return state_; }

  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) override {
    return dds_wait_for_acks(writer_, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }

 private:
  std::shared_ptr<Core> core_;
  msg::TypeId type_;
  std::string topic_;
  std::shared_ptr<EndpointState> state_;
  dds_entity_t writer_ = 0;
};

class CycReader final : public ReaderImpl {
 public:
  CycReader(std::shared_ptr<Core> core, msg::TypeId type, std::string topic, std::shared_ptr<EndpointState> st,
            DataCallback cb)
      : core_(std::move(core)), type_(type), topic_(std::move(topic)), state_(std::move(st)), gate_(std::move(cb)) {}
  ~CycReader() override {
    gate_.close();
    if (reader_ > 0) dds_delete(reader_);  // waits for a running listener call
    tsan_acquire(this);
    std::lock_guard<std::mutex> lk(fetch_mutex_);
    free_buffers();
  }

  Status create(dds_entity_t topic, const Qos& qos) {
    QosHolder q(qos);
    ListenerHolder l(this);
    dds_lset_data_available(l.l, [](dds_entity_t, void* arg) {
      listener_call(arg, [&] {
        auto* self = static_cast<CycReader*>(arg);
        self->state_->bump_data();
        if (self->reader_ > 0) self->gate_.notify(*self);
      });
    });
    dds_lset_subscription_matched(l.l, [](dds_entity_t, const dds_subscription_matched_status_t st, void* arg) {
      listener_call(arg, [&] { static_cast<CycReader*>(arg)->state_->set_matched(static_cast<int32_t>(st.current_count)); });
    });
    dds_lset_sample_lost(l.l, [](dds_entity_t, const dds_sample_lost_status_t st, void* arg) {
      listener_call(arg, [&] {
        if (st.total_count_change > 0) static_cast<CycReader*>(arg)->state_->add_lost(st.total_count_change);
      });
    });
    tsan_release(this);
    dds_entity_t r = dds_create_reader(core_->participant, topic, q.q, l.l);
    if (r < 0) return fail(topic_, "dds_create_reader", r);
    reader_ = r;
    gate_.open(*this);
    return Ok{};
  }

  Result<size_t> fetch(size_t max_samples, bool take, SampleSink& sink) override {
    // Own sample buffers instead of loans: Cyclone 0.10 crashed in dds_take after a loaned
    // dds_read of a different batch size on the same reader. The buffers are reused (Cyclone
    // reallocates their strings/sequences as needed) and freed with the reader.
    // read() returns every sample in the cache (any state), so it is one batch, grown until it
    // holds everything (up to kMaxRead); take() loops in batches.
    constexpr size_t kTakeBatch = 256, kMaxRead = 4096;
    const auto& ops = wire_cyclone::type_ops(type_);
    std::lock_guard<std::mutex> lk(fetch_mutex_);
    const int64_t now = system_now_ns();
    size_t delivered = 0;
    while (delivered < max_samples) {
      size_t want = take ? std::min(kTakeBatch, max_samples - delivered) : std::min<size_t>(max_samples, 64);
      dds_return_t n = 0;
      for (;;) {
        ensure_buffers(want);
        n = take ? dds_take(reader_, buffers_.data(), infos_.data(), want, static_cast<uint32_t>(want))
                 : dds_read(reader_, buffers_.data(), infos_.data(), want, static_cast<uint32_t>(want));
        if (n < 0) return fail(topic_, take ? "dds_take" : "dds_read", n);
        if (take || static_cast<size_t>(n) < want || want >= std::min(max_samples, kMaxRead)) break;
        want = std::min({want * 4, max_samples, kMaxRead});  // read again, non-destructive
      }
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos_[i].valid_data) continue;
        SampleInfo si;
        si.dds_source_timestamp_ns = infos_[i].source_timestamp;
        si.reception_timestamp_ns = now;
        si.writer_guid = writer_guid(infos_[i].publication_handle);
        ops.from_c(buffers_[i], sink.next(si));
        ++delivered;
      }
      if (!take || static_cast<size_t>(n) < want) break;
    }
    if (take && delivered > 0) {
      std::lock_guard<std::mutex> lk2(state_->mutex);
      state_->status.samples += delivered;
    }
    return delivered;
  }

  std::shared_ptr<EndpointState> state() const override { return state_; }

 private:
  /// guid_text() of the writer behind a publication handle (cached; fetch_mutex_ held).
  const std::string& writer_guid(dds_instance_handle_t handle) {
    auto it = writer_guids_.find(handle);
    if (it != writer_guids_.end()) return it->second;
    std::string text;
    if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_, handle)) {
      text = to_text(ep->key);
      dds_builtintopic_free_endpoint(ep);
    }
    return writer_guids_.emplace(handle, std::move(text)).first->second;
  }

  std::shared_ptr<Core> core_;
  msg::TypeId type_;
  std::string topic_;
  std::shared_ptr<EndpointState> state_;
  CallbackGate gate_;
  std::map<dds_instance_handle_t, std::string> writer_guids_;
  std::atomic<dds_entity_t> reader_{0};
  std::mutex fetch_mutex_;
  std::vector<void*> buffers_;  // dds_alloc'ed C samples of the reader's type
  std::vector<dds_sample_info_t> infos_;

  void ensure_buffers(size_t n) {
    const dds_topic_descriptor_t* desc = wire_cyclone::type_ops(type_).descriptor;
    while (buffers_.size() < n) buffers_.push_back(dds_alloc(desc->m_size));  // zeroed
    infos_.resize(std::max(infos_.size(), n));
  }
  void free_buffers() {
    const dds_topic_descriptor_t* desc = wire_cyclone::type_ops(type_).descriptor;
    for (void* b : buffers_) dds_sample_free(b, desc, DDS_FREE_ALL);
    buffers_.clear();
  }
};

class CycParticipant final : public Participant {
 public:
  explicit CycParticipant(std::shared_ptr<Core> core) : core_(std::move(core)) {}
  Backend backend() const override { return Backend::cyclonedds; }
  int domain_id() const override { return core_->domain_id; }
  std::vector<EndpointStatus> endpoints() const override { return core_->registry.snapshot(); }

  Result<std::vector<DiscoveredParticipant>> discovered() const override {
    std::lock_guard<std::mutex> lk(core_->mutex);
    dds_guid_t self{};
    dds_get_guid(core_->participant, &self);
    const std::string self_guid = to_text(self);
    std::vector<DiscoveredParticipant> out;
    std::map<std::string, size_t> index;
    auto st = read_builtin<dds_builtintopic_participant_t>(
        core_->builtin_participants, "DCPSParticipant", [&](const dds_builtintopic_participant_t& p) {
          DiscoveredParticipant d;
          d.guid = to_text(p.key);
          if (d.guid == self_guid) return;
          void* ud = nullptr;
          size_t sz = 0;
          if (p.qos && dds_qget_userdata(p.qos, &ud, &sz) && ud) {
            parse_participant_user_data(std::string_view(static_cast<const char*>(ud), sz), d);
            dds_free(ud);
          }
          index[d.guid] = out.size();
          out.push_back(std::move(d));
        });
    if (!st.ok()) return st.error();
    for (auto [reader, kind, what] : {std::tuple{core_->builtin_publications, EndpointKind::publisher, "DCPSPublication"},
                                      std::tuple{core_->builtin_subscriptions, EndpointKind::subscriber, "DCPSSubscription"}}) {
      const EndpointKind endpoint_kind = kind;  // clang 14 (the fuzz build) cannot capture a structured binding
      auto r = read_builtin<dds_builtintopic_endpoint_t>(reader, what, [&](const dds_builtintopic_endpoint_t& e) {
        const std::string pg = to_text(e.participant_key);
        auto it = index.find(pg);
        if (it == index.end()) return;  // own endpoint, or its participant not (yet / any more) known
        out[it->second].endpoints.push_back(DiscoveredEndpoint{to_text(e.key), pg, endpoint_kind,
                                                               e.topic_name ? e.topic_name : "", e.type_name ? e.type_name : "",
                                                               announced_qos(e.qos, endpoint_kind)});
      });
      if (!r.ok()) return r.error();
    }
    sort_discovered(out);
    return out;
  }

  Result<std::unique_ptr<WriterImpl>> create_writer(msg::TypeId type, std::string_view topic,
                                                    const Qos& qos) override {
    return create_endpoint<WriterImpl, CycWriter>(Backend::cyclonedds, EndpointKind::publisher, core_, type, topic, qos);
  }

  Result<std::unique_ptr<ReaderImpl>> create_reader(msg::TypeId type, std::string_view topic, const Qos& qos,
                                                    DataCallback on_data) override {
    return create_endpoint<ReaderImpl, CycReader>(Backend::cyclonedds, EndpointKind::subscriber, core_, type, topic, qos,
                                            std::move(on_data));
  }

 private:
  std::shared_ptr<Core> core_;
};

}  // namespace

namespace {
/// The builtin DDS Security plugins (Debian's cyclonedds ships them in a private directory, so
/// they are named by the absolute paths CMake found) and their files, as participant properties.
void add_security_properties(const SecurityFiles& f, dds_qos_t* qos) {
  const auto url = [](const std::string& path) { return "file:" + path; };
  dds_qset_prop(qos, "dds.sec.auth.library.path", BFTSMPC_CYCLONE_SECURITY_AUTH);
  dds_qset_prop(qos, "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(qos, "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(qos, "dds.sec.access.library.path", BFTSMPC_CYCLONE_SECURITY_AC);
  dds_qset_prop(qos, "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(qos, "dds.sec.access.library.finalize", "finalize_access_control");
  dds_qset_prop(qos, "dds.sec.crypto.library.path", BFTSMPC_CYCLONE_SECURITY_CRYPTO);
  dds_qset_prop(qos, "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(qos, "dds.sec.crypto.library.finalize", "finalize_crypto");
  dds_qset_prop(qos, "dds.sec.auth.identity_ca", url(f.identity_ca).c_str());
  dds_qset_prop(qos, "dds.sec.auth.identity_certificate", url(f.identity_certificate).c_str());
  dds_qset_prop(qos, "dds.sec.auth.private_key", url(f.private_key).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions_ca", url(f.permissions_ca).c_str());
  dds_qset_prop(qos, "dds.sec.access.governance", url(f.governance).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions", url(f.permissions).c_str());
}
}  // namespace

Result<std::unique_ptr<Participant>> make_cyclone_participant(int domain_id, const ParticipantOptions& options) {
  auto core = std::make_shared<Core>();
  core->domain_id = domain_id;
  dds_qos_t* pqos = dds_create_qos();
  const std::string ud = participant_user_data(options.name, local_host_name(), static_cast<uint32_t>(getpid()));
  dds_qset_userdata(pqos, ud.data(), ud.size());
  if (options.security) add_security_properties(*options.security, pqos);
  core->participant = dds_create_participant(static_cast<dds_domainid_t>(domain_id), pqos, nullptr);
  dds_delete_qos(pqos);
  if (core->participant < 0) {
    const dds_return_t rc = core->participant;
    core->participant = 0;
    return make_error("cyclonedds: dds_create_participant failed for domain " + std::to_string(domain_id) + ": " +
                      dds_strretcode(rc) +
                      (options.security ? " (DDS Security: a certificate, key or signed document was refused, e.g. "
                                          "signed by another CA or no grant for the certificate's subject)"
                                        : ""));
  }
  // Builtin-topic readers from the start, so that discovered() sees what was announced before it
  // was first called.
  core->builtin_participants = dds_create_reader(core->participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr);
  core->builtin_publications = dds_create_reader(core->participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  core->builtin_subscriptions = dds_create_reader(core->participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  for (dds_entity_t r : {core->builtin_participants, core->builtin_publications, core->builtin_subscriptions})
    if (r < 0)
      return make_error("cyclonedds: creating the builtin discovery readers failed in domain " +
                        std::to_string(domain_id) + ": " + dds_strretcode(r));
  return std::unique_ptr<Participant>(std::make_unique<CycParticipant>(std::move(core)));
}

}  // namespace bftsmpc::transport::detail
