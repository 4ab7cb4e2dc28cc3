// Transport tests: round trip of every topic type through each backend and across backends,
// KEEP_LAST 1 per key, transient-local late joiners, callbacks, errors. Every test that creates
// a participant uses its own DDS domain id (10..39 belong to this file) so parallel ctest runs
// cannot cross-talk. Waits are on conditions with deadlines, never sleeps.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <set>
#include <thread>

#include <unistd.h>

#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"
#include "test_support.hpp"

namespace bftsmpc::transport {
namespace {

using namespace std::chrono_literals;
using testing::random_sample;
using testing::to_text;

/// A topic name no earlier run can have used: endpoints of a previous run of the same test in the
/// same domain can linger for a lease (Cyclone ~10 s, Fast DDS ~20 s) and would count as
/// "matched", letting a test write before the real reader matched (seen: volatile samples lost).
std::string unique_topic(const std::string& base) {
  static std::atomic<int> counter{0};
  return base + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
}

constexpr auto kDiscovery = 15s;  // Fast DDS <-> Cyclone discovery on a loaded 2-core machine
constexpr auto kDelivery = 15s;

std::unique_ptr<Participant> participant(Backend b, int domain, const std::string& name) {
  auto p = make_participant(b, domain, ParticipantOptions{name, FastddsTransport::builtin});
  if (!p.ok()) throw std::runtime_error(p.error().message);
  return std::move(p.value());
}

template <typename T>
std::unique_ptr<Publisher<T>> publisher(Participant& p, std::string_view topic, const Qos& qos) {
  auto r = p.create_publisher<T>(topic, qos);
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r.value());
}

template <typename T>
std::unique_ptr<Subscriber<T>> subscriber(Participant& p, std::string_view topic, const Qos& qos,
                                          typename Subscriber<T>::Callback cb = {}) {
  auto r = p.create_subscriber<T>(topic, qos, std::move(cb));
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r.value());
}

template <typename T>
void set_key(T& s, int i) {
  if constexpr (requires { s.tp_id; }) s.tp_id = i;
  if constexpr (requires { s.source_id; }) s.source_id = 100 + i;
  if constexpr (requires { s.service_name; }) s.service_name = "service_" + std::to_string(i);
}

/// Writes `n` random samples (distinct keys) from `wp` on `topic`, reads them at `rp`, and checks
/// every field of every sample.
template <typename T>
void round_trip(Participant& wp, Participant& rp, const std::string& topic, uint64_t seed, int n = 3) {
  SCOPED_TRACE(std::string(to_string(wp.backend())) + " -> " + std::string(to_string(rp.backend())) + " on " + topic);
  const Qos qos = qos_of(QosProfile::reliable);
  auto sub = subscriber<T>(rp, topic, qos);
  auto pub = publisher<T>(wp, topic, qos);
  ASSERT_TRUE(pub->wait_for_matched(1, kDiscovery)) << "writer never matched";
  ASSERT_TRUE(sub->wait_for_matched(1, kDiscovery)) << "reader never matched";
  std::vector<T> sent;
  for (int i = 0; i < n; ++i) {
    T s = random_sample<T>(seed + static_cast<uint64_t>(i), i == 0 ? 0 : 1);
    set_key(s, i);
    s.step = i;
    {
      auto w = pub->write(s);
      ASSERT_TRUE(w.ok()) << w.error().message;
    }
    sent.push_back(s);
  }
  std::vector<Sample<T>> got;
  ASSERT_TRUE(sub->wait_for_samples(got, sent.size(), kDelivery)) << "received " << got.size() << "/" << sent.size() << [&] {
    std::string steps = ", steps:";
    for (const auto& g : got) steps += " " + std::to_string(g.data.step);
    return steps + ", reader lost=" + std::to_string(sub->status().lost_or_failed);
  }();
  ASSERT_EQ(got.size(), sent.size());
  for (const auto& s : sent) {
    const bool found = std::any_of(got.begin(), got.end(), [&](const Sample<T>& g) { return g.data == s; });
    EXPECT_TRUE(found) << "sent sample not received unchanged:\n  " << to_text(s) << "\nreceived:\n  "
                       << [&] {
                            std::string all;
                            for (const auto& g : got) all += to_text(g.data) + "\n  ";
                            return all;
                          }();
  }
  for (const auto& g : got) EXPECT_GT(g.info.dds_source_timestamp_ns, 0);
  EXPECT_EQ(pub->status().samples, sent.size());
  EXPECT_EQ(sub->status().samples, sent.size());
}

