// Unit tests of the monitor's DDS-free core and of the generated JSON conversions.

#include <gtest/gtest.h>

#include <concepts>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "bftsmpc/monitor/canonical_topics.hpp"
#include "bftsmpc/monitor/msg_json.hpp"
#include "monitor_core.hpp"

namespace {

using namespace bftsmpc;
using namespace bftsmpc::monitor;

template <typename S>
concept Visitable = requires(S& s) {
  msg::visit_fields(s, [](std::string_view, auto&) {});
};

/// Fills every field (nested structs and sequences too) with seeded random values.
struct Filler {
  std::mt19937_64& rng;
  template <typename F>
  void operator()(std::string_view, F& f) {
    fill(f);
  }
  void fill(bool& b) { b = (rng() & 1u) != 0; }
  template <std::integral I>
  requires(!std::same_as<I, bool>) void fill(I& i) { i = static_cast<I>(rng()); }
  void fill(double& d) {
    const double scale[] = {1e-300, 1e-6, 1.0, 1e3, 1e300};
    d = std::uniform_real_distribution<double>(-1.0, 1.0)(rng) * scale[rng() % 5];
  }
  void fill(std::string& s) {
    s.clear();
    const size_t n = rng() % 12;
    for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(' ' + rng() % 95));
    if (rng() % 2) s += "\"\\\n\t\xc3\xa9";  // JSON escapes and a UTF-8 character
  }
  template <typename T, size_t N>
  void fill(std::array<T, N>& a) {
    for (auto& x : a) fill(x);
  }
  template <typename T>
  void fill(std::vector<T>& v) {
    v.resize(rng() % 4);
    for (auto& x : v) fill(x);
  }
  template <Visitable S>
  void fill(S& s) {
    msg::visit_fields(s, *this);
  }
};

TEST(MonitorCore, GeneratedJsonRoundTripsEveryCanonicalTopicType) {
  size_t types = 0;
  for_each_canonical_topic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::value_type;
    std::mt19937_64 rng(1234 + types++);
    for (int rep = 0; rep < 20; ++rep) {
      T in{};
      Filler{rng}.fill(in);
      const nlohmann::ordered_json j = in;
      const T out = nlohmann::ordered_json::parse(j.dump()).get<T>();
      EXPECT_TRUE(out == in) << topic.name << ": " << j.dump();
      const T out2 = nlohmann::json::parse(j.dump()).get<T>();
      EXPECT_TRUE(out2 == in) << topic.name;
    }
  });
  EXPECT_EQ(types, kNumCanonicalTopics);
  EXPECT_EQ(types, 12u);
}

TEST(MonitorCore, JsonFieldsAreTheIdlFieldsInIdlOrder) {
  msg::Heartbeat hb;
  hb.service_name = "planner";
  hb.counters = {{"solves", 3}};
  const nlohmann::ordered_json j = hb;
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys,
            (std::vector<std::string>{"source_timestamp_ns", "step", "run_id", "service_name", "state", "transport",
                                      "pid", "uptime_s", "counters", "last_error", "last_error_step", "ev_id"}));
  EXPECT_EQ(j["counters"][0]["name"], "solves");
  EXPECT_EQ(j["counters"][0]["value"], 3);
  EXPECT_THROW(nlohmann::json::object({{"step", 1}}).get<msg::Heartbeat>(), nlohmann::json::out_of_range);
}

