// belief service: the real bftsmpc-belief process applies each method to DDS opinions.
#include <gtest/gtest.h>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/service/codec.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;

namespace {
const std::string kHighway = std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml";

struct BeliefFixture {
  explicit BeliefFixture(int domain) {
    dir = test::temp_dir("belief-" + std::to_string(domain));
    test::write_file(dir + "/belief.yaml", test::service_block(domain, "cyclonedds") + "belief:\n  method: from_run\n");
    proc = std::make_unique<test::Process>(
        std::vector<std::string>{test::bin("bftsmpc-belief"), "--config", dir + "/belief.yaml"}, dir + "/belief.log");
    part = std::move(transport::make_participant("fastdds", domain).value());  // mixed on purpose
    hb = std::make_unique<test::HeartbeatWatch>(*part);
    risks = std::make_unique<test::Collector<msg::RiskAssessment>>(*part, topics::risk_assessment);
    rc_pub = std::move(part->create_publisher(topics::run_control).value());
    spec_pub = std::move(part->create_publisher(topics::run_spec).value());
    op_pub = std::move(part->create_publisher(topics::opinion).value());
  }
  ~BeliefFixture() {
    risks.reset();
    hb.reset();
  }
  std::string dir;
  std::unique_ptr<test::Process> proc;
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<test::HeartbeatWatch> hb;
  std::unique_ptr<test::Collector<msg::RiskAssessment>> risks;
  std::unique_ptr<transport::Publisher<msg::RunControl>> rc_pub;
  std::unique_ptr<transport::Publisher<msg::RunSpec>> spec_pub;
  std::unique_ptr<transport::Publisher<msg::Opinion>> op_pub;
};
}  // namespace

TEST(BeliefService, AppliesEachMethodAsTheLibraryDoes) {
  BeliefFixture f(53);
  auto sc = scenario::load_scenario(kHighway);
  ASSERT_TRUE(sc.ok());
  const auto params = scenario::risk_params(sc.value());
  // An uncertain opinion with a non-singleton focal set: every method gives a distinct answer.
  auto op = belief::MassFunction::create(2, {{1u, 0.25}, {2u, 0.15}, {3u, 0.6}});
  ASSERT_TRUE(op.ok());
  uint32_t run_id = 100;
  int64_t step = 0;
  for (belief::RiskMethod m : belief::all_risk_methods()) {
    if (run_id > 100) ASSERT_TRUE(f.rc_pub->write(test::stop_command(run_id)).ok());  // one run at a time
    ++run_id;
    ASSERT_TRUE(f.spec_pub->write(test::start_spec(run_id, kHighway, std::string(belief::to_string(m)))).ok());
    ASSERT_TRUE(f.hb->wait_ready("belief", run_id, 20s)) << belief::to_string(m);
    msg::Opinion o = service::encode_opinion({op.value(), 0.0, 1}, run_id, step, 1);
    ASSERT_TRUE(f.op_pub->write(o).ok());
    auto at = [step](const msg::RiskAssessment& r) { return r.step == step && r.tp_id == 1; };
    ASSERT_TRUE(f.risks->wait_count(at, 1, 10s)) << belief::to_string(m);
    const msg::RiskAssessment got = f.risks->matching(at).back();
    EXPECT_EQ(got.method, belief::to_string(m));
    auto want = belief::compute_risk(op.value(), m, params);
    ASSERT_TRUE(want.ok());
    ASSERT_EQ(got.candidates.size(), want->size());
    for (std::size_t i = 0; i < want->size(); ++i) {
      EXPECT_EQ(got.candidates[i].beta, (*want)[i].beta) << belief::to_string(m) << " candidate " << i;
      EXPECT_EQ(got.candidates[i].ellipse_scale, (*want)[i].scale) << belief::to_string(m);
      EXPECT_EQ(got.candidates[i].active, (*want)[i].active) << belief::to_string(m);
    }
    ++step;
  }
  EXPECT_EQ(f.proc->terminate(), 0);
}

