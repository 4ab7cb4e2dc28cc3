// planner service: the real bftsmpc-planner process answers a state with a command within its
// deadline, computing what scenario::PlanningStage computes in-process.
#include <gtest/gtest.h>

#include <cmath>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;

namespace {
const std::string kHighway = std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml";

struct PlannerFixture {
  explicit PlannerFixture(int domain) {
    dir = test::temp_dir("planner-" + std::to_string(domain));
    test::write_file(dir + "/planner.yaml", test::service_block(domain, "fastdds") +
                                                "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n  solver: {}\n");
    proc = std::make_unique<test::Process>(
        std::vector<std::string>{test::bin("bftsmpc-planner"), "--config", dir + "/planner.yaml"}, dir + "/planner.log");
    part = std::move(transport::make_participant("fastdds", domain).value());
    hb = std::make_unique<test::HeartbeatWatch>(*part);
    commands = std::make_unique<test::Collector<msg::ControlCommand>>(*part, topics::control_command);
    spec_pub = std::move(part->create_publisher(topics::run_spec).value());
    step_pub = std::move(part->create_publisher(topics::scenario_step).value());
    ego_pub = std::move(part->create_publisher(topics::ego_state).value());
    cand_pub = std::move(part->create_publisher(topics::candidate_trajectories).value());
    risk_pub = std::move(part->create_publisher(topics::risk_assessment).value());
  }
  ~PlannerFixture() {
    commands.reset();
    hb.reset();
  }
  std::string dir;
  std::unique_ptr<test::Process> proc;
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<test::HeartbeatWatch> hb;
  std::unique_ptr<test::Collector<msg::ControlCommand>> commands;
  std::unique_ptr<transport::Publisher<msg::RunSpec>> spec_pub;
  std::unique_ptr<transport::Publisher<msg::ScenarioStep>> step_pub;
  std::unique_ptr<transport::Publisher<msg::EgoState>> ego_pub;
  std::unique_ptr<transport::Publisher<msg::CandidateTrajectories>> cand_pub;
  std::unique_ptr<transport::Publisher<msg::RiskAssessment>> risk_pub;
};

/// Publishes step k's inputs; returns the EgoState source timestamp.
int64_t publish_step(PlannerFixture& f, const scenario::RunSpec& spec, const scenario::Observation& obs,
                     const std::vector<std::vector<belief::CandidateRisk>>& risk, uint32_t run_id) {
  for (const auto& tp : obs.tps) EXPECT_TRUE(f.cand_pub->write(service::encode_candidates(tp, spec, obs.step)).ok());
  for (std::size_t i = 0; i < risk.size(); ++i)
    EXPECT_TRUE(f.risk_pub->write(service::encode_risk(risk[i], belief::RiskMethod::inverse_plausibility, run_id,
                                                       obs.step, static_cast<int>(obs.tps[i].tp)))
                    .ok());
  msg::EgoState e = service::encode_ego(obs.ego, obs.last_applied, spec, obs.step, obs.time_s);
  e.source_timestamp_ns = service::wall_now_ns();
  EXPECT_TRUE(f.ego_pub->write(e).ok());
  msg::ScenarioStep s;
  s.step = obs.step;
  s.run_id = run_id;
  s.time_s = obs.time_s;
  for (const auto& tp : obs.tps) s.tp_ids.push_back(static_cast<int32_t>(tp.tp));
  EXPECT_TRUE(f.step_pub->write(s).ok());
  return e.source_timestamp_ns;
}

std::vector<std::vector<belief::CandidateRisk>> library_risk(scenario::FusionStage& fusion, const scenario::Scenario& sc,
                                                             const scenario::Observation& obs) {
  std::vector<std::vector<belief::CandidateRisk>> risk;
  auto opinions = fusion.fuse(obs.evidence);
  EXPECT_TRUE(opinions.ok());
  for (const auto& op : opinions.value())
    risk.push_back(
        belief::compute_risk(op.opinion, belief::RiskMethod::inverse_plausibility, scenario::risk_params(sc)).value());
  return risk;
}
}  // namespace