// ---------------------------------------------------------------------------------------------
// Every topic type: Fast DDS -> Fast DDS, Cyclone -> Cyclone, Fast DDS -> Cyclone, Cyclone -> Fast DDS.

template <typename T>
struct DomainOf;
#define BFTSMPC_DOMAIN(T, d)                 \
  template <>                                \
  struct DomainOf<msg::T> {                  \
    static constexpr int value = d;          \
  };
BFTSMPC_DOMAIN(ScenarioStep, 10)
BFTSMPC_DOMAIN(RunControl, 11)
BFTSMPC_DOMAIN(RunSummary, 12)
BFTSMPC_DOMAIN(EgoState, 13)
BFTSMPC_DOMAIN(TpObservation, 14)
BFTSMPC_DOMAIN(CandidateTrajectories, 15)
BFTSMPC_DOMAIN(Evidence, 16)
BFTSMPC_DOMAIN(Opinion, 17)
BFTSMPC_DOMAIN(RiskAssessment, 18)
BFTSMPC_DOMAIN(ControlCommand, 19)
BFTSMPC_DOMAIN(Heartbeat, 20)
BFTSMPC_DOMAIN(RunSpec, 21)
#undef BFTSMPC_DOMAIN

template <typename T>
class TransportEveryType : public ::testing::Test {};
using AllTypes = ::testing::Types<msg::ScenarioStep, msg::RunControl, msg::RunSummary, msg::EgoState,
                                  msg::TpObservation, msg::CandidateTrajectories, msg::Evidence, msg::Opinion,
                                  msg::RiskAssessment, msg::ControlCommand, msg::Heartbeat, msg::RunSpec>;
class TypeNames {
 public:
  template <typename T>
  static std::string GetName(int) {
    std::string n(msg::TypeTraits<T>::type_name);
    return n.substr(n.rfind(':') + 1);
  }
};
TYPED_TEST_SUITE(TransportEveryType, AllTypes, TypeNames);

TYPED_TEST(TransportEveryType, RoundTripsThroughEachBackendAndAcross) {
  using T = TypeParam;
  static_assert(msg::kNumTypes == 12, "a new topic type needs a DomainOf entry and a place in AllTypes");
  const int domain = DomainOf<T>::value;
  auto f1 = participant(Backend::fastdds, domain, "f1");
  auto f2 = participant(Backend::fastdds, domain, "f2");
  auto c1 = participant(Backend::cyclonedds, domain, "c1");
  auto c2 = participant(Backend::cyclonedds, domain, "c2");
  const uint64_t seed = 1000 * static_cast<uint64_t>(domain);
  round_trip<T>(*f1, *f2, unique_topic("rt/fastdds_fastdds"), seed + 1);
  round_trip<T>(*c1, *c2, unique_topic("rt/cyclone_cyclone"), seed + 2);
  round_trip<T>(*f1, *c2, unique_topic("rt/fastdds_cyclone"), seed + 3);  // interop
  round_trip<T>(*c1, *f2, unique_topic("rt/cyclone_fastdds"), seed + 4);  // interop
}

// ---------------------------------------------------------------------------------------------
// keyed_latest: KEEP_LAST 1 per key keeps the newest sample of every instance.

