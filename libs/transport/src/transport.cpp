#include "bftsmpc/transport/transport.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <tuple>

#include <unistd.h>
#include <sstream>

#include "backend.hpp"

namespace bftsmpc::transport {

std::string_view to_string(Backend backend) {
  switch (backend) {
    case Backend::fastdds: return "fastdds";
    case Backend::cyclonedds: return "cyclonedds";
  }
  return "?";
}

std::vector<std::string> available_backends() { return {"fastdds", "cyclonedds"}; }

namespace {
std::string joined_backends() {
  std::string s;
  for (const auto& b : available_backends()) s += (s.empty() ? "" : ", ") + b;
  return s;
}
}  // namespace

Result<Backend> parse_backend(std::string_view name) {
  if (name == "fastdds") return Backend::fastdds;
  if (name == "cyclonedds") return Backend::cyclonedds;
  return make_error("unknown transport backend '" + std::string(name) + "' (available: " + joined_backends() + ")");
}

Result<Backend> resolve_backend(const std::optional<std::string>& cli_option, const char* env_value) {
  if (cli_option && !cli_option->empty()) {
    auto b = parse_backend(*cli_option);
    if (!b.ok()) return make_error("--transport: " + b.error().message);
    return b;
  }
  if (env_value != nullptr && *env_value != '\0') {
    auto b = parse_backend(env_value);
    if (!b.ok()) return make_error(std::string(kBackendEnvVar) + ": " + b.error().message);
    return b;
  }
  return Backend::fastdds;
}

Result<Backend> resolve_backend(const std::optional<std::string>& cli_option) {
  return resolve_backend(cli_option, std::getenv(kBackendEnvVar));
}

std::string guid_text(const unsigned char (&bytes)[16]) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(33);
  for (int i = 0; i < 16; ++i) {
    if (i == 12) out += '.';
    out += kHex[bytes[i] >> 4];
    out += kHex[bytes[i] & 0xf];
  }
  return out;
}

std::string participant_user_data(std::string_view name, std::string_view host, uint32_t pid) {
  return "name=" + std::string(name) + ";host=" + std::string(host) + ";pid=" + std::to_string(pid);
}

void parse_participant_user_data(std::string_view text, DiscoveredParticipant& into) {
  while (!text.empty()) {
    const auto semi = text.find(';');
    const std::string_view field = text.substr(0, semi);
    text = semi == std::string_view::npos ? std::string_view{} : text.substr(semi + 1);
    const auto eq = field.find('=');
    if (eq == std::string_view::npos) continue;
    const std::string_view key = field.substr(0, eq), value = field.substr(eq + 1);
    if (key == "name") {
      into.name = std::string(value);
    } else if (key == "host") {
      into.host = std::string(value);
    } else if (key == "pid") {
      uint32_t pid = 0;
      if (std::from_chars(value.data(), value.data() + value.size(), pid).ec == std::errc{}) into.pid = pid;
    }
  }
}

std::string_view to_string(QosProfile profile) {
  switch (profile) {
    case QosProfile::state_stream: return "state_stream";
    case QosProfile::reliable: return "reliable";
    case QosProfile::latched_command: return "latched_command";
    case QosProfile::keyed_latest: return "keyed_latest";
  }
  return "?";
}

Result<QosProfile> parse_qos_profile(std::string_view name) {
  for (auto p : {QosProfile::state_stream, QosProfile::reliable, QosProfile::latched_command, QosProfile::keyed_latest})
    if (to_string(p) == name) return p;
  return make_error("unknown QoS profile '" + std::string(name) +
                    "' (available: state_stream, reliable, latched_command, keyed_latest)");
}

Qos qos_of(QosProfile profile) {
  switch (profile) {
    case QosProfile::state_stream: return {Reliability::best_effort, Durability::volatile_, 4};
    case QosProfile::reliable: return {Reliability::reliable, Durability::transient_local, 32};
    case QosProfile::latched_command: return {Reliability::reliable, Durability::transient_local, 1};
    case QosProfile::keyed_latest: return {Reliability::reliable, Durability::transient_local, 1};
  }
  return {};
}

