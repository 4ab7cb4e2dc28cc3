// Hostile input on the wire (issue 14, item 2): a foreign writer on a service's input topic sends
// samples that break every invariant the codec and the service check (ids, sizes, NaN/Inf,
// masses, time going backwards, steps from the future, another run's id, oversize sequences),
// then bursts of 10 000 bad samples. The REAL service process must stay up, count every bad
// sample, rate-limit its warnings (log and heartbeat), answer the next valid sample exactly as
// the library does, and keep its memory bounded (VmRSS from /proc/PID/status, printed).
// DDS domains 17 (fusion) and 18 (belief).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/service/codec.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;

namespace {

const std::string kTwoSources = std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml";
const std::string kHighway = std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kBurst = 10000;
/// Growth of the resident set a service may show over the two bursts: the samples are small, so
/// anything of this order is a leak or unbounded buffering, not noise.
constexpr int64_t kMaxRssGrowthKb = 64 * 1024;

/// VmRSS of `pid` in kB, from /proc/PID/status; -1 if it cannot be read.
int64_t rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      int64_t kb = -1;
      in >> kb;
      return kb;
    }
    in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  return -1;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int64_t count_of(const std::string& text, const std::string& what) {
  int64_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

/// A named bad sample and the words of the diagnostic it must produce.
template <typename T>
struct Case {
  std::string name;
  T sample;
  std::string expected;
};

/// Sends each case alone and waits until the service's heartbeat names it in last_error.
template <typename T>
void expect_each_rejected(const std::vector<Case<T>>& cases, transport::Publisher<T>& pub, test::HeartbeatWatch& hb,
                          const std::string& service, const std::string& log) {
  for (const auto& c : cases) {
    ASSERT_TRUE(pub.write(c.sample).ok()) << c.name;
    msg::Heartbeat h;
    EXPECT_TRUE(hb.wait(
        service, [&](const msg::Heartbeat& x) { return x.last_error.find(c.expected) != std::string::npos; }, 20s, &h))
        << c.name << ": expected '" << c.expected << "', last error: '" << h.last_error << "' (log: " << log << ")";
  }
}

/// The foreign writer: its own participant on the service's domain, a writer on `topic` that
/// keeps all of a burst (reliable, KEEP_LAST 10 000 per instance) where the system's own writers
/// keep one sample per key.
template <typename T>
struct ForeignWriter {
  ForeignWriter(int domain, const transport::Topic<T>& topic) {
    part = std::move(transport::make_participant("fastdds", domain).value());
    transport::Qos qos = transport::qos_of(transport::QosProfile::reliable);
    qos.history_depth = kBurst;
    pub = std::move(part->template create_publisher<T>(topic.name, qos).value());
  }
  /// Writes kBurst samples as fast as the writer goes (at least the 10 000/s of the issue on this
  /// machine; the rate reached is printed), sample i = make(i), and waits until the service has
  /// acknowledged them. Returns the seconds the writes took.
  double burst(const std::function<T(int)>& make) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kBurst; ++i) EXPECT_TRUE(pub->write(make(i)).ok()) << "sample " << i;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(pub->wait_for_acknowledgments(60s)) << "the service did not acknowledge the burst";
    return s;
  }
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<transport::Publisher<T>> pub;
};

// --- perception_fusion (domain 17)

struct FusionTarget {
  FusionTarget() {
    dir = test::temp_dir("hostile-fusion");
    test::write_file(dir + "/fusion.yaml", test::service_block(17, "fastdds") + "fusion:\n  max_pending_steps: 16\n");
    proc = std::make_unique<test::Process>(
        std::vector<std::string>{test::bin("bftsmpc-fusion"), "--config", dir + "/fusion.yaml"}, dir + "/fusion.log");
    part = std::move(transport::make_participant("fastdds", 17).value());
    hb = std::make_unique<test::HeartbeatWatch>(*part);
    opinions = std::make_unique<test::Collector<msg::Opinion>>(*part, topics::opinion);
    spec_pub = std::move(part->create_publisher(topics::run_spec).value());
    step_pub = std::move(part->create_publisher(topics::scenario_step).value());
    ev_pub = std::move(part->create_publisher(topics::evidence).value());
  }
  ~FusionTarget() {
    opinions.reset();
    hb.reset();
  }
  void tick(int64_t k) {
    msg::ScenarioStep s;
    s.step = k;
    s.run_id = kRun;
    ASSERT_TRUE(step_pub->write(s).ok());
  }
  static constexpr uint32_t kRun = 41;
  std::string dir;
  std::unique_ptr<test::Process> proc;
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<test::HeartbeatWatch> hb;
  std::unique_ptr<test::Collector<msg::Opinion>> opinions;
  std::unique_ptr<transport::Publisher<msg::RunSpec>> spec_pub;
  std::unique_ptr<transport::Publisher<msg::ScenarioStep>> step_pub;
  std::unique_ptr<transport::Publisher<msg::Evidence>> ev_pub;
};