void keep_last_per_key(Backend wb, Backend rb, int domain) {
  SCOPED_TRACE(std::string(to_string(wb)) + " -> " + std::string(to_string(rb)));
  auto wp = participant(wb, domain, "w");
  auto rp = participant(rb, domain, "r");
  const Qos qos = qos_of(QosProfile::keyed_latest);
  ASSERT_EQ(qos.history_depth, 1);
  const std::string topic = unique_topic("keyed/evidence");
  auto sub = subscriber<msg::Evidence>(*rp, topic, qos);
  auto pub = publisher<msg::Evidence>(*wp, topic, qos);
  ASSERT_TRUE(pub->wait_for_matched(1, kDiscovery));
  ASSERT_TRUE(sub->wait_for_matched(1, kDiscovery));
  // 12 instances (more than Fast DDS's default 10-instance limit), two-field key, 5 rounds.
  constexpr int kKeys = 12, kRounds = 5;
  std::map<std::pair<int32_t, int32_t>, int64_t> newest;
  for (int round = 0; round < kRounds; ++round)
    for (int k = 0; k < kKeys; ++k) {
      msg::Evidence e = random_sample<msg::Evidence>(static_cast<uint64_t>(round * 100 + k), 1);
      e.tp_id = k % 4;
      e.source_id = k / 4;
      e.step = round * 100 + k;
      e.run_id = 1;  // one run: the key is (run_id, tp_id, source_id)
      {
        auto w = pub->write(e);
        ASSERT_TRUE(w.ok()) << w.error().message;
      }
      newest[{e.tp_id, e.source_id}] = e.step;
    }
  ASSERT_EQ(newest.size(), static_cast<size_t>(kKeys));
  // Poll with read() (leaves the samples) until every instance shows its newest sample.
  std::vector<Sample<msg::Evidence>> seen;
  const bool complete = wait_until(
      [&] {
        auto r = sub->read();
        if (!r.ok()) return false;
        seen = r.value();
        size_t ok = 0;
        for (const auto& s : seen)
          if (newest[{s.data.tp_id, s.data.source_id}] == s.data.step) ++ok;
        return ok == newest.size();
      },
      std::chrono::steady_clock::now() + kDelivery);
  ASSERT_TRUE(complete) << "only " << seen.size() << " samples visible";
  auto taken = sub->take();
  ASSERT_TRUE(taken.ok());
  ASSERT_EQ(taken.value().size(), static_cast<size_t>(kKeys)) << "KEEP_LAST 1 must hold exactly one sample per key";
  std::set<std::pair<int32_t, int32_t>> keys;
  for (const auto& s : taken.value()) {
    EXPECT_EQ(s.data.step, (newest[{s.data.tp_id, s.data.source_id}])) << "not the newest sample of its key";
    keys.insert({s.data.tp_id, s.data.source_id});
  }
  EXPECT_EQ(keys.size(), static_cast<size_t>(kKeys));
  auto again = sub->take();
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.value().empty());
}

TEST(TransportKeepLastPerKey, FastddsToFastdds) { keep_last_per_key(Backend::fastdds, Backend::fastdds, 22); }
TEST(TransportKeepLastPerKey, CycloneToCyclone) { keep_last_per_key(Backend::cyclonedds, Backend::cyclonedds, 23); }
TEST(TransportKeepLastPerKey, FastddsToCyclone) { keep_last_per_key(Backend::fastdds, Backend::cyclonedds, 24); }
TEST(TransportKeepLastPerKey, CycloneToFastdds) { keep_last_per_key(Backend::cyclonedds, Backend::fastdds, 25); }

// String key (Heartbeat.service_name) across backends: instances are told apart by the string.
TEST(TransportKeepLastPerKey, StringKeyAcrossBackends) {
  for (auto [wb, rb, base] : {std::tuple{Backend::fastdds, Backend::cyclonedds, "keyed/hb_fc"},
                              std::tuple{Backend::cyclonedds, Backend::fastdds, "keyed/hb_cf"}}) {
    const std::string topic = unique_topic(base);
    SCOPED_TRACE(topic);
    auto wp = participant(wb, 26, "w");
    auto rp = participant(rb, 26, "r");
    auto sub = subscriber<msg::Heartbeat>(*rp, topic, qos_of(QosProfile::keyed_latest));
    auto pub = publisher<msg::Heartbeat>(*wp, topic, qos_of(QosProfile::keyed_latest));
    ASSERT_TRUE(pub->wait_for_matched(1, kDiscovery));
    ASSERT_TRUE(sub->wait_for_matched(1, kDiscovery));
    const std::vector<std::string> names{"scenario", "perception_fusion", "belief", "planner"};
    for (int round = 0; round < 3; ++round)
      for (const auto& n : names) {
        msg::Heartbeat h;
        h.service_name = n;
        h.step = round;
        h.state = "running";
        ASSERT_TRUE(pub->write(h).ok());
      }
    std::vector<Sample<msg::Heartbeat>> seen;
    ASSERT_TRUE(wait_until(
        [&] {
          auto r = sub->read();
          if (!r.ok()) return false;
          seen = r.value();
          return seen.size() == names.size() &&
                 std::all_of(seen.begin(), seen.end(), [](const auto& s) { return s.data.step == 2; });
        },
        std::chrono::steady_clock::now() + kDelivery));
    std::set<std::string> got;
    for (const auto& s : seen) got.insert(s.data.service_name);
    EXPECT_EQ(got, std::set<std::string>(names.begin(), names.end()));
  }
}