TEST(BeliefService, MalformedOpinionGetsADiagnosticAndTheServiceKeepsRunning) {
  BeliefFixture f(54);
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(7, kHighway, "tightening")).ok());
  ASSERT_TRUE(f.hb->wait_ready("belief", 7, 20s));
  msg::Opinion bad;  // masses sum to 1.5
  bad.run_id = 7;
  bad.step = 3;
  bad.tp_id = 0;
  bad.frame_size = 2;
  bad.focal_sets = {{1u, 0.5}, {3u, 1.0}};
  ASSERT_TRUE(f.op_pub->write(bad).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait(
      "belief", [](const msg::Heartbeat& x) { return test::HeartbeatWatch::counter(x, "malformed_samples") >= 1; }, 10s,
      &h));
  EXPECT_NE(h.last_error.find("opinion step 3 tp_id 0"), std::string::npos) << h.last_error;
  EXPECT_EQ(h.last_error_step, 3);
  auto op = belief::MassFunction::create(2, {{1u, 0.5}, {3u, 0.5}});
  ASSERT_TRUE(f.op_pub->write(service::encode_opinion({op.value(), 0.0, 1}, 7, 4, 0)).ok());
  EXPECT_TRUE(f.risks->wait_count([](const msg::RiskAssessment& r) { return r.step == 4; }, 1, 10s));
  EXPECT_EQ(f.risks->matching([](const msg::RiskAssessment& r) { return r.step == 3; }).size(), 0u);
  EXPECT_EQ(f.proc->terminate(), 0);
}

// Isolated runs: while serving run 21 the service ignores (and counts) the samples and the run
// spec of run 22; after run 21 stops it serves run 22, which waited.
TEST(BeliefService, ServesOneRunAtATimeAndIgnoresSamplesOfAnotherRun) {
  BeliefFixture f(93);
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(21, kHighway, "tightening")).ok());
  ASSERT_TRUE(f.hb->wait_ready("belief", 21, 20s));
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(22, kHighway, "all")).ok());
  auto op = belief::MassFunction::create(2, {{1u, 0.5}, {3u, 0.5}}).value();
  ASSERT_TRUE(f.op_pub->write(service::encode_opinion({op, 0.0, 1}, 22, 0, 0)).ok());  // another run's
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait(
      "belief",
      [](const msg::Heartbeat& x) {
        return test::HeartbeatWatch::counter(x, "foreign_samples") >= 1 &&
               test::HeartbeatWatch::counter(x, "foreign_run_specs") >= 1;
      },
      10s, &h))
      << h.last_error;
  EXPECT_EQ(h.run_id, 21u);
  EXPECT_NE(h.last_error.find("run_spec of run 22 while serving run 21"), std::string::npos) << h.last_error;
  ASSERT_TRUE(f.op_pub->write(service::encode_opinion({op, 0.0, 1}, 21, 0, 0)).ok());
  ASSERT_TRUE(f.risks->wait_count([](const msg::RiskAssessment& r) { return r.run_id == 21; }, 1, 10s));
  EXPECT_EQ(f.risks->matching([](const msg::RiskAssessment& r) { return r.run_id == 22; }).size(), 0u);
  EXPECT_EQ(f.risks->matching([](const msg::RiskAssessment& r) { return r.run_id == 21; }).front().method, "tightening");
  ASSERT_TRUE(f.rc_pub->write(test::stop_command(21)).ok());
  ASSERT_TRUE(f.hb->wait_ready("belief", 22, 20s)) << "the waiting run starts after the stop";
  ASSERT_TRUE(f.op_pub->write(service::encode_opinion({op, 0.0, 1}, 22, 1, 0)).ok());
  ASSERT_TRUE(f.risks->wait_count([](const msg::RiskAssessment& r) { return r.run_id == 22 && r.step == 1; }, 1, 10s));
  EXPECT_EQ(f.risks->matching([](const msg::RiskAssessment& r) { return r.run_id == 22; }).back().method, "all");
  EXPECT_EQ(f.proc->terminate(), 0);
}

// A service started with --run-id serves only those runs (as the launcher starts them), so a
// second launcher's run on the same domain is never taken.
TEST(BeliefService, WithRunIdsServesOnlyThoseRuns) {
  const int domain = 94;
  const std::string dir = test::temp_dir("belief-runid");
  test::write_file(dir + "/belief.yaml", test::service_block(domain, "fastdds") + "belief:\n  method: from_run\n");
  test::Process proc({test::bin("bftsmpc-belief"), "--config", dir + "/belief.yaml", "--run-id", "31"},
                     dir + "/belief.log");
  auto part = std::move(transport::make_participant("fastdds", domain).value());
  test::HeartbeatWatch hb(*part);
  auto spec_pub = std::move(part->create_publisher(topics::run_spec).value());
  ASSERT_TRUE(spec_pub->write(test::start_spec(30, kHighway, "all")).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(hb.wait(
      "belief", [](const msg::Heartbeat& x) { return test::HeartbeatWatch::counter(x, "foreign_run_specs") >= 1; }, 20s,
      &h));
  EXPECT_EQ(h.run_id, 0u) << "run 30 is not one of this service's runs";
  ASSERT_TRUE(spec_pub->write(test::start_spec(31, kHighway, "all")).ok());
  EXPECT_TRUE(hb.wait_ready("belief", 31, 20s));
  EXPECT_EQ(proc.terminate(), 0);
}
