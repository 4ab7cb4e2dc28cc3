#include "domain_probe.hpp"

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/transport/topics.hpp"

namespace bftsmpc::launcher {

namespace {

using Clock = std::chrono::steady_clock;

/// Extra observation time after every probed domain has been found busy, so that all services
/// of the other run get listed (they are usually discovered within a few ms of each other).
constexpr std::chrono::milliseconds kBusyGrace{300};
/// Extra time when a domain's heartbeat writer has matched but its newest sample has not arrived.
constexpr std::chrono::milliseconds kMatchedGrace{1000};

struct Observed {
  std::map<std::string, msg::Heartbeat> latest;  // by service name
};

bool is_live(const msg::Heartbeat& h, int64_t now_ns) {
  if (h.state == "stopped") return false;
  const double age_s = static_cast<double>(now_ns - h.source_timestamp_ns) * 1e-9;
  return age_s <= kStaleHeartbeatS;
}

LiveService to_live(const msg::Heartbeat& h) {
  LiveService s;
  s.service_name = h.service_name;
  s.state = h.state;
  s.transport = h.transport;
  s.pid = h.pid;
  s.step = h.step;
  for (const auto& c : h.counters)
    if (c.name == "run_id") s.run_id = c.value;
  return s;
}

}  // namespace

Result<std::vector<DomainUse>> probe_domains(transport::Backend backend, const std::vector<int>& domains,
                                             std::chrono::milliseconds window) {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<Observed> observed(domains.size());

  // Participants first, then subscribers, then one window for all of them. Each domain is
  // watched through both backends (they interoperate): discovery of a live service sometimes
  // takes longer than the window on one of them (measured: no match within 1 s in 5 of 30
  // Fast DDS probes, 1 of 30 Cyclone probes, of an idle Fast DDS service on a loaded host), and
  // the union misses far less. The other backend is best-effort: if it cannot create a
  // participant, the chosen one alone decides.
  const transport::Backend other =
      backend == transport::Backend::fastdds ? transport::Backend::cyclonedds : transport::Backend::fastdds;
  std::vector<std::unique_ptr<transport::Participant>> parts;
  std::vector<std::size_t> part_domain;  // index into `domains` of each participant
  std::vector<std::unique_ptr<transport::Subscriber<msg::Heartbeat>>> subs;
  std::vector<std::size_t> sub_domain;
  auto cleanup = [&] {
    subs.clear();
    parts.clear();
  };
  for (std::size_t i = 0; i < domains.size(); ++i) {
    auto p = transport::make_participant(backend, domains[i], {"bftsmpc-launcher-probe", transport::FastddsTransport::builtin});
    if (!p) {
      cleanup();
      return make_error("cannot check DDS domain " + std::to_string(domains[i]) + ": " + p.error().message);
    }
    parts.push_back(std::move(p.value()));
    part_domain.push_back(i);
    if (auto q = transport::make_participant(other, domains[i], {"bftsmpc-launcher-probe", transport::FastddsTransport::builtin})) {
      parts.push_back(std::move(q.value()));
      part_domain.push_back(i);
    }
  }
  for (std::size_t j = 0; j < parts.size(); ++j) {
    const std::size_t i = part_domain[j];
    auto s = parts[j]->create_subscriber(topics::heartbeat, [&, i](const msg::Heartbeat& h, const transport::SampleInfo&) {
      std::lock_guard<std::mutex> lk(mutex);
      auto& slot = observed[i].latest[h.service_name];
      if (h.source_timestamp_ns >= slot.source_timestamp_ns) slot = h;
      changed.notify_all();
    });
    if (!s) {
      cleanup();
      return make_error("cannot check DDS domain " + std::to_string(domains[i]) + ": " + s.error().message);
    }
    subs.push_back(std::move(s.value()));
    sub_domain.push_back(i);
  }

  auto busy_count = [&](int64_t now_ns) {
    std::size_t n = 0;
    for (const auto& o : observed) {
      bool any = false;
      for (const auto& [name, h] : o.latest) any = any || is_live(h, now_ns);
      n += any ? 1 : 0;
    }
    return n;
  };
  {
    std::unique_lock<std::mutex> lk(mutex);
    auto deadline = Clock::now() + window;
    bool all_busy_seen = false, extended = false;
    // The observation window is the measurement itself: a free domain is one that stays silent
    // for the whole window. Wake on every heartbeat to stop early once every domain is busy.
    for (;;) {
      changed.wait_until(lk, deadline);
      if (!all_busy_seen && !domains.empty() && busy_count(service::wall_now_ns()) == domains.size()) {
        all_busy_seen = true;
        deadline = std::min(deadline, Clock::now() + kBusyGrace);
      }
      if (Clock::now() < deadline) continue;
      // A heartbeat writer already matched but no sample yet: its data is in flight.
      bool pending = false;
      for (std::size_t j = 0; j < subs.size(); ++j)
        pending = pending || (observed[sub_domain[j]].latest.empty() && subs[j]->matched_count() > 0);
      if (!pending || extended) break;
      extended = true;
      deadline = Clock::now() + kMatchedGrace;
    }
  }
  cleanup();

  std::vector<DomainUse> out;
  const int64_t now_ns = service::wall_now_ns();
  for (std::size_t i = 0; i < domains.size(); ++i) {
    DomainUse u;
    u.domain = domains[i];
    for (const auto& [name, h] : observed[i].latest)
      if (is_live(h, now_ns)) u.services.push_back(to_live(h));
    out.push_back(std::move(u));
  }
  return out;
}

Result<std::unique_ptr<DomainGuard>> DomainGuard::start(transport::Backend backend, int domain,
                                                         std::function<void(const DomainUse&)> on_conflict) {
  std::unique_ptr<DomainGuard> g(new DomainGuard());
  g->domain_ = domain;
  g->on_conflict_ = std::move(on_conflict);
  auto p = transport::make_participant(backend, domain, {"bftsmpc-launcher-guard", transport::FastddsTransport::builtin});
  if (!p) return make_error("cannot watch DDS domain " + std::to_string(domain) + ": " + p.error().message);
  g->participant_ = std::move(p.value());
  auto s = g->participant_->create_subscriber(
      topics::heartbeat, [raw = g.get()](const msg::Heartbeat& h, const transport::SampleInfo&) { raw->on_heartbeat(h); });
  if (!s) return make_error("cannot watch DDS domain " + std::to_string(domain) + ": " + s.error().message);
  g->subscriber_ = std::move(s.value());
  return g;
}

DomainGuard::~DomainGuard() {
  subscriber_.reset();  // no callback runs after this
  participant_.reset();
}

void DomainGuard::allow_pid(uint32_t pid) {
  std::lock_guard<std::mutex> lk(mutex_);
  allowed_.insert(pid);
}

namespace {
/// The parent of `pid` from /proc (0 if unknown: gone, or on another host / pid namespace).
uint32_t parent_of(uint32_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("PPid:", 0) == 0) return static_cast<uint32_t>(std::strtoul(line.c_str() + 5, nullptr, 10));
  return 0;
}
}  // namespace