TEST(MonitorCore, CdrSizeFollowsXcdr1Alignment) {
  // Counter: string (4 + len + NUL) then int64 aligned to 8; plus the 4-byte encapsulation.
  msg::Heartbeat hb{};
  // 2 x int64 = 16; run_id 16 + 4 = 20; service_name "ab": 20 + 4 + 3 = 27; state "": 27 -> 28 + 4 + 1
  // = 33; transport "": 33 -> 36 + 5 = 41; pid: 41 -> 44 + 4 = 48; uptime_s: 48 + 8 = 56;
  // counters (empty): 56 + 4 = 60; last_error "": 60 + 5 = 65; last_error_step: 65 -> 72 + 8 = 80;
  // ev_id "": 80 + 5 = 85.
  hb.service_name = "ab";
  EXPECT_EQ(cdr_size(hb), 4u + 85u);
  // One counter {"x", 1}: count 56 -> 60, name 60 + 4 + 2 = 66, value 66 -> 72 + 8 = 80,
  // last_error 80 + 5 = 85, last_error_step 85 -> 88 + 8 = 96, ev_id 96 + 5 = 101.
  hb.counters = {{"x", 1}};
  EXPECT_EQ(cdr_size(hb), 4u + 101u);
  msg::TpObservation obs{};  // 2 x int64, 3 x int32, double, string "", 5 doubles, double[4], 2 doubles
  // 16 + 12 = 28; time_s 28 -> 32 + 8 = 40; tp_kind 40 + 5 = 45; x_m 45 -> 48 + 5*8 = 88; cov 88 + 32 =
  // 120; length_m, width_m 120 + 16 = 136.
  EXPECT_EQ(cdr_size(obs), 4u + 136u);
}

TEST(MonitorCore, KeyTextNamesEveryKeyField) {
  msg::TpObservation obs{};
  obs.tp_id = 3;
  obs.source_id = 1;
  obs.run_id = 9;
  EXPECT_EQ(key_text(obs), "run_id=9,tp_id=3,source_id=1");
  msg::Heartbeat hb{};
  hb.service_name = "belief";
  hb.pid = 42;
  EXPECT_EQ(key_text(hb), "service_name=belief,pid=42");
  EXPECT_EQ(key_text(msg::EgoState{}), "run_id=0,ev_id=");
  msg::ControlCommand c{};
  c.run_id = 9;
  c.ev_id = "ev1";
  EXPECT_EQ(key_text(c), "run_id=9,ev_id=ev1");
}