/// A valid scripted (mass_function) evidence sample of run FusionTarget::kRun: source 0 on TP 0.
msg::Evidence scripted(int64_t step) {
  msg::Evidence e;
  e.run_id = FusionTarget::kRun;
  e.step = step;
  e.tp_id = 0;
  e.source_id = 0;
  e.frame_size = 2;
  e.kind = "mass_function";
  e.focal_sets = {{1u, 0.2}, {2u, 0.3}, {3u, 0.5}};
  return e;
}

/// A valid measurement evidence sample: source 1 (the measurement source) on TP 1.
msg::Evidence measured(int64_t step) {
  msg::Evidence e;
  e.run_id = FusionTarget::kRun;
  e.step = step;
  e.tp_id = 1;
  e.source_id = 1;
  e.frame_size = 2;
  e.kind = "measurement";
  e.candidate_offsets_m = {0.1, 3.4};
  return e;
}

template <typename F>
msg::Evidence with(msg::Evidence e, F change) {
  change(e);
  return e;
}

std::vector<Case<msg::Evidence>> bad_evidence(int64_t now) {
  using E = msg::Evidence;
  std::vector<double> oversize(100000, 0.5);  // 800 kB of offsets where 2 are expected
  std::vector<msg::FocalMass> many(50000, msg::FocalMass{1u, 0.0});
  return {
      {"unknown tp_id", with(scripted(now), [](E& e) { e.tp_id = 99; }), "unknown tp_id 99"},
      {"negative tp_id", with(scripted(now), [](E& e) { e.tp_id = -3; }), "unknown tp_id -3"},
      {"unknown source_id", with(scripted(now), [](E& e) { e.source_id = 7; }), "unknown source_id 7"},
      {"wrong frame size", with(scripted(now), [](E& e) { e.frame_size = 9; }), "frame_size 9 but TP"},
      {"unknown kind", with(scripted(now), [](E& e) { e.kind = "rumour"; }), "kind 'rumour' unknown"},
      {"kind of another source", with(measured(now), [](E& e) { e.kind = "mass_function"; }), "but source"},
      {"NaN mass", with(scripted(now), [](E& e) { e.focal_sets[0].mass = kNaN; }), "nan of focal set 1 outside [0, 1]"},
      {"infinite mass", with(scripted(now), [](E& e) { e.focal_sets[1].mass = kInf; }), "inf of focal set 2 outside"},
      {"negative mass", with(scripted(now), [](E& e) { e.focal_sets[2].mass = -0.25; }), "-0.250000 of focal set 3"},
      {"wrong focal mask", with(scripted(now), [](E& e) { e.focal_sets[0].set_mask = 6u; }), "has mask 6, expected 1"},
      {"NaN offset", with(measured(now), [](E& e) { e.candidate_offsets_m[1] = kNaN; }), "offset 1 is nan"},
      {"infinite offset", with(measured(now), [](E& e) { e.candidate_offsets_m[0] = -kInf; }), "offset 0 is -inf"},
      {"oversize offsets", with(measured(now), [&](E& e) { e.candidate_offsets_m = oversize; }),
       "100000 offsets, expected 2"},
      {"oversize focal sets", with(scripted(now), [&](E& e) { e.focal_sets = many; }),
       "50000 focal sets, expected 3"},
      {"step from the future (beyond the run)", scripted(1'000'000'000'000), "step 1000000000000 outside the run's"},
      {"negative step", scripted(-5), "step -5 outside the run's steps 0..74"},
      {"step from the future (ahead of the player)", scripted(now + 40), "ahead of the newest scenario step"},
  };
}

