// Several EVs over DDS (docs/services.md "Several ego vehicles"): a planner started with --ev
// plans only its EV and names it; `bftsmpc run` of each two-EV scenario (one planner process per
// EV, lockstep) equals the in-process multi-EV run exactly (summary and recording); bad input
// names the value. Domain ids 33..35, one per test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "in_process_reference.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

std::string scenario_path(const std::string& name) { return std::string(BFTSMPC_SCENARIOS_DIR) + "/" + name + ".yaml"; }

scenario::Scenario load(const std::string& name) {
  auto sc = scenario::load_scenario(scenario_path(name));
  if (!sc) throw std::runtime_error(sc.error().message);
  return sc.value();
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  json j;
  if (in) in >> j;
  return j;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const char* const kPlannerConfig = "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n  solver: {}\n";

}  // namespace

// Two planners on one domain, --ev ev1 and --ev ev7, get the run spec of two_ev_highway: ev7 fails
// naming the EV and the run's EVs; ev1 announces its EV, ignores ev0's ego_state and answers its
// own with ev_id ev1 and the command of the in-process pipeline of ev1. Then a player with the
// planners of ev0 and ev7 only refuses its run naming both problems.
TEST(TwoEvServices, PlannerWithEvPlansOnlyItsEvAndNamesIt) {
  const int domain = 33;
  const uint32_t run_id = 331;
  const std::string dir = test::temp_dir("two-ev-planner");
  test::write_file(dir + "/planner.yaml", test::service_block(domain, "fastdds") + kPlannerConfig);
  test::Process ev1({test::bin("bftsmpc-planner"), "--config", dir + "/planner.yaml", "--ev", "ev1"}, dir + "/ev1.log");
  test::Process ev7({test::bin("bftsmpc-planner"), "--config", dir + "/planner.yaml", "--ev", "ev7"}, dir + "/ev7.log");
  auto part = std::move(transport::make_participant("fastdds", domain).value());
  test::Collector<msg::Heartbeat> hb(*part, topics::heartbeat);
  test::Collector<msg::ControlCommand> commands(*part, topics::control_command);
  auto spec_pub = std::move(part->create_publisher(topics::run_spec).value());
  auto step_pub = std::move(part->create_publisher(topics::scenario_step).value());
  auto ego_pub = std::move(part->create_publisher(topics::ego_state).value());
  auto cand_pub = std::move(part->create_publisher(topics::candidate_trajectories).value());
  auto risk_pub = std::move(part->create_publisher(topics::risk_assessment).value());

  const scenario::Scenario sc = load("two_ev_highway");
  const auto method = belief::RiskMethod::inverse_plausibility;
  const scenario::RunSpec run = scenario::make_multi_ev_run_spec(sc, method, sc.planner.size_law, sc.seed,
                                                                 scenario::RunMode::lockstep, run_id);
  ASSERT_EQ(run.evs.size(), 2u);
  msg::RunSpec m = service::encode_run_spec(run);
  m.source_timestamp_ns = service::wall_now_ns();
  ASSERT_TRUE(spec_pub->write(m).ok());

  auto of = [](const char* ev) {
    return [ev](const msg::Heartbeat& h) { return h.service_name == "planner" && h.ev_id == ev; };
  };
  const auto ready = [&](const msg::Heartbeat& h) {
    return of("ev1")(h) && h.state == "ready" && test::HeartbeatWatch::counter(h, "run_id") == static_cast<int64_t>(run_id);
  };
  ASSERT_TRUE(hb.wait_count(ready, 1, 20s)) << dir << "/ev1.log";
  const msg::Heartbeat h1 = hb.matching(ready).back();
  EXPECT_EQ(test::HeartbeatWatch::counter(h1, "shard_index"), 2);  // ev1 is EV 2 of 2
  EXPECT_EQ(test::HeartbeatWatch::counter(h1, "shard_count"), 2);
  const auto failed = [&](const msg::Heartbeat& h) { return of("ev7")(h) && h.state == "failed"; };
  ASSERT_TRUE(hb.wait_count(failed, 1, 20s)) << dir << "/ev7.log";
  const std::string why = hb.matching(failed).back().last_error;
  EXPECT_NE(why.find("run " + std::to_string(run_id) + ": planner --ev ev7: unknown EV 'ev7'"), std::string::npos) << why;
  EXPECT_NE(why.find("(its EVs: ev0, ev1)"), std::string::npos) << why;

  // Step 0 of the run as the player makes it (run_multi_ev's observations).
  std::vector<std::unique_ptr<scenario::World>> worlds;
  std::vector<scenario::Scenario> views = {scenario::single_ev_view(sc, 0), scenario::single_ev_view(sc, 1)};
  for (const auto& v : views) worlds.push_back(std::make_unique<scenario::World>(v, sc.seed, scenario::cost_weights(v)));
  const std::vector<scenario::EgoState> states = {worlds[0]->ego(), worlds[1]->ego()};
  const std::vector<scenario::PublishedPlan> plans(2);
  scenario::Observation obs = worlds[0]->observe();
  scenario::Observation view1 = worlds[1]->observe();
  scenario::add_all_evs(obs, sc, states, plans);
  scenario::add_other_evs(view1, sc, 1, states, plans);
  ASSERT_EQ(obs.tps.size(), run.tps.size());

  ASSERT_TRUE(ego_pub->wait_for_matched(2, 10s));
  ASSERT_TRUE(step_pub->wait_for_matched(2, 10s));
  // ev0's state first: ev1's planner must leave it (and say so in its counters).
  msg::EgoState e0 = service::encode_ego(obs.ego, obs.last_applied, run, 0, obs.time_s, 0);
  e0.source_timestamp_ns = service::wall_now_ns();
  ASSERT_TRUE(ego_pub->write(e0).ok());
  EXPECT_TRUE(hb.wait_count([&](const msg::Heartbeat& h) {
    return of("ev1")(h) && test::HeartbeatWatch::counter(h, "other_ev_samples") >= 1;
  }, 1, 10s));
  auto fusion = scenario::FusionStage::create(run).value();
  auto opinions = fusion.fuse(obs.evidence);
  ASSERT_TRUE(opinions.ok());
  ASSERT_EQ(opinions->size(), run.tps.size());
  for (std::size_t t = 0; t < obs.tps.size(); ++t) {
    ASSERT_TRUE(cand_pub->write(service::encode_candidates(obs.tps[t], run, 0)).ok());
    auto risk = belief::compute_risk((*opinions)[t].opinion, method, run.risk).value();
    ASSERT_TRUE(risk_pub->write(service::encode_risk(risk, method, run_id, 0, static_cast<int>(t))).ok());
  }
  msg::EgoState e1 = service::encode_ego(view1.ego, view1.last_applied, run, 0, obs.time_s, 1);
  e1.source_timestamp_ns = service::wall_now_ns();
  ASSERT_TRUE(ego_pub->write(e1).ok());
  msg::ScenarioStep tick;
  tick.step = 0;
  tick.run_id = run_id;
  tick.time_s = obs.time_s;
  tick.total_steps = run.total_steps;
  for (const auto& tp : obs.tps) tick.tp_ids.push_back(static_cast<int32_t>(tp.tp));
  ASSERT_TRUE(step_pub->write(tick).ok());

  auto step0 = [](const msg::ControlCommand& c) { return c.step == 0; };
  ASSERT_TRUE(commands.wait_count(step0, 1, 20s)) << dir << "/ev1.log";
  const auto got = commands.matching(step0);
  ASSERT_EQ(got.size(), 1u);  // one command: ev1's (ev7 serves nothing)
  EXPECT_EQ(got[0].ev_id, "ev1");
  EXPECT_EQ(got[0].input_source_timestamp_ns, e1.source_timestamp_ns);
  EXPECT_EQ(got[0].input_step, 0);
  // ev1's in-process pipeline (its own view: ev0 a TP, itself not) gives the same command, bit for bit.
  auto pipeline = scenario::InProcessPipeline::create(
      scenario::make_ev_run_spec(sc, 1, method, sc.planner.size_law, sc.seed, scenario::RunMode::lockstep, run_id));
  ASSERT_TRUE(pipeline.ok());
  auto want = pipeline.value()->decide(view1);
  ASSERT_TRUE(want.ok()) << want.error().message;
  EXPECT_EQ(got[0].ax_mps2, want->command.ax_mps2);
  EXPECT_EQ(got[0].ay_mps2, want->command.ay_mps2);
  EXPECT_EQ(got[0].solver_status, planner::to_string(want->status));
  ASSERT_EQ(got[0].planned.size(), want->plan.size());
  for (std::size_t k = 0; k < want->plan.size(); ++k) EXPECT_EQ(got[0].planned[k].y_m, want->plan[k].y_m) << k;
  EXPECT_EQ(ev1.terminate(), 0);

  // The player of a two_ev_highway run facing the planners of ev0 and ev7 (none of ev1) refuses
  // the run before its first step, naming the missing EV's planner and the failed one (at once,
  // on the failure: whether ev0's planner was ready by then depends on timing, so it is not checked).
  for (const char* svc : {"fusion", "belief"})
    test::write_file(dir + "/" + svc + ".yaml", test::service_block(domain, "fastdds") +
                                                    (std::string(svc) == "fusion" ? "fusion:\n  max_pending_steps: 16\n"
                                                                                  : "belief:\n  method: from_run\n"));
  test::write_file(dir + "/scenario.yaml", test::service_block(domain, "fastdds") + "scenario:\n  scenario: " +
                                               scenario_path("two_ev_highway") +
                                               "\n  method: inverse_plausibility\n  seed: -1\n  mode: lockstep\n"
                                               "  step_timeout_s: 10\n  startup_timeout_s: 5\n  record: true\n"
                                               "  plots: false\n");
  test::Process fusion_svc({test::bin("bftsmpc-fusion"), "--config", dir + "/fusion.yaml"}, dir + "/fusion.log");
  test::Process belief({test::bin("bftsmpc-belief"), "--config", dir + "/belief.yaml"}, dir + "/belief.log");
  test::Process ev0({test::bin("bftsmpc-planner"), "--config", dir + "/planner.yaml", "--ev", "ev0"}, dir + "/ev0.log");
  test::Process player({test::bin("bftsmpc-scenario"), "--config", dir + "/scenario.yaml", "--out", dir + "/out",
                        "--run-id", "332"},
                       dir + "/scenario.log");
  ASSERT_TRUE(player.wait_exit(60s)) << dir << "/scenario.log";
  EXPECT_NE(player.exit_code(), 0);
  const std::string reason = read_json(dir + "/out/summary.json").value("reason", "");
  EXPECT_NE(reason.find("services not ready for run 332"), std::string::npos) << reason;
  EXPECT_NE(reason.find("planner --ev ev1"), std::string::npos) << reason;
  EXPECT_NE(reason.find("planner FAILED: run 332: planner --ev ev7: unknown EV 'ev7'"), std::string::npos) << reason;
  EXPECT_EQ(ev0.terminate(), 0);
  EXPECT_EQ(fusion_svc.terminate(), 0);
  EXPECT_EQ(belief.terminate(), 0);
  EXPECT_EQ(ev7.terminate(), 0);
}