TEST(PlannerService, AnswersAStateWithTheLibrarysCommandWithinItsDeadline) {
  PlannerFixture f(55);
  auto sc = scenario::load_scenario(kHighway);
  ASSERT_TRUE(sc.ok());
  const scenario::RunSpec spec = test::run_spec_of(kHighway, "inverse_plausibility", 21);
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(21, kHighway, "inverse_plausibility")).ok());
  ASSERT_TRUE(f.hb->wait_ready("planner", 21, 20s)) << f.dir << "/planner.log";
  ASSERT_TRUE(f.step_pub->wait_for_matched(1, 10s));
  ASSERT_TRUE(f.ego_pub->wait_for_matched(1, 10s));
  scenario::World world(sc.value(), 1, scenario::cost_weights(sc.value()));
  auto fusion = scenario::FusionStage::create(spec).value();
  auto stage = scenario::PlanningStage::create(spec).value();
  for (int k = 0; k < 5; ++k) {
    scenario::Observation obs = world.observe();
    auto risk = library_risk(fusion, sc.value(), obs);
    const auto t0 = std::chrono::steady_clock::now();
    const int64_t ego_ts = publish_step(f, spec, obs, risk, 21);
    auto at = [k](const msg::ControlCommand& c) { return c.step == k; };
    ASSERT_TRUE(f.commands->wait_count(at, 1, 5s)) << "no command for step " << k;
    const double latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const msg::ControlCommand c = f.commands->matching(at).back();
    EXPECT_LT(latency_s, 0.2) << "step " << k << ": command after " << latency_s << " s (deadline 0.2 s)";
    EXPECT_LT(c.solve_time_s, 0.2);
    EXPECT_EQ(c.input_step, k);
    EXPECT_EQ(c.input_source_timestamp_ns, ego_ts);
    planner::PlanResult want = stage.plan(obs, risk);
    EXPECT_EQ(c.ax_mps2, want.u0(0)) << "step " << k;  // bit-exact: same inputs, same solver calls
    EXPECT_EQ(c.ay_mps2, want.u0(1)) << "step " << k;
    EXPECT_EQ(c.solver_status, planner::to_string(want.status));
    ASSERT_EQ(c.planned.size(), want.states.size());
    world.step({c.ax_mps2, c.ay_mps2});
  }
  EXPECT_EQ(f.proc->terminate(), 0);
}

// A non-finite applied input (u_{-1}) in ego_state is named in the heartbeat and never reaches
// the planner; the next valid ego_state of the same step is answered.
TEST(PlannerService, NonFiniteAppliedInputIsRejectedAndTheServiceKeepsRunning) {
  PlannerFixture f(59);
  auto sc = scenario::load_scenario(kHighway);
  ASSERT_TRUE(sc.ok());
  const scenario::RunSpec spec = test::run_spec_of(kHighway, "inverse_plausibility", 23);
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(23, kHighway, "inverse_plausibility")).ok());
  ASSERT_TRUE(f.hb->wait_ready("planner", 23, 20s));
  ASSERT_TRUE(f.step_pub->wait_for_matched(1, 10s));
  scenario::World world(sc.value(), 1, scenario::cost_weights(sc.value()));
  auto fusion = scenario::FusionStage::create(spec).value();
  scenario::Observation obs = world.observe();
  msg::EgoState bad = service::encode_ego(obs.ego, {std::nan(""), 0.0}, spec, obs.step, obs.time_s);
  ASSERT_TRUE(f.ego_pub->write(bad).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait(
      "planner", [](const msg::Heartbeat& x) { return x.last_error.find("applied input") != std::string::npos; }, 10s,
      &h))
      << h.last_error;
  EXPECT_NE(h.last_error.find("ego_state step 0: non-finite applied input (ax_mps2 nan"), std::string::npos)
      << h.last_error;
  auto risk = library_risk(fusion, sc.value(), obs);
  publish_step(f, spec, obs, risk, 23);
  EXPECT_TRUE(f.commands->wait_count([](const msg::ControlCommand& c) { return c.step == 0; }, 1, 5s));
  EXPECT_TRUE(f.proc->running());
  EXPECT_EQ(f.proc->terminate(), 0);
}

TEST(PlannerService, MalformedCandidatesGetADiagnosticAndTheServiceKeepsRunning) {
  PlannerFixture f(56);
  auto sc = scenario::load_scenario(kHighway);
  ASSERT_TRUE(sc.ok());
  const scenario::RunSpec spec = test::run_spec_of(kHighway, "inverse_plausibility", 22);
  ASSERT_TRUE(f.spec_pub->write(test::start_spec(22, kHighway, "inverse_plausibility")).ok());
  ASSERT_TRUE(f.hb->wait_ready("planner", 22, 20s));
  ASSERT_TRUE(f.step_pub->wait_for_matched(1, 10s));
  scenario::World world(sc.value(), 1, scenario::cost_weights(sc.value()));
  auto fusion = scenario::FusionStage::create(spec).value();
  scenario::Observation obs = world.observe();
  msg::CandidateTrajectories bad = service::encode_candidates(obs.tps[0], spec, 0);
  bad.candidates[1].points[3].x_m = std::nan("");
  ASSERT_TRUE(f.cand_pub->write(bad).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(f.hb->wait(
      "planner", [](const msg::Heartbeat& x) { return x.last_error.find("non-finite") != std::string::npos; }, 10s, &h))
      << h.last_error;
  EXPECT_NE(h.last_error.find("candidate_trajectories step 0 tp_id 0"), std::string::npos) << h.last_error;
  // The valid samples of the same step are then answered.
  auto risk = library_risk(fusion, sc.value(), obs);
  publish_step(f, spec, obs, risk, 22);
  EXPECT_TRUE(f.commands->wait_count([](const msg::ControlCommand& c) { return c.step == 0; }, 1, 5s));
  EXPECT_TRUE(f.proc->running());
  EXPECT_EQ(f.proc->terminate(), 0);
}
