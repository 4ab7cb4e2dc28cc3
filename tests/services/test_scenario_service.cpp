// scenario service: the real bftsmpc-scenario process in lockstep advances only on the command
// that answers its EV state; the test plays the three stage services.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/scenario/world.hpp"
#include "bftsmpc/service/codec.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;

namespace {
msg::Heartbeat ready_heartbeat(const std::string& name, uint32_t run_id) {
  msg::Heartbeat h;
  h.step = -1;
  h.service_name = name;
  h.state = "ready";
  h.run_id = run_id;
  h.counters = {{"run_id", static_cast<int64_t>(run_id)}};
  return h;
}
}  // namespace

TEST(ScenarioService, LockstepAdvancesOnlyOnTheCommandOfTheStep) {
  const int domain = 57;
  const uint32_t run_id = 777;
  const std::string dir = test::temp_dir("scenario-lockstep");
  test::write_file(dir + "/scenario.yaml",
                   test::service_block(domain, "fastdds") +
                       "scenario:\n  scenario: highway\n  method: inverse_plausibility\n  seed: -1\n  mode: lockstep\n"
                       "  step_timeout_s: 60\n  startup_timeout_s: 30\n  record: true\n  plots: false\n");
  auto part = std::move(transport::make_participant("fastdds", domain).value());
  auto part2 = std::move(transport::make_participant("cyclonedds", domain).value());  // the "planner" side
  test::Collector<msg::RunSpec> specs(*part, topics::run_spec);
  test::Collector<msg::ScenarioStep> steps(*part, topics::scenario_step);
  test::Collector<msg::ScenarioStep> steps2(*part2, topics::scenario_step);
  test::Collector<msg::EgoState> egos(*part2, topics::ego_state);
  test::Collector<msg::Evidence> evidence(*part, topics::evidence);
  test::Collector<msg::CandidateTrajectories> cands(*part2, topics::candidate_trajectories);
  test::HeartbeatWatch hb(*part);
  auto hb_pub = std::move(part->create_publisher(topics::heartbeat).value());
  auto cmd_pub = std::move(part2->create_publisher(topics::control_command).value());
  for (const char* s : {"perception_fusion", "belief", "planner"}) ASSERT_TRUE(hb_pub->write(ready_heartbeat(s, run_id)).ok());

  test::Process proc({test::bin("bftsmpc-scenario"), "--config", dir + "/scenario.yaml", "--out", dir + "/out",
                      "--run-id", std::to_string(run_id), "--no-plots"},
                     dir + "/scenario.log");
  ASSERT_TRUE(specs.wait_count([](const msg::RunSpec&) { return true; }, 1, 20s));
  const msg::RunSpec rs = specs.matching([](const msg::RunSpec&) { return true; }).back();
  EXPECT_EQ(rs.run_id, run_id);
  EXPECT_EQ(rs.method, "inverse_plausibility");
  EXPECT_EQ(rs.scenario, "highway") << "a name, not a path: the stage services open no file";
  EXPECT_EQ(rs.tps.size(), 2u);
  auto decoded = service::decode_run_spec(rs, {});
  EXPECT_TRUE(decoded.ok()) << decoded.error().message;

  auto step_is = [](int64_t k) { return [k](const msg::ScenarioStep& s) { return s.step == k; }; };
  ASSERT_TRUE(steps.wait_count(step_is(0), 1, 20s)) << dir << "/scenario.log";
  ASSERT_TRUE(egos.wait_count([](const msg::EgoState& e) { return e.step == 0; }, 1, 5s));
  EXPECT_TRUE(cands.wait_count([](const msg::CandidateTrajectories& c) { return c.step == 0; }, 2, 5s));
  EXPECT_TRUE(evidence.wait_count([](const msg::Evidence& e) { return e.step == 0; }, 2, 5s));
  const msg::EgoState ego0 = egos.matching([](const msg::EgoState& e) { return e.step == 0; }).back();
  const msg::ScenarioStep tick0 = steps.matching(step_is(0)).back();
  EXPECT_EQ(tick0.run_id, run_id);
  EXPECT_EQ(tick0.tp_ids, (std::vector<int32_t>{0, 1}));

  // No command: no step 1.
  EXPECT_FALSE(steps.wait_count(step_is(1), 1, 500ms));
  // A command for another EV state (stale input timestamp): still no step 1.
  msg::ControlCommand c;
  c.run_id = run_id;
  c.ev_id = "ev0";  // the single EV's
  c.step = 0;
  c.ax_mps2 = 1.0;
  c.ay_mps2 = 0.0;
  c.solver_status = "optimal";
  c.input_step = 0;
  c.input_source_timestamp_ns = ego0.source_timestamp_ns - 1;
  ASSERT_TRUE(cmd_pub->write(c).ok());
  EXPECT_FALSE(steps.wait_count(step_is(1), 1, 500ms));
  // The answer to step 0's state: the world advances by exactly that command.
  c.input_source_timestamp_ns = ego0.source_timestamp_ns;
  ASSERT_TRUE(cmd_pub->write(c).ok());
  ASSERT_TRUE(steps.wait_count(step_is(1), 1, 10s));
  ASSERT_TRUE(egos.wait_count([](const msg::EgoState& e) { return e.step == 1; }, 1, 5s));
  const msg::EgoState ego1 = egos.matching([](const msg::EgoState& e) { return e.step == 1; }).back();
  auto next = scenario::ego_dynamics({ego0.x_m, ego0.vx_mps, ego0.y_m, ego0.vy_mps}, {1.0, 0.0}, 0.2);
  EXPECT_EQ(ego1.x_m, next.x_m);
  EXPECT_EQ(ego1.vx_mps, next.vx_mps);
  EXPECT_EQ(ego1.ax_mps2, 1.0);
  EXPECT_TRUE(steps2.wait_count(step_is(1), 1, 5s)) << "the Cyclone DDS reader sees the ticks too";

  // A malformed command (non-finite) is reported, ignored, and the player keeps waiting.
  msg::ControlCommand bad = c;
  bad.step = 1;
  bad.ax_mps2 = std::nan("");
  bad.input_source_timestamp_ns = ego1.source_timestamp_ns;
  ASSERT_TRUE(cmd_pub->write(bad).ok());
  msg::Heartbeat h;
  EXPECT_TRUE(hb.wait(
      "scenario", [](const msg::Heartbeat& x) { return x.last_error.find("non-finite command") != std::string::npos; },
      10s, &h))
      << h.last_error;
  EXPECT_FALSE(steps.wait_count(step_is(2), 1, 300ms));
  c.step = 1;
  c.input_source_timestamp_ns = ego1.source_timestamp_ns;
  ASSERT_TRUE(cmd_pub->write(c).ok());
  ASSERT_TRUE(steps.wait_count(step_is(2), 1, 10s));

  // SIGTERM mid-run: the run is interrupted (exit 3) and the summary says so.
  EXPECT_EQ(proc.terminate(), 3);
  std::ifstream in(dir + "/out/summary.json");
  ASSERT_TRUE(in.good());
  nlohmann::json s;
  in >> s;
  EXPECT_FALSE(s["completed"].get<bool>());
  EXPECT_NE(s["reason"].get<std::string>().find("interrupted"), std::string::npos) << s["reason"];
  EXPECT_EQ(s["status"], "interrupted");
  EXPECT_EQ(s["interrupted_at_step"], 2) << "steps 0 and 1 ran";
  EXPECT_EQ(s["steps"], 2) << "the metrics of what ran";
}