// An --ev (or planner.ev) that is no EV id is refused at start, naming it (a real-time run of a
// two-EV scenario: BadInput.MultiEvScenarioInRealTimeIsRefusedNamingItsEvs, tests/launcher).
TEST(TwoEvServices, AnEvThatIsNoEvIdIsRefusedNamingIt) {
  const std::string dir = test::temp_dir("two-ev-bad");
  test::write_file(dir + "/planner.yaml", test::service_block(35, "fastdds") + kPlannerConfig);
  {
    test::Process p({test::bin("bftsmpc-planner"), "--config", dir + "/planner.yaml", "--ev", "ev 1!"}, dir + "/p.log");
    ASSERT_TRUE(p.wait_exit(20s));
    EXPECT_EQ(p.exit_code(), service::kExitConfig);
    const std::string log = read_text(dir + "/p.log");
    EXPECT_NE(log.find("--ev: EV id 'ev 1!' is not an EV id"), std::string::npos) << log;
  }
  {
    test::write_file(dir + "/bad.yaml", test::service_block(35, "fastdds") +
                                            "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n"
                                            "  solver: {}\n  ev: \"\"\n");
    test::Process p({test::bin("bftsmpc-planner"), "--config", dir + "/bad.yaml"}, dir + "/c.log");
    ASSERT_TRUE(p.wait_exit(20s));
    EXPECT_EQ(p.exit_code(), service::kExitConfig);
    const std::string log = read_text(dir + "/c.log");
    EXPECT_NE(log.find("planner.ev"), std::string::npos) << log;
  }
  std::filesystem::remove_all(dir);
}