namespace detail {

void EndpointState::bump_data() {
  {
    std::lock_guard<std::mutex> lk(mutex);
    ++data_events;
  }
  changed.notify_all();
}

void EndpointState::set_matched(int32_t current) {
  {
    std::lock_guard<std::mutex> lk(mutex);
    status.matched = current;
    ++data_events;
  }
  changed.notify_all();
}

void EndpointState::add_lost(uint64_t n) {
  std::lock_guard<std::mutex> lk(mutex);
  status.lost_or_failed += n;
}

void EndpointState::record_callback_error(const std::string& what) {
  std::lock_guard<std::mutex> lk(mutex);
  ++status.callback_errors;
  status.last_callback_error = what;
}

int64_t system_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Status validate_endpoint(Backend backend, std::string_view topic, const Qos& qos) {
  const std::string where = std::string(to_string(backend)) + ": topic '" + std::string(topic) + "': ";
  if (topic.empty()) return make_error(std::string(to_string(backend)) + ": empty topic name");
  for (char c : topic) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '/';
    if (!ok)
      return make_error(where + "invalid character '" + std::string(1, c) +
                        "' in topic name (letters, digits, '_' and '/' only)");
  }
  if (qos.history_depth < 1 || qos.history_depth > 10000)
    return make_error(where + "history_depth " + std::to_string(qos.history_depth) + " outside 1..10000");
  if (qos.deadline_ns < 0)
    return make_error(where + "deadline_ns " + std::to_string(qos.deadline_ns) + " negative (0 = infinite)");
  return Ok{};
}

std::string local_host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "";
  return buf;
}

void sort_discovered(std::vector<DiscoveredParticipant>& participants) {
  for (auto& p : participants)
    std::sort(p.endpoints.begin(), p.endpoints.end(), [](const DiscoveredEndpoint& a, const DiscoveredEndpoint& b) {
      return std::tie(a.topic, a.kind, a.guid) < std::tie(b.topic, b.kind, b.guid);
    });
  std::sort(participants.begin(), participants.end(),
            [](const DiscoveredParticipant& a, const DiscoveredParticipant& b) { return a.guid < b.guid; });
}

void CallbackGate::notify(ReaderImpl& reader) {
  if (!callback_) return;
  pending_.store(true);
  if (!open_.load()) return;
  drain(reader);
}

void CallbackGate::open(ReaderImpl& reader) {
  if (!callback_) return;
  open_.store(true);
  pending_.store(true);  // deliver whatever arrived while the reader was being created
  drain(reader);
}

void CallbackGate::close() {
  std::lock_guard<std::mutex> lk(run_mutex_);
  open_.store(false);
}

void CallbackGate::drain(ReaderImpl& reader) {
  for (;;) {
    if (draining_.exchange(true)) return;  // another thread dispatches; it will see pending_
    {
      // Only close() can hold run_mutex_ here (draining_ admits one dispatcher): a try-lock
      // that fails goes round again until close() has cleared open_. Never a blocking lock: the
      // notifier may hold the vendor's reader lock, which the callback's take() needs
      // (ThreadSanitizer reported the order reader lock -> run_mutex_ -> reader lock).
      std::unique_lock<std::mutex> lk(run_mutex_, std::try_to_lock);
      while (lk.owns_lock() && open_.load() && pending_.exchange(false)) {
        try {
          callback_(reader);
        } catch (const std::exception& e) {
          reader.state()->record_callback_error(e.what());
        } catch (...) {
          reader.state()->record_callback_error("unknown exception");
        }
      }
    }
    draining_.store(false);
    if (!open_.load() || !pending_.load()) return;
  }
}

Status EndpointRegistry::claim_topic(Backend backend, std::string_view topic, msg::TypeId type) {
  std::lock_guard<std::mutex> lk(mutex_);
  auto it = topics_.find(topic);
  if (it == topics_.end()) {
    topics_.emplace(std::string(topic), type);
    return Ok{};
  }
  if (it->second != type)
    return make_error(std::string(to_string(backend)) + ": topic '" + std::string(topic) + "' already has type " +
                      std::string(msg::type_name(it->second)) + ", cannot use it with " +
                      std::string(msg::type_name(type)));
  return Ok{};
}

void EndpointRegistry::add(const std::shared_ptr<EndpointState>& state) {
  std::lock_guard<std::mutex> lk(mutex_);
  std::erase_if(endpoints_, [](const auto& w) { return w.expired(); });
  endpoints_.push_back(state);
}