// ---------------------------------------------------------------------------------------------
// latched_command: a late-joining reader gets the last command (and only it), on every route.

TEST(TransportLatchedCommand, LateJoinerGetsTheLastCommandOnEveryRoute) {
  const int domain = 27;
  for (auto [wb, rb] : {std::pair{Backend::fastdds, Backend::fastdds}, std::pair{Backend::cyclonedds, Backend::cyclonedds},
                        std::pair{Backend::fastdds, Backend::cyclonedds}, std::pair{Backend::cyclonedds, Backend::fastdds}}) {
    const std::string topic = unique_topic("latched/" + std::string(to_string(wb)) + "_" + std::string(to_string(rb)));
    SCOPED_TRACE(topic);
    auto wp = participant(wb, domain, "w");
    auto pub = publisher<msg::ControlCommand>(*wp, topic, qos_of(QosProfile::latched_command));
    msg::ControlCommand last;
    for (int step = 0; step < 5; ++step) {
      last = random_sample<msg::ControlCommand>(static_cast<uint64_t>(step), 8);
      last.step = step;
      last.run_id = 7;  // one run and one EV: the newest command per (run, EV) is latched
      last.ev_id = "ev0";
      ASSERT_TRUE(pub->write(last).ok());
    }
    auto rp = participant(rb, domain, "r");  // joins after the writes
    auto sub = subscriber<msg::ControlCommand>(*rp, topic, qos_of(QosProfile::latched_command));
    std::vector<Sample<msg::ControlCommand>> got;
    ASSERT_TRUE(sub->wait_for_samples(got, 1, kDelivery)) << "late joiner got no history";
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].data, last) << to_text(got[0].data) << "\nvs\n" << to_text(last);
  }
}

// A finished run's instances, unregistered by the writer (a long-lived stage between runs), are
// no longer handed to late joiners; the live run's are (domain 34, every route).
TEST(TransportUnregister, LateJoinerGetsOnlyTheInstancesStillRegistered) {
  const int domain = 34;
  for (auto [wb, rb] : {std::pair{Backend::fastdds, Backend::fastdds}, std::pair{Backend::cyclonedds, Backend::cyclonedds},
                        std::pair{Backend::fastdds, Backend::cyclonedds}, std::pair{Backend::cyclonedds, Backend::fastdds}}) {
    const std::string topic = unique_topic("unreg/" + std::string(to_string(wb)) + "_" + std::string(to_string(rb)));
    SCOPED_TRACE(topic);
    auto wp = participant(wb, domain, "w");
    auto pub = publisher<msg::Opinion>(*wp, topic, qos_of(QosProfile::keyed_latest));
    for (uint32_t run : {1u, 2u})
      for (int32_t tp = 0; tp < 3; ++tp) {
        auto o = random_sample<msg::Opinion>(static_cast<uint64_t>(10 * run + static_cast<uint32_t>(tp)), 4);
        o.run_id = run;
        o.tp_id = tp;
        ASSERT_TRUE(pub->write(o).ok());
      }
    for (int32_t tp = 0; tp < 3; ++tp) {
      msg::Opinion key;
      key.run_id = 1;
      key.tp_id = tp;
      auto st = pub->unregister_instance(key);
      ASSERT_TRUE(st.ok()) << st.error().message;
    }
    auto rp = participant(rb, domain, "r");  // joins after the writes
    auto sub = subscriber<msg::Opinion>(*rp, topic, qos_of(QosProfile::keyed_latest));
    std::vector<Sample<msg::Opinion>> got;
    ASSERT_TRUE(sub->wait_for_samples(got, 3, kDelivery)) << "late joiner got " << got.size() << " of run 2's 3";
    // Nothing more comes (a deadline, not a sleep: run 1's history would arrive with run 2's).
    EXPECT_FALSE(sub->wait_for_samples(got, 4, 1s));
    for (const auto& g : got) EXPECT_EQ(g.data.run_id, 2u) << "tp " << g.data.tp_id;
  }
}