/// The burst: every kind of bad evidence in turn, keys spread over 1000 tp_ids (a foreign writer
/// need not keep to the run's keys).
msg::Evidence burst_evidence(int i, int64_t now) {
  msg::Evidence e = i % 5 == 1 ? measured(now) : scripted(now);
  switch (i % 5) {
    case 0: e.tp_id = 100 + i % 1000; break;
    case 1: e.candidate_offsets_m[0] = kNaN; break;
    case 2: e.focal_sets[0].mass = -1.0; break;
    case 3: e.step = 500 + i; break;
    default: e.step = now + 20 + i % 50; break;  // from the future (> 16 steps ahead of the player)
  }
  return e;
}

}  // namespace

TEST(HostileInput, FusionSurvivesEveryInvalidEvidenceAndABurstThenFusesTheNextValidStep) {
  FusionTarget f;
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(FusionTarget::kRun, kTwoSources, "inverse_plausibility")).ok());
  ASSERT_TRUE(f.hb->wait_ready("perception_fusion", FusionTarget::kRun, 30s)) << "log: " << f.dir << "/fusion.log";
  ASSERT_TRUE(f.step_pub->wait_for_matched(1, 20s));
  ASSERT_TRUE(f.ev_pub->wait_for_matched(1, 20s));

  // The library's answer for the world's steps, sent by the "player" between the attacks.
  auto sc = scenario::load_scenario(kTwoSources);
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  scenario::World world(sc.value(), 3, scenario::cost_weights(sc.value()));
  auto lib = scenario::FusionStage::create(test::run_spec_of(kTwoSources, "inverse_plausibility", FusionTarget::kRun));
  ASSERT_TRUE(lib.ok());
  auto valid_step = [&](int64_t k) {
    scenario::Observation obs = world.observe();
    for (const auto& e : obs.evidence) ASSERT_TRUE(f.ev_pub->write(service::encode_evidence(e, FusionTarget::kRun, k)).ok());
    f.tick(k);
    auto expected = lib->fuse(obs.evidence);
    ASSERT_TRUE(expected.ok()) << expected.error().message;
    auto at_k = [k](const msg::Opinion& o) { return o.step == k && o.run_id == FusionTarget::kRun; };
    ASSERT_TRUE(f.opinions->wait_count(at_k, 2, 30s)) << "no opinions for step " << k << " (log: " << f.dir << ")";
    for (const auto& o : f.opinions->matching(at_k)) {
      ASSERT_LT(o.tp_id, 2);
      const auto& want = expected.value()[o.tp_id].opinion;
      ASSERT_EQ(o.focal_sets.size(), want.focal().size()) << "step " << k;
      for (std::size_t i = 0; i < want.focal().size(); ++i)
        EXPECT_EQ(o.focal_sets[i].mass, want.focal()[i].mass) << "step " << k << " tp " << o.tp_id;  // bit-exact
    }
    world.step({0.0, 0.0});
  };
  valid_step(0);
  valid_step(1);
  const int64_t rss0 = rss_kb(f.proc->pid());
  ASSERT_GT(rss0, 0);

  // Every invariant, one sample each: each named in the diagnostic, the service still up.
  expect_each_rejected(bad_evidence(1), *f.ev_pub, *f.hb, "perception_fusion", f.dir);
  msg::ScenarioStep far_tick;
  far_tick.run_id = FusionTarget::kRun;
  far_tick.step = 75;  // one past the run's last step
  ASSERT_TRUE(f.step_pub->write(far_tick).ok());
  EXPECT_TRUE(f.hb->wait("perception_fusion", [](const msg::Heartbeat& x) {
    return x.last_error.find("scenario_step step 75 outside the run's steps 0..74") != std::string::npos;
  }, 20s));
  // Time going backwards (a step already fused) and another run's id: counted, not fused.
  ASSERT_TRUE(f.ev_pub->write(scripted(0)).ok());
  ASSERT_TRUE(f.ev_pub->write(with(scripted(2), [](msg::Evidence& e) { e.run_id = 977; })).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait("perception_fusion", [](const msg::Heartbeat& x) {
    return test::HeartbeatWatch::counter(x, "stale_samples") >= 1 && test::HeartbeatWatch::counter(x, "foreign_samples") >= 1;
  }, 20s, &h)) << "stale " << test::HeartbeatWatch::counter(h, "stale_samples") << " foreign "
               << test::HeartbeatWatch::counter(h, "foreign_samples");
  ASSERT_TRUE(f.proc->running());

  // Two bursts: the service keeps up or drops, but its memory does not follow the attack.
  ForeignWriter<msg::Evidence> foreign(17, topics::evidence);
  ASSERT_TRUE(foreign.pub->wait_for_matched(1, 20s));
  std::vector<int64_t> rss{rss0};
  for (int b = 0; b < 2; ++b) {
    const double s = foreign.burst([](int i) { return burst_evidence(i, 1); });
    std::printf("[ burst ] fusion burst %d: %d samples in %.3f s (%.0f /s)\n", b + 1, kBurst, s, kBurst / s);
    valid_step(2 + b);  // after the burst was acknowledged: answered exactly
    rss.push_back(rss_kb(f.proc->pid()));
  }
  ASSERT_TRUE(f.proc->running()) << "the fusion died under the burst (log: " << f.dir << ")";
  ASSERT_TRUE(f.hb->wait("perception_fusion", [](const msg::Heartbeat& x) {
    return test::HeartbeatWatch::counter(x, "steps_fused") >= 4;
  }, 20s, &h));
  const int64_t bad = test::HeartbeatWatch::counter(h, "malformed_samples") + test::HeartbeatWatch::counter(h, "future_samples");
  const int64_t errors = test::HeartbeatWatch::counter(h, "errors");
  const int64_t suppressed = test::HeartbeatWatch::counter(h, "warnings_suppressed");
  std::printf("[ burst ] fusion: evidence_in %lld, malformed+future %lld, errors %lld, warnings_suppressed %lld; "
              "VmRSS kB before %lld, after burst 1 %lld, after burst 2 %lld\n",
              static_cast<long long>(test::HeartbeatWatch::counter(h, "evidence_in")), static_cast<long long>(bad),
              static_cast<long long>(errors), static_cast<long long>(suppressed), static_cast<long long>(rss[0]),
              static_cast<long long>(rss[1]), static_cast<long long>(rss[2]));
  EXPECT_GT(bad, 1000) << "the bursts' bad samples reach the service and are counted";
  EXPECT_GT(suppressed, 0) << "warnings beyond the rate limit are suppressed and counted";
  EXPECT_GE(errors, bad);
  for (std::size_t i = 1; i < rss.size(); ++i) EXPECT_LT(rss[i] - rss0, kMaxRssGrowthKb) << "after burst " << i;
  EXPECT_EQ(f.proc->terminate(), 0) << "clean exit on SIGTERM";
  // Rate-limited log: far fewer warning lines than bad samples (10 a second + the summaries).
  const std::string log = read_all(f.dir + "/fusion.log");
  const int64_t warn_lines = count_of(log, "[warning]");
  std::printf("[ burst ] fusion log: %lld warning lines for %lld errors\n", static_cast<long long>(warn_lines),
              static_cast<long long>(errors));
  EXPECT_LT(warn_lines, errors / 10) << "warnings are rate-limited";
  EXPECT_NE(log.find("further warnings suppressed"), std::string::npos);
}