void DomainGuard::on_heartbeat(const msg::Heartbeat& h) {
  if (!is_live(h, service::wall_now_ns())) return;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    if (fired_) return;
    // Ours: a child we started, or a descendant of one (a service run through a wrapper).
    uint32_t pid = h.pid;
    for (int depth = 0; depth < 8 && pid > 1; ++depth, pid = parent_of(pid))
      if (allowed_.count(pid)) return;
    fired_ = true;
  }
  DomainUse use;
  use.domain = domain_;
  use.services.push_back(to_live(h));
  on_conflict_(use);
}

std::string describe_use(const DomainUse& use) {
  std::map<int64_t, std::vector<const LiveService*>> by_run;
  for (const auto& s : use.services) by_run[s.run_id].push_back(&s);
  std::ostringstream os;
  bool first_run = true;
  for (const auto& [run_id, services] : by_run) {
    os << (first_run ? "" : "; ") << (run_id != 0 ? "run " + std::to_string(run_id) : std::string("no run id")) << " (";
    first_run = false;
    bool first = true;
    for (const LiveService* s : services) {
      // An empty name: a heartbeat from a build with another IDL version (garbled fields).
      os << (first ? "" : ", ") << (s->service_name.empty() ? "(unnamed service)" : s->service_name) << " pid "
         << s->pid << " " << s->state;
      if (s->step >= 0) os << " at step " << s->step;
      first = false;
    }
    os << ")";
  }
  return os.str();
}

}  // namespace bftsmpc::launcher