// Fast DDS keeps at most kMaxInstances (4096) instances per writer: the 4097th key's write fails
// while the earlier ones are registered, and succeeds once they are unregistered (domain 35).
TEST(TransportUnregister, FastddsInstanceSlotsAreFreedByUnregistering) {
  auto wp = participant(Backend::fastdds, 35, "w");
  auto pub = publisher<msg::Opinion>(*wp, unique_topic("unreg/slots"), qos_of(QosProfile::keyed_latest));
  constexpr int kSlots = 4096;
  msg::Opinion o;
  o.run_id = 1;
  for (int32_t tp = 0; tp < kSlots; ++tp) {
    o.tp_id = tp;
    ASSERT_TRUE(pub->write(o).ok()) << "tp " << tp;
  }
  o.tp_id = kSlots;
  EXPECT_FALSE(pub->write(o).ok()) << "a writer with every slot registered took one more key";
  for (int32_t tp = 0; tp < kSlots; ++tp) {
    o.tp_id = tp;
    ASSERT_TRUE(pub->unregister_instance(o).ok()) << "tp " << tp;
  }
  o.run_id = 2;
  for (int32_t tp = 0; tp < kSlots; ++tp) {
    o.tp_id = tp;
    ASSERT_TRUE(pub->write(o).ok()) << "run 2 tp " << tp << ": the unregistered slots were not freed";
  }
}

// ---------------------------------------------------------------------------------------------
// Callback mode: runs on a backend thread, exceptions are contained and counted.

// Within one process and one backend, delivery may run the callback synchronously inside write()
// on the writer's thread (Fast DDS intra-process delivery, Cyclone local delivery); across
// backends it always runs on a receive thread.
void callback_mode(Backend wb, Backend rb, int domain) {
  auto wp = participant(wb, domain, "w");
  auto rp = participant(rb, domain, "r");
  std::mutex m;
  std::condition_variable cv;
  std::vector<int64_t> steps;
  std::set<std::thread::id> threads;
  const Qos qos = qos_of(QosProfile::reliable);
  const std::string topic = unique_topic("cb/ego");
  auto sub = subscriber<msg::EgoState>(*rp, topic, qos, [&](const msg::EgoState& s, const SampleInfo& info) {
    EXPECT_GT(info.dds_source_timestamp_ns, 0);
    {
      std::lock_guard<std::mutex> lk(m);
      steps.push_back(s.step);
      threads.insert(std::this_thread::get_id());
    }
    cv.notify_all();
    if (s.step == 5) throw std::runtime_error("boom at step 5");
  });
  auto pub = publisher<msg::EgoState>(*wp, topic, qos);
  ASSERT_TRUE(pub->wait_for_matched(1, kDiscovery));
  ASSERT_TRUE(sub->wait_for_matched(1, kDiscovery));
  constexpr int kN = 20;
  for (int i = 0; i < kN; ++i) {
    msg::EgoState s;
    s.step = i;
    s.x_m = 1.5 * i;
    ASSERT_TRUE(pub->write(s).ok());
  }
  {
    std::unique_lock<std::mutex> lk(m);
    ASSERT_TRUE(cv.wait_for(lk, kDelivery, [&] { return steps.size() >= static_cast<size_t>(kN); }))
        << "callback saw " << steps.size() << "/" << kN;
    std::vector<int64_t> expected(kN);
    for (int i = 0; i < kN; ++i) expected[i] = i;
    EXPECT_EQ(steps, expected) << "in order, once each, including the samples after the throwing one";
    if (wb != rb) {
      EXPECT_EQ(threads.count(std::this_thread::get_id()), 0u) << "callback ran on the test thread";
    }
  }
  const auto st = sub->status();
  EXPECT_EQ(st.callback_errors, 1u);
  EXPECT_EQ(st.last_callback_error, "boom at step 5");
  auto polled = sub->take();
  ASSERT_TRUE(polled.ok());
  EXPECT_TRUE(polled.value().empty()) << "callback mode takes the samples itself";
}