struct E2eCase {
  std::string scenario;
  int domain;
  std::vector<std::string> transport;  // launcher options
};

void PrintTo(const E2eCase& c, std::ostream* os) { *os << c.scenario << " (domain " << c.domain << ")"; }

class TwoEvE2e : public testing::TestWithParam<E2eCase> {};

// `bftsmpc run` of a two-EV scenario: one planner process per EV, lockstep over DDS; summary and
// recording equal the in-process multi-EV run exactly (solve times aside), and nobody collides.
// The intersection runs mixed (fusion and the planners on Cyclone DDS, the player on Fast DDS), so
// the EV-keyed ego_state and control_command cross vendors.
TEST_P(TwoEvE2e, BftsmpcRunEqualsTheInProcessRun) {
  const std::string& name = GetParam().scenario;
  const std::string dir = test::temp_dir("two-ev-e2e-" + name);
  std::vector<std::string> argv = {test::bin("bftsmpc"), "run", name, "--method", "inverse_plausibility", "--domain",
                                   std::to_string(GetParam().domain), "--no-plots", "--out", dir + "/out"};
  argv.insert(argv.end(), GetParam().transport.begin(), GetParam().transport.end());
  test::Process p(argv, dir + "/launcher.log");
  ASSERT_TRUE(p.wait_exit(280s)) << "launcher did not finish; " << dir;
  ASSERT_EQ(p.exit_code(), 0) << "see " << dir << "/launcher.log and " << dir << "/out/logs";
  json got = read_json(dir + "/out/summary.json");
  ASSERT_TRUE(got.value("completed", false)) << got.dump(2);

  const scenario::Scenario sc = load(name);
  scenario::RunOptions opt{belief::RiskMethod::inverse_plausibility, sc.seed, sc.planner.size_law};
  std::stringstream rec;
  auto r = scenario::run_multi_ev(sc, opt, &rec);
  ASSERT_TRUE(r.ok()) << r.error().message;
  json want = scenario::to_json(r.value());

  EXPECT_EQ(got["total_collisions"], 0);
  EXPECT_EQ(got["total_collisions"], want["total_collisions"]);
  EXPECT_EQ(got["ev_pairs"], want["ev_pairs"]);
  ASSERT_EQ(got["evs"].size(), want["evs"].size());
  for (std::size_t i = 0; i < want["evs"].size(); ++i) {
    got["evs"][i].erase("solve_ms");  // wall time of the solves: the only field allowed to differ
    want["evs"][i].erase("solve_ms");
    EXPECT_EQ(got["evs"][i], want["evs"][i]) << "EV " << i;
  }
  for (const char* ev : {"planner-ev0", "planner-ev1"}) EXPECT_EQ(got["service_exits"][ev], "exit code 0") << ev;

  std::ifstream dds(dir + "/out/record.jsonl");
  const auto steps = test::step_lines(dds);
  const auto want_steps = test::step_lines(rec);
  ASSERT_EQ(steps.size(), want_steps.size());
  ASSERT_EQ(steps.size(), static_cast<std::size_t>(sc.simulation.steps));
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] != want_steps[i]) {
      ADD_FAILURE() << "record step " << i << " differs:\n  dds:        " << steps[i].dump().substr(0, 800)
                    << "\n  in-process: " << want_steps[i].dump().substr(0, 800);
      break;
    }
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, TwoEvE2e,
    testing::Values(E2eCase{"two_ev_highway", 34, {"--transport", "fastdds"}},
                    E2eCase{"two_ev_intersection", 35,
                            {"--transport", "fastdds", "--transport-of", "fusion=cyclonedds", "--transport-of",
                             "planner=cyclonedds"}}),
    [](const testing::TestParamInfo<E2eCase>& i) { return i.param.scenario; });