// --- belief (domain 18)

namespace {

struct BeliefTarget {
  BeliefTarget() {
    dir = test::temp_dir("hostile-belief");
    test::write_file(dir + "/belief.yaml", test::service_block(18, "fastdds") + "belief:\n  method: from_run\n");
    proc = std::make_unique<test::Process>(
        std::vector<std::string>{test::bin("bftsmpc-belief"), "--config", dir + "/belief.yaml"}, dir + "/belief.log");
    part = std::move(transport::make_participant("fastdds", 18).value());
    hb = std::make_unique<test::HeartbeatWatch>(*part);
    risks = std::make_unique<test::Collector<msg::RiskAssessment>>(*part, topics::risk_assessment);
    spec_pub = std::move(part->create_publisher(topics::run_spec).value());
    op_pub = std::move(part->create_publisher(topics::opinion).value());
  }
  ~BeliefTarget() {
    risks.reset();
    hb.reset();
  }
  static constexpr uint32_t kRun = 42;
  std::string dir;
  std::unique_ptr<test::Process> proc;
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<test::HeartbeatWatch> hb;
  std::unique_ptr<test::Collector<msg::RiskAssessment>> risks;
  std::unique_ptr<transport::Publisher<msg::RunSpec>> spec_pub;
  std::unique_ptr<transport::Publisher<msg::Opinion>> op_pub;
};

msg::Opinion opinion(int64_t step, int tp = 0) {
  msg::Opinion o;
  o.run_id = BeliefTarget::kRun;
  o.step = step;
  o.tp_id = tp;
  o.frame_size = 2;
  o.focal_sets = {{1u, 0.25}, {2u, 0.15}, {3u, 0.6}};
  return o;
}

template <typename F>
msg::Opinion with(msg::Opinion o, F change) {
  change(o);
  return o;
}

std::vector<Case<msg::Opinion>> bad_opinions(int64_t now) {
  using O = msg::Opinion;
  std::vector<msg::FocalMass> many;
  for (uint32_t i = 0; i < 60000; ++i) many.push_back({1u + i % 3u, 0.5});  // 60 000 entries, sum 30 000
  return {
      {"unknown tp_id", with(opinion(now), [](O& o) { o.tp_id = 12; }), "unknown tp_id 12"},
      {"negative tp_id", with(opinion(now), [](O& o) { o.tp_id = -1; }), "unknown tp_id -1"},
      {"wrong frame size", with(opinion(now), [](O& o) { o.frame_size = 3; }), "frame_size 3 but TP"},
      {"focal set outside the frame", with(opinion(now), [](O& o) { o.focal_sets[0].set_mask = 4u; }),
       "focal set mask 4 outside the frame of 2"},
      {"empty focal set", with(opinion(now), [](O& o) { o.focal_sets[1].set_mask = 0u; }), "focal set mask 0 outside"},
      {"NaN mass", with(opinion(now), [](O& o) { o.focal_sets[0].mass = kNaN; }), "mass nan of focal set"},
      {"infinite mass", with(opinion(now), [](O& o) { o.focal_sets[2].mass = kInf; }), "mass inf of focal set"},
      {"negative mass", with(opinion(now), [](O& o) { o.focal_sets[1].mass = -0.15; }), "mass -0.15 of focal set"},
      {"masses not summing to 1", with(opinion(now), [](O& o) { o.focal_sets[2].mass = 0.9; }), "masses sum to 1."},
      {"oversize focal sets", with(opinion(now), [&](O& o) { o.focal_sets = many; }), "masses sum to 30000"},
      {"step from the future", opinion(1'000'000'000), "step 1000000000 outside the run's steps 0..74"},
      {"negative step", opinion(-1), "step -1 outside the run's steps 0..74"},
      {"time going backwards", opinion(now - 1), "is older than step " + std::to_string(now) + " already answered"},
  };
}

}  // namespace

TEST(HostileInput, BeliefSurvivesEveryInvalidOpinionAndABurstThenAnswersTheNextValidOne) {
  BeliefTarget f;
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(BeliefTarget::kRun, kHighway, "inverse_plausibility")).ok());
  ASSERT_TRUE(f.hb->wait_ready("belief", BeliefTarget::kRun, 30s)) << "log: " << f.dir << "/belief.log";
  ASSERT_TRUE(f.op_pub->wait_for_matched(1, 20s));
  auto sc = scenario::load_scenario(kHighway);
  ASSERT_TRUE(sc.ok());
  const auto params = scenario::risk_params(sc.value());
  auto valid = [&](int64_t k) {
    ASSERT_TRUE(f.op_pub->write(opinion(k)).ok());
    auto at = [k](const msg::RiskAssessment& r) { return r.step == k && r.tp_id == 0 && r.run_id == BeliefTarget::kRun; };
    ASSERT_TRUE(f.risks->wait_count(at, 1, 30s)) << "no risk for step " << k << " (log: " << f.dir << ")";
    auto op = belief::MassFunction::create(2, {{1u, 0.25}, {2u, 0.15}, {3u, 0.6}});
    ASSERT_TRUE(op.ok());
    auto want = belief::compute_risk(op.value(), belief::RiskMethod::inverse_plausibility, params);
    ASSERT_TRUE(want.ok());
    const msg::RiskAssessment got = f.risks->matching(at).back();
    ASSERT_EQ(got.candidates.size(), want->size());
    for (std::size_t i = 0; i < want->size(); ++i) {
      EXPECT_EQ(got.candidates[i].beta, (*want)[i].beta) << "step " << k << " candidate " << i;  // bit-exact
      EXPECT_EQ(got.candidates[i].ellipse_scale, (*want)[i].scale);
      EXPECT_EQ(got.candidates[i].active, (*want)[i].active);
    }
  };
  valid(5);
  const int64_t rss0 = rss_kb(f.proc->pid());
  ASSERT_GT(rss0, 0);
  expect_each_rejected(bad_opinions(5), *f.op_pub, *f.hb, "belief", f.dir);
  ASSERT_TRUE(f.op_pub->write(with(opinion(6), [](msg::Opinion& o) { o.run_id = 4242; })).ok());  // another run's
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait("belief", [](const msg::Heartbeat& x) {
    return test::HeartbeatWatch::counter(x, "foreign_samples") >= 1 && test::HeartbeatWatch::counter(x, "stale_samples") >= 1;
  }, 20s, &h));
  EXPECT_EQ(f.risks->matching([](const msg::RiskAssessment& r) { return r.run_id != BeliefTarget::kRun || r.step != 5; })
                .size(), 0u) << "no bad opinion was answered";

  ForeignWriter<msg::Opinion> foreign(18, topics::opinion);
  ASSERT_TRUE(foreign.pub->wait_for_matched(1, 20s));
  std::vector<int64_t> rss{rss0};
  for (int b = 0; b < 2; ++b) {
    const double s = foreign.burst([](int i) {
      msg::Opinion o = opinion(5);
      switch (i % 4) {
        case 0: o.tp_id = 50 + i % 1000; break;
        case 1: o.focal_sets[0].mass = kNaN; break;
        case 2: o.step = 4; break;  // backwards
        default: o.step = 100000 + i; break;  // beyond the run
      }
      return o;
    });
    std::printf("[ burst ] belief burst %d: %d samples in %.3f s (%.0f /s)\n", b + 1, kBurst, s, kBurst / s);
    valid(6 + b);
    rss.push_back(rss_kb(f.proc->pid()));
  }
  ASSERT_TRUE(f.proc->running()) << "the belief service died under the burst";
  ASSERT_TRUE(f.hb->wait("belief", [](const msg::Heartbeat& x) {
    return test::HeartbeatWatch::counter(x, "risk_out") >= 3;
  }, 20s, &h));
  const int64_t bad = test::HeartbeatWatch::counter(h, "malformed_samples") + test::HeartbeatWatch::counter(h, "stale_samples");
  const int64_t suppressed = test::HeartbeatWatch::counter(h, "warnings_suppressed");
  std::printf("[ burst ] belief: opinions_in %lld, malformed+stale %lld, errors %lld, warnings_suppressed %lld; "
              "VmRSS kB before %lld, after burst 1 %lld, after burst 2 %lld\n",
              static_cast<long long>(test::HeartbeatWatch::counter(h, "opinions_in")), static_cast<long long>(bad),
              static_cast<long long>(test::HeartbeatWatch::counter(h, "errors")), static_cast<long long>(suppressed),
              static_cast<long long>(rss[0]), static_cast<long long>(rss[1]), static_cast<long long>(rss[2]));
  EXPECT_GT(bad, 1000);
  EXPECT_GT(suppressed, 0);
  EXPECT_EQ(test::HeartbeatWatch::counter(h, "risk_out"), 3) << "only the three valid opinions were answered";
  for (std::size_t i = 1; i < rss.size(); ++i) EXPECT_LT(rss[i] - rss0, kMaxRssGrowthKb) << "after burst " << i;
  EXPECT_EQ(f.proc->terminate(), 0);
}
