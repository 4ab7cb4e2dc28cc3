// perception_fusion service: the real bftsmpc-fusion process, fed with DDS samples.
#include <gtest/gtest.h>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/service/codec.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;

namespace {

const std::string kTwoSources = std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml";

struct FusionFixture {
  explicit FusionFixture(int domain, const std::string& transport = "fastdds") {
    dir = test::temp_dir("fusion-" + std::to_string(domain));
    test::write_file(dir + "/fusion.yaml", test::service_block(domain, transport) + "fusion:\n  max_pending_steps: 16\n");
    proc = std::make_unique<test::Process>(
        std::vector<std::string>{test::bin("bftsmpc-fusion"), "--config", dir + "/fusion.yaml"}, dir + "/fusion.log");
    part = std::move(transport::make_participant("fastdds", domain).value());
    hb = std::make_unique<test::HeartbeatWatch>(*part);
    opinions = std::make_unique<test::Collector<msg::Opinion>>(*part, topics::opinion);
    spec_pub = std::move(part->create_publisher(topics::run_spec).value());
    step_pub = std::move(part->create_publisher(topics::scenario_step).value());
    ev_pub = std::move(part->create_publisher(topics::evidence).value());
  }
  ~FusionFixture() {
    opinions.reset();
    hb.reset();
  }
  void start(uint32_t run_id) {
    ASSERT_TRUE(spec_pub->write(test::start_spec(run_id, kTwoSources, "inverse_plausibility")).ok());
    ASSERT_TRUE(hb->wait_ready("perception_fusion", run_id, 20s)) << "log: " << dir << "/fusion.log";
    ASSERT_TRUE(step_pub->wait_for_matched(1, 10s));
  }
  void tick(int64_t k, uint32_t run_id) {
    msg::ScenarioStep s;
    s.step = k;
    s.run_id = run_id;
    ASSERT_TRUE(step_pub->write(s).ok());
  }
  std::string dir;
  std::unique_ptr<test::Process> proc;
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<test::HeartbeatWatch> hb;
  std::unique_ptr<test::Collector<msg::Opinion>> opinions;
  std::unique_ptr<transport::Publisher<msg::RunSpec>> spec_pub;
  std::unique_ptr<transport::Publisher<msg::ScenarioStep>> step_pub;
  std::unique_ptr<transport::Publisher<msg::Evidence>> ev_pub;
};

}  // namespace

TEST(FusionService, FusesTwoSourcesExactlyAsTheLibraryDoes) {
  FusionFixture f(50);
  f.start(11);
  auto sc = scenario::load_scenario(kTwoSources);
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  scenario::World world(sc.value(), 3, scenario::cost_weights(sc.value()));
  auto lib = scenario::FusionStage::create(test::run_spec_of(kTwoSources, "inverse_plausibility", 11));
  ASSERT_TRUE(lib.ok());
  for (int k = 0; k < 12; ++k) {
    scenario::Observation obs = world.observe();
    ASSERT_EQ(obs.evidence.size(), 4u);  // two sources x two TPs
    for (const auto& e : obs.evidence) ASSERT_TRUE(f.ev_pub->write(service::encode_evidence(e, 11, k)).ok());
    f.tick(k, 11);
    auto expected = lib->fuse(obs.evidence);
    ASSERT_TRUE(expected.ok()) << expected.error().message;
    auto at_k = [k](const msg::Opinion& o) { return o.step == k; };
    ASSERT_TRUE(f.opinions->wait_count(at_k, 2, 10s)) << "no opinions for step " << k;
    for (const auto& o : f.opinions->matching(at_k)) {
      ASSERT_LT(o.tp_id, 2);
      EXPECT_EQ(o.num_sources, 2u);
      const auto& want = expected.value()[o.tp_id].opinion;
      ASSERT_EQ(o.focal_sets.size(), want.focal().size());
      for (std::size_t i = 0; i < want.focal().size(); ++i) {
        EXPECT_EQ(o.focal_sets[i].set_mask, want.focal()[i].set);
        EXPECT_EQ(o.focal_sets[i].mass, want.focal()[i].mass) << "step " << k << " tp " << o.tp_id;  // bit-exact
      }
      EXPECT_EQ(o.uncertainty, want.uncertainty());
      EXPECT_GE(o.conflict, 0.0);
      for (int c = 0; c < 2; ++c) EXPECT_LE(o.belief[c], o.plausibility[c]);
    }
    world.step({0.0, 0.0});
  }
  EXPECT_EQ(f.proc->terminate(), 0) << "clean exit on SIGTERM";
}