std::vector<EndpointStatus> EndpointRegistry::snapshot() const {
  std::vector<std::shared_ptr<EndpointState>> live;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    for (const auto& w : endpoints_)
      if (auto s = w.lock()) live.push_back(std::move(s));
  }
  std::vector<EndpointStatus> out;
  for (const auto& s : live) {
    std::lock_guard<std::mutex> lk(s->mutex);
    out.push_back(s->status);
  }
  return out;
}

std::shared_ptr<EndpointState> make_state(EndpointKind kind, std::string_view topic, msg::TypeId type,
                                          const Qos& qos) {
  auto s = std::make_shared<EndpointState>();
  s->status.kind = kind;
  s->status.topic = std::string(topic);
  s->status.type_name = std::string(msg::type_name(type));
  s->status.qos = qos;
  return s;
}

}  // namespace detail

bool wait_until(const std::function<bool()>& pred, std::chrono::steady_clock::time_point deadline,
                const std::shared_ptr<detail::EndpointState>& state, std::chrono::milliseconds poll) {
  for (;;) {
    uint64_t seen = 0;
    if (state) {
      std::lock_guard<std::mutex> lk(state->mutex);
      seen = state->data_events;
    }
    if (pred()) return true;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return pred();
    const auto until = std::min(deadline, now + poll);
    if (state) {
      std::unique_lock<std::mutex> lk(state->mutex);
      state->changed.wait_until(lk, until, [&] { return state->data_events != seen; });
    } else {
      std::mutex m;
      std::condition_variable cv;
      std::unique_lock<std::mutex> lk(m);
      cv.wait_until(lk, until);
    }
  }
}

SecurityFiles security_files_in(const std::string& dir, std::string_view identity) {
  const std::string d = dir.empty() || dir.back() == '/' ? dir : dir + "/";
  const std::string id(identity);
  return SecurityFiles{d + "ca_cert.pem", d + id + "_cert.pem", d + id + "_key.pem",
                       d + "ca_cert.pem", d + "governance.smime", d + "permissions.smime"};
}

Status check_security_file(std::string_view role, const std::string& path) {
  std::error_code ec;
  std::string why;
  if (path.empty())
    why = "is empty";
  else if (!std::filesystem::exists(path, ec))
    why = "does not exist";
  else if (!std::filesystem::is_regular_file(path, ec))
    why = "is not a regular file";
  else if (!std::ifstream(path).good())
    why = "cannot be read";
  if (why.empty()) return Ok{};
  return make_error(std::string(role) + " '" + path + "' " + why);
}

Status check_security_files(const SecurityFiles& f) {
  std::string problems;
  for (const auto& [role, path] : {std::pair<const char*, const std::string&>{"identity_ca", f.identity_ca},
                                   {"identity_certificate", f.identity_certificate},
                                   {"private_key", f.private_key},
                                   {"permissions_ca", f.permissions_ca},
                                   {"governance", f.governance},
                                   {"permissions", f.permissions}})
    if (auto st = check_security_file(role, path); !st)
      problems += std::string(problems.empty() ? "" : "; ") + st.error().message;
  if (!problems.empty()) return make_error("security: " + problems);
  return Ok{};
}

Result<std::unique_ptr<Participant>> make_participant(Backend backend, int domain_id,
                                                      const ParticipantOptions& options) {
  if (domain_id < kMinDomainId || domain_id > kMaxDomainId)
    return make_error(std::string(to_string(backend)) + ": domain id " + std::to_string(domain_id) + " outside " +
                      std::to_string(kMinDomainId) + ".." + std::to_string(kMaxDomainId));
  if (options.security)
    if (auto st = check_security_files(*options.security); !st)
      return make_error(std::string(to_string(backend)) + ": " + st.error().message);
  switch (backend) {
    case Backend::fastdds: return detail::make_fastdds_participant(domain_id, options);
    case Backend::cyclonedds: return detail::make_cyclone_participant(domain_id, options);
  }
  return make_error("invalid backend value");
}

Result<std::unique_ptr<Participant>> make_participant(std::string_view backend_name, int domain_id,
                                                      const ParticipantOptions& options) {
  auto b = parse_backend(backend_name);
  if (!b.ok()) return b.error();
  return make_participant(b.value(), domain_id, options);
}

}  // namespace bftsmpc::transport