TEST(TransportCallback, FastddsDeliversInOrderAndContainsExceptions) { callback_mode(Backend::fastdds, Backend::fastdds, 28); }
TEST(TransportCallback, CycloneDeliversInOrderAndContainsExceptions) {
  callback_mode(Backend::cyclonedds, Backend::cyclonedds, 29);
}
TEST(TransportCallback, AcrossBackendsRunsOnABackendThread) { callback_mode(Backend::fastdds, Backend::cyclonedds, 30); }

// ---------------------------------------------------------------------------------------------
// Errors

TEST(TransportErrors, UnknownBackendListsTheAvailableOnes) {
  auto p = make_participant("zenoh", 31);
  ASSERT_FALSE(p.ok());
  const std::string& m = p.error().message;
  EXPECT_NE(m.find("'zenoh'"), std::string::npos) << m;
  EXPECT_NE(m.find("fastdds"), std::string::npos) << m;
  EXPECT_NE(m.find("cyclonedds"), std::string::npos) << m;
  EXPECT_EQ(available_backends(), (std::vector<std::string>{"fastdds", "cyclonedds"}));
  auto b = parse_backend("FastDDS");
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("available: fastdds, cyclonedds"), std::string::npos) << b.error().message;
}

TEST(TransportErrors, ResolveBackendPrecedenceOptionThenEnvThenDefault) {
  EXPECT_EQ(resolve_backend(std::nullopt, nullptr).value(), Backend::fastdds);
  EXPECT_EQ(resolve_backend(std::string(""), "").value(), Backend::fastdds);
  EXPECT_EQ(resolve_backend(std::nullopt, "cyclonedds").value(), Backend::cyclonedds);
  EXPECT_EQ(resolve_backend(std::string("fastdds"), "cyclonedds").value(), Backend::fastdds);
  EXPECT_EQ(resolve_backend(std::string("cyclonedds"), "fastdds").value(), Backend::cyclonedds);
  auto bad_env = resolve_backend(std::nullopt, "opendds");
  ASSERT_FALSE(bad_env.ok());
  EXPECT_NE(bad_env.error().message.find("BFTSMPC_TRANSPORT"), std::string::npos) << bad_env.error().message;
  EXPECT_NE(bad_env.error().message.find("'opendds'"), std::string::npos) << bad_env.error().message;
  auto bad_opt = resolve_backend(std::string("rti"), "fastdds");
  ASSERT_FALSE(bad_opt.ok());
  EXPECT_NE(bad_opt.error().message.find("--transport"), std::string::npos) << bad_opt.error().message;
}

TEST(TransportErrors, DomainIdOutsideRangeIsRejected) {
  for (auto b : {Backend::fastdds, Backend::cyclonedds})
    for (int d : {-1, 102, 250}) {
      auto p = make_participant(b, d);
      ASSERT_FALSE(p.ok());
      EXPECT_NE(p.error().message.find("domain id " + std::to_string(d)), std::string::npos) << p.error().message;
      EXPECT_NE(p.error().message.find("0..101"), std::string::npos) << p.error().message;
    }
}

TEST(TransportErrors, QosProfileNames) {
  for (auto p : {QosProfile::state_stream, QosProfile::reliable, QosProfile::latched_command, QosProfile::keyed_latest})
    EXPECT_EQ(parse_qos_profile(to_string(p)).value(), p);
  auto bad = parse_qos_profile("fast");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("'fast'"), std::string::npos);
  EXPECT_EQ(qos_of(QosProfile::state_stream), (Qos{Reliability::best_effort, Durability::volatile_, 4}));
  EXPECT_EQ(qos_of(QosProfile::latched_command), (Qos{Reliability::reliable, Durability::transient_local, 1}));
  // transient_local on purpose (Cyclone volatile readers can drop a Fast DDS writer's first sample).
  EXPECT_EQ(qos_of(QosProfile::reliable), (Qos{Reliability::reliable, Durability::transient_local, 32}));
  EXPECT_EQ(Qos{}, qos_of(QosProfile::reliable));
}