TEST(MonitorCore, TopicStatsRateLatencyAndHistory) {
  const int64_t start = 1'000'000'000'000;
  TopicStats stats("bftsmpc/evidence", "bftsmpc::wire::Evidence", "keyed_latest", start);
  // One sample of late-join history (stamped before the start), then 10 live ones over 2 s with
  // 1 ms .. 10 ms latency, two keys.
  stats.record({start - 5'000'000'000, 3, start + 1'000, 100, "tp_id=1,source_id=0"});
  for (int i = 1; i <= 10; ++i) {
    const int64_t src = start + i * 100'000'000;
    stats.record(
        {src, 10 + i, src + i * 1'000'000, 200, i % 2 ? "tp_id=1,source_id=0" : "tp_id=2,source_id=0"});
  }
  const auto r = stats.take_report(start + 2'000'000'000, 2, 1, 0);
  EXPECT_EQ(r.samples, 11u);
  EXPECT_EQ(r.history_samples, 1u);
  EXPECT_EQ(r.samples_period, 10u);
  EXPECT_DOUBLE_EQ(r.period_s, 2.0);
  EXPECT_DOUBLE_EQ(r.rate_hz, 5.0);
  EXPECT_DOUBLE_EQ(r.bytes_per_s, 1000.0);
  EXPECT_EQ(r.latency_s.count, 10u);
  EXPECT_NEAR(r.latency_s.median, 5.5e-3, 1e-12);
  EXPECT_NEAR(r.latency_s.max, 10e-3, 1e-12);
  EXPECT_EQ(r.last_step, 20);
  EXPECT_EQ(r.first_step, 3);
  EXPECT_EQ(r.instances, 2u);
  EXPECT_EQ(r.matched_writers, 2);
  EXPECT_EQ(r.lost, 1u);
  ASSERT_TRUE(r.last_sample_age_s);
  EXPECT_NEAR(*r.last_sample_age_s, 2.0 - 1.01, 1e-9);

  // The next period starts empty but keeps the totals.
  const auto r2 = stats.take_report(start + 3'000'000'000, 2, 1, 0);
  EXPECT_EQ(r2.samples, 11u);
  EXPECT_EQ(r2.samples_period, 0u);
  EXPECT_DOUBLE_EQ(r2.rate_hz, 0.0);
  EXPECT_EQ(r2.latency_s.count, 0u);
  EXPECT_EQ(r2.last_step, 20);
}

TEST(MonitorCore, StepGapsPerKeyIgnoreNewRunsAndUntrackedTopics) {
  TopicStats stats("bftsmpc/opinion", "bftsmpc::wire::Opinion", "keyed_latest", 0);
  auto rec = [&](int64_t step, const char* key) { stats.record({1, step, 2, 10, key}); };
  rec(0, "tp_id=1");
  rec(1, "tp_id=1");
  rec(4, "tp_id=1");  // 2 and 3 missing
  rec(0, "tp_id=2");  // another key: its own baseline
  rec(1, "tp_id=2");
  rec(0, "tp_id=1");  // a new run
  rec(1, "tp_id=1");
  rec(1, "tp_id=1");  // a duplicate is no gap
  EXPECT_EQ(stats.take_report(1'000'000'000, 1, 0, 0).step_gaps, 2u);

  TopicStats hb("bftsmpc/heartbeat", "bftsmpc::wire::Heartbeat", "keyed_latest", 0,
                /*track_step_gaps=*/false);
  hb.record({1, 0, 2, 10, "service_name=planner"});
  hb.record({1, 9, 2, 10, "service_name=planner"});
  EXPECT_EQ(hb.take_report(1'000'000'000, 1, 0, 0).step_gaps, 0u);
}

TEST(MonitorCore, SampleWithoutSourceTimestampHasNoLatency) {
  TopicStats stats("bftsmpc/ego_state", "bftsmpc::wire::EgoState", "reliable", 1000);
  stats.record({0, 1, 2000, 50, ""});
  const auto r = stats.take_report(1'000'001'000, 0, 0, 0);
  EXPECT_EQ(r.samples_period, 1u);
  EXPECT_EQ(r.latency_s.count, 0u);
}

TEST(MonitorCore, ServiceTableKeepsNewestHeartbeatAndFlagsStale) {
  ServiceTable table;
  msg::Heartbeat hb{};
  hb.service_name = "planner";
  hb.state = "starting";
  table.update(hb, 1'000'000'000);
  hb.state = "running";
  table.update(hb, 2'000'000'000);
  hb.service_name = "belief";
  table.update(hb, 500'000'000);
  hb.service_name = "launcher";
  hb.state = "stopped";
  table.update(hb, 500'000'000);
  const auto all = table.report(4'000'000'000, 3.0);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[1].heartbeat.service_name, "launcher");
  EXPECT_FALSE(all[1].stale) << "a stopped service is silent on purpose";
  std::vector<ServiceReport> r{all[0], all[2]};
  EXPECT_EQ(r[0].heartbeat.service_name, "belief");  // sorted by name
  EXPECT_TRUE(r[0].stale);                           // 3.5 s old
  EXPECT_DOUBLE_EQ(r[0].age_s, 3.5);
  EXPECT_EQ(r[1].heartbeat.state, "running");
  EXPECT_FALSE(r[1].stale);
  EXPECT_EQ(r[1].heartbeats, 2u);
}

TEST(MonitorCore, ResolveTopicNameAcceptsFullAndShortNames) {
  const std::vector<std::string> names{"bftsmpc/ego_state", "bftsmpc/heartbeat"};
  EXPECT_EQ(*resolve_topic_name("bftsmpc/ego_state", names), "bftsmpc/ego_state");
  EXPECT_EQ(*resolve_topic_name("heartbeat", names), "bftsmpc/heartbeat");
  auto bad = resolve_topic_name("ego", names);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message,
            "unknown topic 'ego' (canonical topics: bftsmpc/ego_state, bftsmpc/heartbeat)");
}

Report sample_report() {
  Report r;
  r.transport = "cyclonedds";
  r.domain_id = 3;
  r.qos = "monitor";
  r.period_s = 1.0;
  r.elapsed_s = 5.0;
  r.stale_after_s = 3.0;
  TopicReport t;
  t.topic = "bftsmpc/ego_state";
  t.type_name = "bftsmpc::wire::EgoState";
  t.profile = "reliable";
  t.samples = 25;
  t.samples_period = 5;
  t.rate_hz = 5.0;
  t.bytes_per_s = 480.0;
  t.latency_s = summarize({0.0002, 0.0003});
  t.last_step = 24;
  t.instances = 1;
  t.matched_writers = 1;
  r.topics.push_back(t);
  TopicReport empty;
  empty.topic = "bftsmpc/opinion";
  empty.type_name = "bftsmpc::wire::Opinion";
  empty.profile = "keyed_latest";
  r.topics.push_back(empty);
  ServiceReport s;
  s.heartbeat.service_name = "planner";
  s.heartbeat.state = "degraded";
  s.heartbeat.transport = "fastdds";
  s.heartbeat.counters = {{"solves", 25}, {"fallbacks", 2}};
  s.heartbeat.last_error = "infeasible\nat step 20";
  s.heartbeat.last_error_step = 20;
  s.age_s = 4.2;
  s.stale = true;
  r.services.push_back(s);
  return r;
}

TEST(MonitorCore, JsonReportSchema) {
  const auto j = to_json(sample_report());
  EXPECT_EQ(j["monitor"]["transport"], "cyclonedds");
  EXPECT_EQ(j["monitor"]["domain_id"], 3);
  ASSERT_EQ(j["topics"].size(), 2u);
  EXPECT_EQ(j["topics"][0]["samples"], 25);
  EXPECT_EQ(j["topics"][0]["rate_hz"], 5.0);
  EXPECT_NEAR(j["topics"][0]["latency_s"]["median"].get<double>(), 0.00025, 1e-12);
  EXPECT_EQ(j["topics"][0]["latency_s"]["count"], 2);
  EXPECT_EQ(j["topics"][0]["last_step"], 24);
  EXPECT_TRUE(j["topics"][1]["latency_s"].is_null());
  EXPECT_TRUE(j["topics"][1]["last_step"].is_null());
  EXPECT_TRUE(j["topics"][1]["last_sample_age_s"].is_null());
  EXPECT_EQ(j["services"][0]["counters"]["fallbacks"], 2);
  EXPECT_EQ(j["services"][0]["stale"], true);
  EXPECT_EQ(j["services"][0]["last_error"], "infeasible\nat step 20");
}

TEST(MonitorCore, TableRendersRowsAndFlagsStaleServices) {
  const auto text = render_table(sample_report());
  EXPECT_NE(text.find("bftsmpc/ego_state                EgoState"), std::string::npos) << text;
  EXPECT_NE(text.find("0.25ms"), std::string::npos) << text;
  EXPECT_NE(text.find("4.2 STALE"), std::string::npos) << text;
  EXPECT_NE(text.find("solves=25 fallbacks=2"), std::string::npos) << text;
  EXPECT_NE(text.find("[step 20] infeasible at step 20"), std::string::npos) << "newline flattened:\n"
                                                                             << text;
  EXPECT_EQ(text.back(), '\n');
}


// ---------------------------------------------------------------------------------------------
// Discovery graph, QoS mismatches, beliefs, inter-arrival, --field

transport::Qos qos(transport::Reliability r, transport::Durability d, int64_t deadline_ns = 0) {
  transport::Qos q{r, d, 8};
  q.deadline_ns = deadline_ns;
  return q;
}

TEST(MonitorGraph, IncompatiblePoliciesAreTheRequestedMoreThanOffered) {
  using R = transport::Reliability;
  using D = transport::Durability;
  const auto rel_tl = qos(R::reliable, D::transient_local), be_vol = qos(R::best_effort, D::volatile_);
  EXPECT_TRUE(incompatible_policies(rel_tl, rel_tl).empty());
  EXPECT_TRUE(incompatible_policies(rel_tl, be_vol).empty()) << "a best-effort volatile reader matches anything";
  EXPECT_EQ(incompatible_policies(be_vol, rel_tl), (std::vector<std::string>{"reliability", "durability"}));
  EXPECT_EQ(incompatible_policies(qos(R::best_effort, D::transient_local), qos(R::reliable, D::volatile_)),
            (std::vector<std::string>{"reliability"}));
  // Deadline: 0 = infinite. The reader's period must be >= the writer's.
  EXPECT_EQ(incompatible_policies(rel_tl, qos(R::reliable, D::transient_local, 100)),
            (std::vector<std::string>{"deadline"}));
  EXPECT_EQ(incompatible_policies(qos(R::reliable, D::transient_local, 200), qos(R::reliable, D::transient_local, 100)),
            (std::vector<std::string>{"deadline"}));
  EXPECT_TRUE(incompatible_policies(qos(R::reliable, D::transient_local, 100), qos(R::reliable, D::transient_local, 100)).empty());
  EXPECT_TRUE(incompatible_policies(qos(R::reliable, D::transient_local, 100), rel_tl).empty());
}

TEST(MonitorGraph, MismatchesPairWritersAndReadersOfOneTopicOnly) {
  using R = transport::Reliability;
  using D = transport::Durability;
  transport::DiscoveredParticipant w{"p1", "scenario", "host", 11, {}}, r{"p2", "probe", "", 0, {}};
  w.endpoints.push_back({"w1", "p1", transport::EndpointKind::publisher, "bftsmpc/a", "T", qos(R::best_effort, D::volatile_)});
  w.endpoints.push_back({"w2", "p1", transport::EndpointKind::publisher, "bftsmpc/b", "T", qos(R::best_effort, D::volatile_)});
  r.endpoints.push_back({"r1", "p2", transport::EndpointKind::subscriber, "bftsmpc/a", "T", qos(R::reliable, D::volatile_)});
  r.endpoints.push_back({"r2", "p2", transport::EndpointKind::subscriber, "bftsmpc/c", "T", qos(R::reliable, D::volatile_)});
  const auto m = find_qos_mismatches({w, r});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].topic, "bftsmpc/a");
  EXPECT_EQ(m[0].writer, "scenario[11]/w1");
  EXPECT_EQ(m[0].reader, "probe/r1");
  EXPECT_EQ(m[0].policy, "reliability");
  const auto j = mismatches_to_json(m);
  EXPECT_EQ(j.dump(), R"([{"topic":"bftsmpc/a","writer":"scenario[11]/w1","reader":"probe/r1","policy":"reliability"}])");
}

TEST(MonitorGraph, ParticipantsJsonHasTheDocumentedKeys) {
  transport::DiscoveredParticipant p{"g", "planner", "vm", 42, {}};
  transport::Qos q = transport::qos_of(transport::QosProfile::keyed_latest);
  p.endpoints.push_back({"e", "g", transport::EndpointKind::publisher, "bftsmpc/control_command", "T", q});
  q.history_depth = 0;
  q.deadline_ns = 250'000'000;
  p.endpoints.push_back({"f", "g", transport::EndpointKind::subscriber, "bftsmpc/ego_state", "T", q});
  const auto j = participants_to_json({p});
  EXPECT_EQ(j[0]["name"], "planner");
  EXPECT_EQ(j[0]["host"], "vm");
  EXPECT_EQ(j[0]["pid"], 42);
  EXPECT_EQ(j[0]["endpoints"][0]["kind"], "writer");
  EXPECT_EQ(j[0]["endpoints"][0]["qos"].dump(),
            R"({"reliability":"reliable","durability":"transient_local","history":1,"deadline_s":null})");
  EXPECT_EQ(j[0]["endpoints"][1]["kind"], "reader");
  EXPECT_TRUE(j[0]["endpoints"][1]["qos"]["history"].is_null());
  EXPECT_EQ(j[0]["endpoints"][1]["qos"]["deadline_s"], 0.25);
  const auto text = render_graph({p}, {});
  EXPECT_NE(text.find("planner  host vm  pid 42  2 endpoint(s)"), std::string::npos) << text;
  EXPECT_NE(text.find("    reader bftsmpc/ego_state "), std::string::npos) << text;
  EXPECT_NE(text.find(" reliable transient_local history ? deadline 0.250s\n"), std::string::npos) << text;
}

TEST(MonitorGraph, ParticipantUserDataRoundTripsAndToleratesJunk) {
  transport::DiscoveredParticipant p;
  transport::parse_participant_user_data(transport::participant_user_data("belief", "host-1", 4711), p);
  EXPECT_EQ(p.name, "belief");
  EXPECT_EQ(p.host, "host-1");
  EXPECT_EQ(p.pid, 4711u);
  transport::DiscoveredParticipant q;
  q.name = "vendor-name";
  transport::parse_participant_user_data("garbage;pid=notanumber;x=y;;", q);
  EXPECT_EQ(q.name, "vendor-name");
  EXPECT_EQ(q.pid, 0u);
  const unsigned char g[16] = {0x01, 0x0f, 0, 0, 0, 0, 0, 0, 0, 0, 0xab, 0xcd, 0, 0, 0x01, 0xc1};
  EXPECT_EQ(transport::guid_text(g), "010f0000000000000000abcd.000001c1");
}

TEST(MonitorGraph, BeliefTableKeepsTheNewestPerTpAndRun) {
  BeliefTable t;
  msg::Opinion o;
  o.run_id = 7;
  o.tp_id = 2;
  o.step = 5;
  o.uncertainty = 0.3;
  o.conflict = 0.1;
  o.belief = {0.5, 0.2};
  o.plausibility = {0.8, 0.5};
  t.update(o);
  msg::Opinion older = o;
  older.step = 4;
  older.uncertainty = 0.9;
  t.update(older);  // an older step of the same run: ignored
  msg::RiskAssessment r;
  r.run_id = 7;
  r.tp_id = 2;
  r.step = 5;
  r.method = "tightening";
  r.candidates = {{1, 0.1, 0.56, false}, {0, 0.4, 0.68, true}};  // out of order on purpose
  t.update(r);
  auto rows = t.rows();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].mu, 0.3);
  EXPECT_EQ(rows[0].bel, (std::vector<double>{0.5, 0.2}));
  EXPECT_EQ(rows[0].beta, (std::vector<double>{0.4, 0.1}));
  EXPECT_EQ(rows[0].scale, (std::vector<double>{0.68, 0.56}));
  EXPECT_EQ(rows[0].active, (std::vector<bool>{true, false}));
  const auto j = beliefs_to_json(rows);
  for (const char* k : {"tp_id", "mu", "conflict", "bel", "pl", "beta", "scale", "active"}) EXPECT_TRUE(j[0].contains(k)) << k;
  EXPECT_EQ(j[0]["method"], "tightening");
  // A new run replaces the TP's row (its risk is not carried over).
  o.run_id = 8;
  o.step = 0;
  t.update(o);
  rows = t.rows();
  EXPECT_EQ(rows[0].run_id, 8u);
  EXPECT_FALSE(rows[0].has_risk);
  EXPECT_NE(render_beliefs(rows).find("    2     0  0.300    0.100  0.500 0.200"), std::string::npos) << render_beliefs(rows);
}

TEST(MonitorGraph, InterArrivalMinMeanMaxStd) {
  InterArrivalStats s;
  EXPECT_EQ(s.summary().count, 0u);
  for (int64_t t : {0LL, 100'000'000LL, 300'000'000LL, 400'000'000LL}) s.add_arrival(t);  // 0.1, 0.2, 0.1 s
  const auto a = s.summary();
  EXPECT_EQ(a.count, 3u);
  EXPECT_DOUBLE_EQ(a.min_s, 0.1);
  EXPECT_DOUBLE_EQ(a.max_s, 0.2);
  EXPECT_NEAR(a.mean_s, 0.4 / 3, 1e-12);
  EXPECT_NEAR(a.std_s, std::sqrt(((0.1 - 0.4 / 3) * (0.1 - 0.4 / 3) * 2 + (0.2 - 0.4 / 3) * (0.2 - 0.4 / 3)) / 2), 1e-12);
}

TEST(MonitorGraph, FieldPathsBecomeJsonPointersIntoTheEchoLine) {
  EXPECT_EQ(parse_field_path("step").value().to_string(), "/data/step");
  EXPECT_EQ(parse_field_path("data.belief.0").value().to_string(), "/data/belief/0");
  EXPECT_EQ(parse_field_path("belief.1").value().to_string(), "/data/belief/1");
  EXPECT_EQ(parse_field_path("latency_s").value().to_string(), "/latency_s");
  EXPECT_EQ(parse_field_path("/data/x_m").value().to_string(), "/data/x_m");
  EXPECT_EQ(parse_field_path("").error().message, "empty --field (e.g. --field step, --field data.belief)");
  EXPECT_EQ(parse_field_path("data..x").error().message, "bad --field 'data..x': empty component");
}

}  // namespace