TEST(FusionService, MalformedEvidenceGetsADiagnosticAndTheServiceKeepsRunning) {
  FusionFixture f(51);
  f.start(12);
  auto sc = scenario::load_scenario(kTwoSources);
  ASSERT_TRUE(sc.ok());
  msg::Evidence bad;
  bad.run_id = 12;
  bad.step = 0;
  bad.tp_id = 99;
  bad.source_id = 0;
  bad.frame_size = 2;
  ASSERT_TRUE(f.ev_pub->write(bad).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait(
      "perception_fusion", [](const msg::Heartbeat& x) { return x.last_error.find("unknown tp_id 99") != std::string::npos; },
      10s, &h))
      << "last error: " << h.last_error;
  EXPECT_GE(test::HeartbeatWatch::counter(h, "malformed_samples"), 1);
  msg::Evidence neg;  // a negative mass on a scripted source
  neg.run_id = 12;
  neg.kind = "mass_function";
  neg.step = 0;
  neg.tp_id = 0;
  neg.source_id = 0;
  neg.frame_size = 2;
  neg.focal_sets = {{1u, -0.5}, {2u, 0.5}, {3u, 1.0}};
  ASSERT_TRUE(f.ev_pub->write(neg).ok());
  EXPECT_TRUE(f.hb->wait(
      "perception_fusion", [](const msg::Heartbeat& x) { return x.last_error.find("outside [0, 1]") != std::string::npos; },
      10s, &h))
      << "last error: " << h.last_error;
  // Still working: a valid step gives opinions.
  scenario::World world(sc.value(), 1, scenario::cost_weights(sc.value()));
  scenario::Observation obs = world.observe();
  for (const auto& e : obs.evidence) ASSERT_TRUE(f.ev_pub->write(service::encode_evidence(e, 12, 0)).ok());
  f.tick(0, 12);
  EXPECT_TRUE(f.opinions->wait_count([](const msg::Opinion& o) { return o.step == 0; }, 2, 10s));
  EXPECT_TRUE(f.proc->running());
  EXPECT_EQ(f.proc->terminate(), 0);
}

// A long-lived fusion serves run after run: a stopped run's opinions are unregistered
// (RunPublisher), so a reader that joins later receives only the live run's, and the writer does
// not collect every run's instances (domain 52: the config test below never reaches DDS).
TEST(FusionService, AStoppedRunsOpinionsAreNotHandedToLateJoiners) {
  FusionFixture f(52);
  auto sc = scenario::load_scenario(kTwoSources);
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  auto rc_pub = std::move(f.part->create_publisher(topics::run_control).value());
  for (uint32_t run : {21u, 22u}) {
    f.start(run);
    scenario::World world(sc.value(), 1, scenario::cost_weights(sc.value()));
    for (const auto& e : world.observe().evidence) ASSERT_TRUE(f.ev_pub->write(service::encode_evidence(e, run, 0)).ok());
    f.tick(0, run);
    ASSERT_TRUE(f.opinions->wait_count([run](const msg::Opinion& o) { return o.run_id == run; }, 2, 10s))
        << "run " << run << ": no opinions; log: " << f.dir << "/fusion.log";
    if (run == 22u) break;
    msg::RunControl stop;
    stop.run_id = run;
    stop.command = "stop";
    ASSERT_TRUE(rc_pub->write(stop).ok());
    msg::Heartbeat h;
    ASSERT_TRUE(f.hb->wait(
        "perception_fusion",
        [](const msg::Heartbeat& x) { return test::HeartbeatWatch::counter(x, "instances_retired") >= 2; }, 10s, &h))
        << "instances_retired " << test::HeartbeatWatch::counter(h, "instances_retired");
  }
  auto late = std::move(transport::make_participant("fastdds", 52).value());
  test::Collector<msg::Opinion> joiner(*late, topics::opinion);
  ASSERT_TRUE(joiner.ok());
  EXPECT_TRUE(joiner.wait_count([](const msg::Opinion& o) { return o.run_id == 22u; }, 2, 10s)) << "the live run's";
  // A deadline, not a sleep: run 21's would come in the same history as run 22's.
  EXPECT_FALSE(joiner.wait_count([](const msg::Opinion& o) { return o.run_id == 21u; }, 1, 1s))
      << "a stopped run's opinions were handed to a late joiner";
  EXPECT_EQ(f.proc->terminate(), 0);
}

TEST(FusionService, RejectsAConfigWithUnknownAndMissingKeys) {
  const std::string dir = test::temp_dir("fusion-config");
  test::write_file(dir + "/bad.yaml", test::service_block(52, "fastdds") + "fusion:\n  max_pending_stepz: 3\n");
  test::Process p({test::bin("bftsmpc-fusion"), "--config", dir + "/bad.yaml"}, dir + "/log");
  ASSERT_TRUE(p.wait_exit(10s));
  EXPECT_EQ(p.exit_code(), 2);
  std::ifstream in(dir + "/log");
  std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("fusion.max_pending_stepz: unknown key"), std::string::npos) << log;
  EXPECT_NE(log.find("fusion.max_pending_steps: missing key"), std::string::npos) << log;
}