void endpoint_errors(Backend b, int domain) {
  SCOPED_TRACE(std::string(to_string(b)));
  auto p = participant(b, domain, "errors");
  auto bad_name = p->create_publisher<msg::EgoState>("a.b", qos_of(QosProfile::reliable));
  ASSERT_FALSE(bad_name.ok());
  EXPECT_NE(bad_name.error().message.find("'a.b'"), std::string::npos) << bad_name.error().message;
  auto empty = p->create_subscriber<msg::EgoState>("", qos_of(QosProfile::reliable));
  ASSERT_FALSE(empty.ok());
  Qos q = qos_of(QosProfile::reliable);
  q.history_depth = 0;
  auto bad_depth = p->create_publisher<msg::EgoState>("err/ego", q);
  ASSERT_FALSE(bad_depth.ok());
  EXPECT_NE(bad_depth.error().message.find("history_depth 0"), std::string::npos) << bad_depth.error().message;
  auto ok = p->create_publisher<msg::EgoState>("err/ego", qos_of(QosProfile::reliable));
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  auto clash = p->create_subscriber<msg::ControlCommand>("err/ego", qos_of(QosProfile::reliable));
  ASSERT_FALSE(clash.ok());
  EXPECT_NE(clash.error().message.find("bftsmpc::wire::EgoState"), std::string::npos) << clash.error().message;
  EXPECT_NE(clash.error().message.find("bftsmpc::wire::ControlCommand"), std::string::npos) << clash.error().message;
  auto same_type = p->create_subscriber<msg::EgoState>("err/ego", qos_of(QosProfile::reliable));
  EXPECT_TRUE(same_type.ok());
}

TEST(TransportErrors, EndpointCreationFastdds) { endpoint_errors(Backend::fastdds, 32); }
TEST(TransportErrors, EndpointCreationCyclone) { endpoint_errors(Backend::cyclonedds, 33); }

// ---------------------------------------------------------------------------------------------
// Status, canonical topics, lifetime

TEST(TransportStatus, EndpointsListTopicsTypesMatchesAndCounters) {
  auto f = participant(Backend::fastdds, 34, "f");
  auto c = participant(Backend::cyclonedds, 34, "c");
  auto sub = c->create_subscriber(topics::ego_state);
  ASSERT_TRUE(sub.ok()) << sub.error().message;
  auto pub = f->create_publisher(topics::ego_state);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  ASSERT_TRUE((*pub)->wait_for_matched(1, kDiscovery));
  ASSERT_TRUE((*sub)->wait_for_matched(1, kDiscovery));
  // The canonical name is fixed, so a lingering endpoint of an earlier run could fake the match:
  // write until the first sample arrives (counted), then 3 more.
  std::vector<Sample<msg::EgoState>> got;
  uint64_t written = 0;
  ASSERT_TRUE(wait_until(
      [&] {
        msg::EgoState s;
        s.step = static_cast<int64_t>(written);
        if ((*pub)->write(s).ok()) ++written;
        return (*sub)->wait_for_samples(got, 1, 50ms);
      },
      std::chrono::steady_clock::now() + kDelivery));
  for (int i = 0; i < 3; ++i) {
    msg::EgoState s;
    s.step = static_cast<int64_t>(written);
    ASSERT_TRUE((*pub)->write(s).ok());
    ++written;
  }
  const size_t lost_before = got.empty() ? 0 : static_cast<size_t>(got.front().data.step);  // probes before the match
  ASSERT_TRUE((*sub)->wait_for_samples(got, written - lost_before, kDelivery))
      << "got " << got.size() << "/" << written - lost_before;
  auto fe = f->endpoints();
  ASSERT_EQ(fe.size(), 1u);
  EXPECT_EQ(fe[0].kind, EndpointKind::publisher);
  EXPECT_EQ(fe[0].topic, "bftsmpc/ego_state");
  EXPECT_EQ(fe[0].type_name, "bftsmpc::wire::EgoState");
  EXPECT_EQ(fe[0].matched, 1);
  EXPECT_EQ(fe[0].samples, written);
  EXPECT_EQ(fe[0].qos, qos_of(QosProfile::reliable));
  auto ce = c->endpoints();
  ASSERT_EQ(ce.size(), 1u);
  EXPECT_EQ(ce[0].kind, EndpointKind::subscriber);
  EXPECT_EQ(ce[0].samples, written - lost_before);
  EXPECT_EQ(ce[0].matched, 1);
  sub.value().reset();
  EXPECT_TRUE(c->endpoints().empty()) << "destroyed endpoints leave the list";
}