TEST(ScenarioService, RealtimeReusesTheLastCommandWhenThePlannerIsLate) {
  const int domain = 58;
  const uint32_t run_id = 778;
  const std::string dir = test::temp_dir("scenario-realtime");
  test::write_file(dir + "/scenario.yaml",
                   test::service_block(domain, "fastdds") +
                       "scenario:\n  scenario: highway\n  method: tightening\n  seed: -1\n  mode: realtime\n"
                       "  step_timeout_s: 60\n  startup_timeout_s: 30\n  record: true\n  plots: false\n");
  auto part = std::move(transport::make_participant("fastdds", domain).value());
  test::Collector<msg::ScenarioStep> steps(*part, topics::scenario_step);
  test::Collector<msg::ScenarioStep> steps2(*part, topics::scenario_step);
  test::Collector<msg::EgoState> egos(*part, topics::ego_state);
  test::Collector<msg::Evidence> evidence(*part, topics::evidence);
  test::Collector<msg::CandidateTrajectories> cands(*part, topics::candidate_trajectories);
  test::HeartbeatWatch hb(*part);
  auto hb_pub = std::move(part->create_publisher(topics::heartbeat).value());
  auto cmd_pub = std::move(part->create_publisher(topics::control_command).value());
  for (const char* s : {"perception_fusion", "belief", "planner"}) ASSERT_TRUE(hb_pub->write(ready_heartbeat(s, run_id)).ok());
  test::Process proc({test::bin("bftsmpc-scenario"), "--config", dir + "/scenario.yaml", "--out", dir + "/out",
                      "--run-id", std::to_string(run_id), "--no-plots"},
                     dir + "/scenario.log");
  auto step_is = [](int64_t k) { return [k](const msg::ScenarioStep& s) { return s.step == k; }; };
  ASSERT_TRUE(steps.wait_count(step_is(0), 1, 20s)) << dir << "/scenario.log";
  // Nobody answers step 0: the wall clock moves the world on (5 Hz) with the last command.
  ASSERT_TRUE(steps.wait_count(step_is(1), 1, 3s));
  const auto t0 = steps.matching(step_is(0)).back().source_timestamp_ns;
  const auto t1 = steps.matching(step_is(1)).back().source_timestamp_ns;
  EXPECT_GE(t1 - t0, 150'000'000) << "step 1 only after the 0.2 s period";
  EXPECT_TRUE(hb.wait(
      "scenario", [](const msg::Heartbeat& h) { return test::HeartbeatWatch::counter(h, "reused_commands") >= 1; }, 5s));
  // A timely answer to step 1 is applied (step 2's EV state carries it as the last input).
  ASSERT_TRUE(egos.wait_count([](const msg::EgoState& e) { return e.step == 1; }, 1, 3s));
  const msg::EgoState ego1 = egos.matching([](const msg::EgoState& e) { return e.step == 1; }).back();
  msg::ControlCommand c;
  c.run_id = run_id;
  c.ev_id = "ev0";  // the single EV's
  c.step = 1;
  c.ax_mps2 = -0.5;
  c.solver_status = "optimal";
  c.input_step = 1;
  c.input_source_timestamp_ns = ego1.source_timestamp_ns;
  ASSERT_TRUE(cmd_pub->write(c).ok());
  ASSERT_TRUE(egos.wait_count([](const msg::EgoState& e) { return e.step == 2; }, 1, 3s));
  EXPECT_EQ(egos.matching([](const msg::EgoState& e) { return e.step == 2; }).back().ax_mps2, -0.5);
  // Nothing answers after that: 0.5 s (emergency_after_s) after the last command, the player
  // applies the emergency braking input of the planner's fallback, computed from the EV state.
  EXPECT_TRUE(hb.wait(
      "scenario", [](const msg::Heartbeat& h) { return test::HeartbeatWatch::counter(h, "emergency_commands") >= 1; },
      10s));
  const auto cfg = test::run_spec_of(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml", "tightening", run_id).planner;
  bool braked = false;
  for (int64_t j = 2; j < 12 && !braked; ++j) {
    if (!egos.wait_count([j](const msg::EgoState& e) { return e.step == j + 1; }, 1, 5s)) break;
    const msg::EgoState ej = egos.matching([j](const msg::EgoState& e) { return e.step == j; }).back();
    const msg::EgoState next = egos.matching([j](const msg::EgoState& e) { return e.step == j + 1; }).back();
    const auto x = service::decode_ego(ej).value();
    const Eigen::Vector2d u = planner::emergency_brake_input(cfg, {x.x_m, x.vx_mps, x.y_m, x.vy_mps});
    braked = next.ax_mps2 == u(0) && next.ay_mps2 == u(1) && next.ax_mps2 != -0.5;
  }
  EXPECT_TRUE(braked) << "an EV state after the timeout carries the emergency input as the last applied one";
  EXPECT_EQ(proc.terminate(), 3);
  std::ifstream in(dir + "/out/summary.json");
  nlohmann::json s;
  in >> s;
  EXPECT_EQ(s["mode"], "realtime");
  EXPECT_GE(s["reused_commands"].get<int>(), 1);
  EXPECT_GE(s["emergency_commands"].get<int>(), 1);
}