TEST(TransportStatus, BestEffortReaderMatchesReliableWriterAcrossBackends) {
  auto f = participant(Backend::fastdds, 35, "f");
  auto c = participant(Backend::cyclonedds, 35, "c");
  const std::string topic = unique_topic("be/ego");
  auto sub = subscriber<msg::EgoState>(*c, topic, qos_of(QosProfile::state_stream));
  auto pub = publisher<msg::EgoState>(*f, topic, qos_of(QosProfile::reliable));
  ASSERT_TRUE(pub->wait_for_matched(1, kDiscovery));
  ASSERT_TRUE(sub->wait_for_matched(1, kDiscovery));
  // Best effort may lose samples: keep publishing until one arrives.
  std::vector<Sample<msg::EgoState>> got;
  int64_t step = 0;
  ASSERT_TRUE(wait_until(
      [&] {
        msg::EgoState s;
        s.step = step++;
        (void)pub->write(s);
        auto r = sub->take();
        return r.ok() && !r.value().empty();
      },
      std::chrono::steady_clock::now() + kDelivery));
}

TEST(TransportLifetime, ParticipantMayBeDestroyedBeforeItsEndpoints) {
  for (auto b : {Backend::fastdds, Backend::cyclonedds}) {
    auto p = participant(b, 36, "p");
    const std::string topic = unique_topic("life/ego");
    auto sub = subscriber<msg::EgoState>(*p, topic, qos_of(QosProfile::reliable));
    auto pub = publisher<msg::EgoState>(*p, topic, qos_of(QosProfile::reliable));
    ASSERT_TRUE(pub->wait_for_matched(1, kDiscovery));
    p.reset();
    msg::EgoState s;
    s.step = 42;
    ASSERT_TRUE(pub->write(s).ok());
    std::vector<Sample<msg::EgoState>> got;
    ASSERT_TRUE(sub->wait_for_samples(got, 1, kDelivery));
    EXPECT_EQ(got[0].data.step, 42);
  }
}

TEST(TransportTopics, EveryCanonicalTopicMatchesAcrossBackends) {
  auto f = participant(Backend::fastdds, 37, "f");
  auto c = participant(Backend::cyclonedds, 37, "c");
  auto check = [&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::value_type;
    SCOPED_TRACE(std::string(topic.name));
    auto sub = c->create_subscriber(topic);
    ASSERT_TRUE(sub.ok()) << sub.error().message;
    auto pub = f->create_publisher(topic);
    ASSERT_TRUE(pub.ok()) << pub.error().message;
    ASSERT_TRUE((*pub)->wait_for_matched(1, kDiscovery));
    ASSERT_TRUE((*sub)->wait_for_matched(1, kDiscovery));
    // A volatile reader only gets samples written after it matched, and with the fixed canonical
    // name a lingering endpoint of an earlier run could fake the match: write until one arrives.
    T s = random_sample<T>(7, 1);
    std::vector<Sample<T>> got;
    ASSERT_TRUE(wait_until(
        [&] {
          EXPECT_TRUE((*pub)->write(s).ok());
          return (*sub)->wait_for_samples(got, 1, 50ms);
        },
        std::chrono::steady_clock::now() + kDelivery));
    for (const auto& g : got) EXPECT_EQ(g.data, s);
  };
  check(topics::scenario_step);
  check(topics::run_control);
  check(topics::run_summary);
  check(topics::ego_state);
  check(topics::tp_observation);
  check(topics::candidate_trajectories);
  check(topics::evidence);
  check(topics::opinion);
  check(topics::risk_assessment);
  check(topics::control_command);
  check(topics::heartbeat);
}

}  // namespace
}  // namespace bftsmpc::transport
