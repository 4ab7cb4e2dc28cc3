// libs/service without processes: strict config reader, domain precedence, scenario lookup, and
// the codec's round trips (doubles bit-exact) and validation errors.
#include <gtest/gtest.h>

#include "bftsmpc/scenario/multi_ev.hpp"

#include <cmath>
#include <fstream>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/step_assembler.hpp"
#include "bftsmpc/service/config.hpp"
#include "bftsmpc/service/paths.hpp"
#include "bftsmpc/service/reader_match.hpp"
#include "bftsmpc/service/run_gate.hpp"
#include "service_test_support.hpp"

using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {
Status read(const std::string& text, CommonConfig* out = nullptr) {
  ConfigReader r("cfg.yaml", YAML::Load(text));
  CommonConfig c = read_common_config(r);
  r.push("extra");
  r.number("rate_hz", 1, 10);
  r.pop();
  if (out) *out = c;
  return r.finish();
}
const std::string kGood =
    "service:\n  domain_id: 3\n  transport: cyclonedds\n  log_level: debug\n  heartbeat_period_s: 0.5\nextra:\n  rate_hz: 5\n";
}  // namespace

TEST(ServiceConfig, ReadsAValidFile) {
  CommonConfig c;
  ASSERT_TRUE(read(kGood, &c).ok());
  EXPECT_EQ(c.domain_id, 3);
  EXPECT_EQ(c.transport, "cyclonedds");
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.heartbeat_period_s, 0.5);
}

TEST(ServiceConfig, ReportsEveryProblemAtOnceWithFileLineAndKey) {
  const std::string bad =
      "service:\n  domain_id: 300\n  transport: zenoh\n  log_level: [x]\n  colour: red\nextra:\n  rate_hz: fast\n";
  auto st = read(bad);
  ASSERT_FALSE(st.ok());
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("cfg.yaml:2: service.domain_id: value 300 is out of range [0, 101]"), std::string::npos) << m;
  EXPECT_NE(m.find("cfg.yaml:3: service.transport: unknown value 'zenoh' (valid: fastdds, cyclonedds)"), std::string::npos)
      << m;
  EXPECT_NE(m.find("service.log_level: expected a string"), std::string::npos) << m;
  EXPECT_NE(m.find("service.heartbeat_period_s: missing key"), std::string::npos) << m;
  EXPECT_NE(m.find("cfg.yaml:5: service.colour: unknown key"), std::string::npos) << m;
  EXPECT_NE(m.find("extra.rate_hz: expected a number, got 'fast'"), std::string::npos) << m;
}

// The rules of the one strict reader (libs/common yaml_reader.hpp), as the services see them.
TEST(ServiceConfig, DuplicateKeysAndEmptyValuesAreErrors) {
  const std::string bad =
      "service:\n  domain_id: 3\n  transport: cyclonedds\n  log_level:\n  heartbeat_period_s: 0.5\n"
      "  domain_id: 4\nextra:\n  rate_hz: ~\n";
  auto st = read(bad);
  ASSERT_FALSE(st.ok());
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("cfg.yaml:6: service.domain_id: duplicate key"), std::string::npos) << m;
  EXPECT_NE(m.find("cfg.yaml:4: service.log_level: expected a string, got nothing (null)"), std::string::npos) << m;
  EXPECT_NE(m.find("cfg.yaml:8: extra.rate_hz: expected a number, got nothing (null)"), std::string::npos) << m;
  EXPECT_EQ(m.find("missing key"), std::string::npos) << m;
}

TEST(ServiceConfig, MalformedYamlAndMissingFileAreErrors) {
  auto a = load_yaml_file("/nonexistent/x.yaml");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("cannot read"), std::string::npos);
  const std::string p = ::testing::TempDir() + "/bad.yaml";
  std::ofstream(p) << "service: [unclosed\n";
  auto b = load_yaml_file(p);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("malformed YAML"), std::string::npos) << b.error().message;
}

TEST(ServiceConfig, DomainPrecedenceOptionThenEnvThenConfig) {
  EXPECT_EQ(resolve_domain_id(5, "9", 7).value(), 5);
  EXPECT_EQ(resolve_domain_id(std::nullopt, "9", 7).value(), 9);
  EXPECT_EQ(resolve_domain_id(std::nullopt, nullptr, 7).value(), 7);
  EXPECT_EQ(resolve_domain_id(std::nullopt, "", 7).value(), 7);
  auto e = resolve_domain_id(std::nullopt, "x1", 7);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("$BFTSMPC_DOMAIN_ID='x1' is not an integer"), std::string::npos);
  auto r = resolve_domain_id(std::nullopt, "102", 7);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("domain id 102 from $BFTSMPC_DOMAIN_ID outside 0..101"), std::string::npos);
}

TEST(ServicePaths, ResolvesBuiltInScenariosAndListsThemOnError) {
  auto p = resolve_scenario("highway");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->front(), '/');
  auto e = resolve_scenario("nope");
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("highway"), std::string::npos) << e.error().message;
}

TEST(ServiceCodec, RoundTripsEveryStageBitExactly) {
  auto sc = scenario::load_scenario(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml");
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  const scenario::RunSpec spec = test::run_spec_of(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml", "tightening", 5);
  scenario::World world(sc.value(), 2, scenario::cost_weights(sc.value()));
  scenario::Observation obs = world.observe();
  for (const auto& e : obs.evidence) {
    msg::Evidence m = encode_evidence(e, 5, 0);
    EXPECT_EQ(m.run_id, 5u);
    auto d = decode_evidence(m, spec);
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->kind, e.kind);
    EXPECT_EQ(d->masses, e.masses);
    EXPECT_EQ(d->uncertainty, e.uncertainty);
    EXPECT_EQ(d->candidate_offsets_m, e.candidate_offsets_m);
  }
  for (const auto& tp : obs.tps) {
    auto d = decode_candidates(encode_candidates(tp, spec, 0), spec);
    ASSERT_TRUE(d.ok()) << d.error().message;
    ASSERT_EQ(d->candidates.size(), tp.candidates.size());
    for (std::size_t c = 0; c < tp.candidates.size(); ++c) {
      EXPECT_EQ(d->candidates[c].positions_m, tp.candidates[c].positions_m);
      EXPECT_EQ(d->candidates[c].position_covariance_m2, tp.candidates[c].position_covariance_m2);
    }
    EXPECT_EQ(d->extent_x_m, tp.extent_x_m);
    EXPECT_EQ(d->position_m.x, tp.position_m.x);
  }
  auto op = belief::MassFunction::create(3, {{1u, 0.1}, {2u, 0.2}, {6u, 0.3}, {7u, 0.4}}).value();
  auto back = decode_opinion(encode_opinion({op, 0.0, 1}, 5, 4, 0));
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->focal().size(), op.focal().size());
  for (std::size_t i = 0; i < op.focal().size(); ++i) {
    EXPECT_EQ(back->focal()[i].set, op.focal()[i].set);
    EXPECT_EQ(back->focal()[i].mass, op.focal()[i].mass);
  }
  auto risk = belief::compute_risk(op, belief::RiskMethod::tightening).value();
  auto rb = decode_risk(encode_risk(risk, belief::RiskMethod::tightening, 5, 4, 0));
  ASSERT_TRUE(rb.ok());
  for (std::size_t i = 0; i < risk.size(); ++i) {
    EXPECT_EQ((*rb)[i].beta, risk[i].beta);
    EXPECT_EQ((*rb)[i].scale, risk[i].scale);
    EXPECT_EQ((*rb)[i].active, risk[i].active);
  }
}

TEST(ServiceCodec, ValidationErrorsNameTheTopicKeyAndValue) {
  const scenario::RunSpec spec = test::run_spec_of(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml", "all", 1);
  msg::Evidence e;
  e.step = 5;
  e.tp_id = 0;
  e.source_id = 1;  // the measurement source
  e.frame_size = 2;
  e.kind = "mass_function";
  e.focal_sets = {{1u, 0.5}, {2u, 0.5}, {3u, 0.0}};
  auto d = decode_evidence(e, spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("evidence step 5 tp_id 0 source_id 1: kind 'mass_function' but source 'radar' sends "
                                   "'measurement'"),
            std::string::npos)
      << d.error().message;
  e.kind = "measurement";
  d = decode_evidence(e, spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("3 focal sets on a measurement sample"), std::string::npos) << d.error().message;
  e.focal_sets.clear();
  e.candidate_offsets_m = {0.5, NAN};
  d = decode_evidence(e, spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("offset 1 is nan"), std::string::npos) << d.error().message;
  e.candidate_offsets_m = {0.5};
  d = decode_evidence(e, spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("1 offsets, expected 2"), std::string::npos) << d.error().message;
  e.kind = "likelihood";
  d = decode_evidence(e, spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("kind 'likelihood' unknown (valid: mass_function, measurement)"), std::string::npos)
      << d.error().message;
  e.kind = "mass_function";
  e.source_id = 0;
  e.candidate_offsets_m.clear();
  e.focal_sets = {{1u, -0.5}, {2u, 0.5}, {3u, 1.0}};
  d = decode_evidence(e, spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("outside [0, 1]"), std::string::npos) << d.error().message;
  msg::Opinion o;
  o.step = 2;
  o.tp_id = 1;
  o.frame_size = 2;
  o.focal_sets = {{4u, 1.0}};
  auto od = decode_opinion(o);
  ASSERT_FALSE(od.ok());
  EXPECT_NE(od.error().message.find("focal set mask 4 outside the frame of 2"), std::string::npos);
  msg::ControlCommand c;
  c.step = 9;
  c.ax_mps2 = INFINITY;
  c.solver_status = "optimal";
  EXPECT_FALSE(decode_command(c).ok());
  c.ax_mps2 = 0;
  c.solver_status = "great";
  auto cd = decode_command(c);
  ASSERT_FALSE(cd.ok());
  EXPECT_NE(cd.error().message.find("unknown solver_status 'great'"), std::string::npos);
}

// Several EVs: every EV's id, TP, problem and stated μ survive the wire; ego_state and
// control_command carry the EV id (ev0 for a single-EV run).
TEST(ServiceCodec, RunSpecOfSeveralEvsRoundTripsAndSamplesNameTheirEv) {
  auto sc = scenario::load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/two_ev_highway.yaml");
  ASSERT_TRUE(sc.ok());
  const scenario::RunSpec spec = scenario::make_multi_ev_run_spec(
      sc.value(), belief::RiskMethod::all, sc->planner.size_law, 1, scenario::RunMode::lockstep, 5);
  auto back = decode_run_spec(encode_run_spec(spec), {});
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->evs.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back->evs[i].id, spec.evs[i].id);
    EXPECT_EQ(back->evs[i].tp, spec.evs[i].tp);
    EXPECT_EQ(back->evs[i].plan_uncertainty, spec.evs[i].plan_uncertainty);
    EXPECT_TRUE(scenario::problem_fields_differing(back->evs[i].planner, spec.evs[i].planner).empty()) << i;
  }
  msg::EgoState e = encode_ego({1, 2, 3, 4}, {}, spec, 0, 0.0, 1);
  EXPECT_EQ(e.ev_id, "ev1");
  EXPECT_EQ(encode_ego({1, 2, 3, 4}, {}, test::run_spec_of(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml",
                                                            "all", 5), 0, 0.0).ev_id, "ev0");
  planner::PlanResult plan;
  EXPECT_EQ(encode_command(plan, 5, 0, 0, 0, 0.2, "ev1").ev_id, "ev1");
  EXPECT_EQ(encode_command(plan, 5, 0, 0, 0, 0.2).ev_id, "ev0");
  // A stated μ outside [0, 1] is refused naming it.
  msg::ControlCommand c = encode_command(plan, 5, 0, 0, 0, 0.2, "ev1");
  c.solver_status = "optimal";
  c.plan_uncertainty = 1.5;
  auto d = decode_command(c);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("plan_uncertainty 1.500000 outside [0, 1]"), std::string::npos) << d.error().message;
}

TEST(ServiceCodec, RunSpecRoundTripsAndTakesTheSolverSettingsOfTheReceiver) {
  scenario::RunSpec spec = test::run_spec_of(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml", "tightening", 77);
  spec.planner.q_diag = {0.5, 1.5, 2.5, 3.5};
  planner::PlannerConfig settings;
  settings.max_iterations = 23;
  auto back = decode_run_spec(encode_run_spec(spec), settings);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->run_id, 77u);
  EXPECT_EQ(back->method, belief::RiskMethod::tightening);
  EXPECT_EQ(back->seed, spec.seed);
  EXPECT_EQ(back->total_steps, spec.total_steps);
  ASSERT_EQ(back->tps.size(), spec.tps.size());
  for (std::size_t t = 0; t < spec.tps.size(); ++t) {
    EXPECT_EQ(back->tps[t].name, spec.tps[t].name);
    EXPECT_EQ(back->tps[t].type, spec.tps[t].type);
    EXPECT_EQ(back->tps[t].candidates, spec.tps[t].candidates);
  }
  ASSERT_EQ(back->sources.size(), spec.sources.size());
  for (std::size_t i = 0; i < spec.sources.size(); ++i) {
    EXPECT_EQ(back->sources[i].kind, spec.sources[i].kind);
    EXPECT_EQ(back->sources[i].tps, spec.sources[i].tps);
    EXPECT_EQ(back->sources[i].likelihood_std_m, spec.sources[i].likelihood_std_m);
    EXPECT_EQ(back->sources[i].discount_rate, spec.sources[i].discount_rate);
  }
  EXPECT_EQ(back->risk.gamma, spec.risk.gamma);
  EXPECT_EQ(back->risk.alpha, spec.risk.alpha);
  EXPECT_EQ(back->planner.q_diag, spec.planner.q_diag);
  EXPECT_EQ(back->planner.lane_centres_m, spec.planner.lane_centres_m);
  EXPECT_EQ(back->planner.size_law, spec.planner.size_law);
  EXPECT_EQ(back->planner.max_iterations, 23);           // the receiver's solver setting
  EXPECT_DOUBLE_EQ(back->planner.max_cpu_time_s, 10.0);  // lockstep limits
  // In real time the receiver's limits stay.
  msg::RunSpec rt = encode_run_spec(spec);
  rt.mode = "realtime";
  auto back_rt = decode_run_spec(rt, settings);
  ASSERT_TRUE(back_rt.ok()) << back_rt.error().message;
  EXPECT_DOUBLE_EQ(back_rt->planner.max_cpu_time_s, settings.max_cpu_time_s);
  EXPECT_DOUBLE_EQ(back_rt->planner.step_time_budget_s, settings.step_time_budget_s);
}

TEST(ServiceCodec, RunSpecErrorsAreAllReportedWithTheField) {
  msg::RunSpec m = encode_run_spec(test::run_spec_of(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml", "all", 3));
  m.method = "fastest";
  m.mode = "turbo";
  m.sources[0].kind = "guess";
  m.planner.size_law = "huge";
  m.tps[0].tp_kind = "tank";
  auto r = decode_run_spec(m, {});
  ASSERT_FALSE(r.ok());
  const std::string& e = r.error().message;
  for (const char* want : {"run_spec run_id 3", "fastest", "turbo", "kind 'guess' unknown", "planner.size_law 'huge'",
                           "tps[0].tp_kind 'tank' unknown"})
    EXPECT_NE(e.find(want), std::string::npos) << want << " in: " << e;
  msg::RunSpec bad = encode_run_spec(test::run_spec_of(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml", "all", 4));
  bad.sources[1].tp_ids = {5};
  bad.planner.horizon_steps = 0;
  auto r2 = decode_run_spec(bad, {});
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("tp_id 5 unknown"), std::string::npos) << r2.error().message;
  EXPECT_NE(r2.error().message.find("horizon_steps=0"), std::string::npos) << r2.error().message;
}

TEST(ServiceStepAssembler, OldestFirstServesInOrderAndWaitsForTheOldest) {
  StepAssembler<int> a(ServeRule::oldest_first, 3, [](const int& n) { return n >= 2; });
  *a.slot(1) += 2;  // step 1 complete
  *a.slot(0) += 1;  // step 0 not yet
  EXPECT_FALSE(a.next()) << "step 1 waits for step 0";
  *a.slot(0) += 1;
  auto s0 = a.next();
  ASSERT_TRUE(s0);
  EXPECT_EQ(s0->first, 0);
  auto s1 = a.next();
  ASSERT_TRUE(s1);
  EXPECT_EQ(s1->first, 1);
  EXPECT_EQ(a.slot(1), nullptr);  // already served: stale
  EXPECT_EQ(a.counts().stale, 1);
  a.slot(2);
  a.slot(3);
  a.slot(4);
  a.slot(5);  // a fourth pending step drops the oldest (2)
  EXPECT_EQ(a.counts().overflow_dropped, 1);
  EXPECT_EQ(a.take_overflowed(), std::vector<int64_t>{2});
  EXPECT_EQ(a.slot(2), nullptr);
  EXPECT_EQ(a.pending(), 3u);
}

TEST(ServiceStepAssembler, NewestOnlyServesTheNewestCompleteAndCountsWhatItDrops) {
  StepAssembler<int> a(ServeRule::newest_only, 8, [](const int& n) { return n >= 1; });
  *a.slot(3) = 1;  // complete
  a.slot(4);       // incomplete
  *a.slot(5) = 1;  // complete, newest
  *a.slot(6) = 0;  // incomplete, newer than the newest complete: kept
  auto s = a.next();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->first, 5);
  EXPECT_EQ(a.counts().skipped, 1);             // step 3
  EXPECT_EQ(a.counts().dropped_incomplete, 1);  // step 4
  EXPECT_EQ(a.pending(), 1u);
  EXPECT_FALSE(a.next());
  EXPECT_EQ(a.last_served(), 5);
}

TEST(ServiceStepAssembler, DropPendingBeforeDropsOnlyWhatCanNeverComplete) {
  // A service that joined mid-run: ticks 0..2 (no evidence: value 0), step 3 with evidence (1).
  StepAssembler<int> a(ServeRule::oldest_first, 8, [](const int& n) { return n >= 2; });
  a.slot(0);
  *a.slot(1) = 1;  // has evidence: kept
  a.slot(2);
  *a.slot(3) = 2;  // complete
  EXPECT_FALSE(a.next()) << "oldest first: step 0 blocks";
  EXPECT_EQ(a.drop_pending_before(3, [](const int& n) { return n == 0; }), (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(a.counts().dropped_on_rejoin, 2);
  EXPECT_EQ(a.pending(), 2u);
  EXPECT_FALSE(a.next()) << "step 1 (with evidence) still waits";
  int* one = a.slot(1);
  ASSERT_NE(one, nullptr) << "a pending step older than a dropped one is not stale";
  *one = 2;
  auto s1 = a.next();
  ASSERT_TRUE(s1);
  EXPECT_EQ(s1->first, 1);
  auto s3 = a.next();
  ASSERT_TRUE(s3);
  EXPECT_EQ(s3->first, 3);
  EXPECT_EQ(a.slot(0), nullptr) << "a dropped step older than every pending one counts as served";
}

// The rate limit of warnings (HealthReporter's one mechanism), on an injected clock.
TEST(WarningLimiter, AdmitsTheFirstOnesOfEachSecondAndCountsTheRest) {
  using C = service::WarningLimiter::Clock;
  service::WarningLimiter lim(3);
  const C::time_point t0{};
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(lim.admit(t0 + std::chrono::milliseconds(i))) << i;
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(lim.admit(t0 + std::chrono::milliseconds(500 + i))) << i;
  EXPECT_EQ(lim.suppressed_total(), 5);
  EXPECT_EQ(lim.take_suppressed_since_last(), 5);
  EXPECT_EQ(lim.take_suppressed_since_last(), 0);
  EXPECT_FALSE(lim.admit(t0 + std::chrono::milliseconds(999)));  // still the first window
  EXPECT_TRUE(lim.admit(t0 + std::chrono::milliseconds(1000)));   // a new window
  EXPECT_EQ(lim.take_suppressed_since_last(), 1);
  EXPECT_EQ(lim.suppressed_total(), 6);
  EXPECT_TRUE(lim.admit(t0 + std::chrono::milliseconds(1001)));
  EXPECT_TRUE(lim.admit(t0 + std::chrono::milliseconds(1002)));
  EXPECT_FALSE(lim.admit(t0 + std::chrono::milliseconds(1003)));
}

// A step outside the run (from the future, or negative) is rejected by every decoder given the spec.
TEST(Codec, RejectsAStepOutsideTheRun) {
  const auto spec = scenario::make_run_spec(scenario::load_scenario(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml").value(),
                                            belief::RiskMethod::inverse_plausibility, scenario::SizeLaw::confidence_region,
                                            1, scenario::RunMode::lockstep, 5);
  auto op = belief::MassFunction::create(2, {{1u, 0.5}, {3u, 0.5}}).value();
  msg::Opinion o = service::encode_opinion({op, 0.0, 1}, 5, spec.total_steps, 0);
  auto d = service::decode_opinion(o, &spec);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("step 75 outside the run's steps 0..74"), std::string::npos) << d.error().message;
  o.step = -1;
  EXPECT_FALSE(service::decode_opinion(o, &spec).ok());
  o.step = spec.total_steps - 1;
  EXPECT_TRUE(service::decode_opinion(o, &spec).ok());
  o.step = 1'000'000;
  EXPECT_TRUE(service::decode_opinion(o).ok()) << "without the spec the step is not checked";
}

// Whether a run's writers match every reader of the domain (reader_match.hpp): known answers.
namespace {
transport::EndpointStatus endpoint(transport::EndpointKind kind, std::string topic, int32_t matched) {
  transport::EndpointStatus e;
  e.kind = kind;
  e.topic = std::move(topic);
  e.matched = matched;
  return e;
}
transport::DiscoveredParticipant participant(std::string name, uint32_t pid,
                                             std::vector<std::pair<transport::EndpointKind, std::string>> eps) {
  transport::DiscoveredParticipant p;
  p.name = std::move(name);
  p.pid = pid;
  for (auto& [kind, topic] : eps) {
    transport::DiscoveredEndpoint e;
    e.kind = kind;
    e.topic = std::move(topic);
    p.endpoints.push_back(std::move(e));
  }
  return p;
}
}  // namespace

TEST(ReaderMatch, CountsTheDomainsReadersAndNamesEachWriterShortOfThem) {
  using K = transport::EndpointKind;
  // The player's own endpoints: it publishes scenario_step, ego_state and heartbeat and reads
  // heartbeat.
  const std::vector<transport::EndpointStatus> own = {
      endpoint(K::publisher, "bftsmpc/scenario_step", 2), endpoint(K::publisher, "bftsmpc/ego_state", 2),
      endpoint(K::subscriber, "bftsmpc/heartbeat", 0), endpoint(K::publisher, "bftsmpc/heartbeat", 3)};
  const std::vector<transport::DiscoveredParticipant> graph = {
      participant("bftsmpc-planner", 11, {{K::subscriber, "bftsmpc/ego_state"}, {K::subscriber, "bftsmpc/scenario_step"},
                                          {K::publisher, "bftsmpc/heartbeat"}}),
      participant("bftsmpc-fusion", 12, {{K::subscriber, "bftsmpc/scenario_step"}, {K::subscriber, "bftsmpc/heartbeat"}}),
      participant("bftsmpc-record", 13, {{K::subscriber, "bftsmpc/scenario_step"}, {K::subscriber, "bftsmpc/ego_state"},
                                         {K::subscriber, "bftsmpc/heartbeat"}})};
  const auto readers = readers_by_topic(graph, own);
  EXPECT_EQ(readers, (std::map<std::string, int64_t>{
                         {"bftsmpc/ego_state", 2}, {"bftsmpc/heartbeat", 3}, {"bftsmpc/scenario_step", 3}}));
  const auto mine = matched_readers_by_topic(own);
  EXPECT_EQ(mine, (std::map<std::string, int64_t>{
                      {"bftsmpc/ego_state", 2}, {"bftsmpc/heartbeat", 3}, {"bftsmpc/scenario_step", 2}}));
  // The recorder's scenario_step reader is not matched yet by the player; the planner's
  // heartbeat writer has matched 2 of the 3 heartbeat readers.
  msg::Heartbeat hb;
  hb.counters = {{"run_id", 7}, {"matched_readers:bftsmpc/heartbeat", 2}};
  const auto planner = writer_matches_of(hb, "planner");
  ASSERT_TRUE(planner.has_value());
  EXPECT_EQ(planner->matched, (std::map<std::string, int64_t>{{"bftsmpc/heartbeat", 2}}));
  EXPECT_EQ(unmatched_readers(readers, {{"scenario", mine}, *planner}),
            (std::vector<std::string>{"scenario: bftsmpc/scenario_step 2 of 3 readers",
                                      "planner: bftsmpc/heartbeat 2 of 3 readers"}));
  // Once matched (more than counted is fine: a reader that left is still matched for a while),
  // nothing is missing; a heartbeat without the counters is not checked.
  hb.counters = {{"matched_readers:bftsmpc/heartbeat", 4}};
  EXPECT_TRUE(unmatched_readers(readers, {{"scenario", {{"bftsmpc/scenario_step", 3}}}, *writer_matches_of(hb, "planner")})
                  .empty());
  EXPECT_FALSE(writer_matches_of(msg::Heartbeat{}, "old build").has_value());
}

TEST(ReaderMatch, AParticipantWithSeveralWritersOfATopicCountsItsFewest) {
  using K = transport::EndpointKind;
  const auto m = matched_readers_by_topic({endpoint(K::publisher, "bftsmpc/evidence", 3),
                                           endpoint(K::publisher, "bftsmpc/evidence", 1),
                                           endpoint(K::subscriber, "bftsmpc/evidence", 9)});
  EXPECT_EQ(m, (std::map<std::string, int64_t>{{"bftsmpc/evidence", 1}}));
}

// The same check on a real domain, as the scenario player and the load benches make it before
// their first step: a process's own writers and the matches other processes announce, against
// the readers it has discovered. DDS domain 37 (Fast DDS), shared with the RunGate test below: it
// has no opinion endpoint, the only topic checked here.
TEST(ReaderMatch, OnTheDomainNamesEachAnnouncedWriterShortOfTheDiscoveredReaders) {
  auto stage = transport::make_participant("fastdds", 37, {.name = "test_reader_match_stage"});
  auto player = transport::make_participant("fastdds", 37, {.name = "test_reader_match_player"});
  ASSERT_TRUE(stage) << stage.error().message;
  ASSERT_TRUE(player) << player.error().message;
  auto reader = (*stage)->create_subscriber(topics::opinion, [](const msg::Opinion&, const transport::SampleInfo&) {});
  auto writer = (*player)->create_publisher(topics::opinion);
  ASSERT_TRUE(reader && writer);
  ASSERT_TRUE((*writer)->wait_for_matched(1, std::chrono::seconds(20)));
  // The player's writer has matched the one reader: nothing missing.
  EXPECT_TRUE(unmatched_readers_on_domain(**player, "player", {}).empty());
  // A stage that announces 0 matched readers of that topic (a fusion whose opinion writer has not
  // matched the belief yet) is named; one that has matched it is not.
  EXPECT_EQ(unmatched_readers_on_domain(**player, "player",
                                        {{"fusion", {{"bftsmpc/opinion", 0}}}, {"fusion-2", {{"bftsmpc/opinion", 1}}}}),
            (std::vector<std::string>{"fusion: bftsmpc/opinion 0 of 1 readers"}));
}

// RunGate holds a sample that comes before its run's spec (a stage restarted mid-run) and hands
// it over, in order, when that run starts. DDS domain 37 (the heartbeat publisher of the
// HealthReporter; nothing is exchanged).
TEST(RunGate, HoldsSamplesThatComeBeforeTheirRunSpecAndHandsThemOverWhenTheRunStarts) {
  auto part = transport::make_participant("fastdds", 37, {.name = "test_run_gate"});
  ASSERT_TRUE(part) << part.error().message;
  auto health = HealthReporter::create(**part, "test", "fastdds", 1.0);
  ASSERT_TRUE(health) << health.error().message;
  HealthReporter& h = **health;
  RunGate gate(h, {});
  std::vector<int> handled;
  auto push = [&](int v) { return [&handled, v] { handled.push_back(v); }; };
  EXPECT_TRUE(gate.hold_if_early(5, push(1)));
  EXPECT_TRUE(gate.hold_if_early(6, push(99)));  // another run's: dropped when run 5 starts
  EXPECT_TRUE(gate.hold_if_early(5, push(2)));
  EXPECT_FALSE(gate.hold_if_early(0, push(98)));  // run id 0 is no run
  EXPECT_TRUE(handled.empty());
  msg::RunSpec spec;
  spec.run_id = 5;
  ASSERT_TRUE(gate.on_spec(spec).has_value());
  gate.started(5);
  for (auto& handle : gate.take_held(5)) handle();
  EXPECT_EQ(handled, (std::vector<int>{1, 2}));
  EXPECT_EQ(h.counter("held_samples"), 3);
  EXPECT_EQ(h.counter("ignored_samples"), 1);
  EXPECT_TRUE(gate.take_held(5).empty());
  // While a run is served nothing is held: the caller handles (admits or counts) the sample.
  EXPECT_FALSE(gate.hold_if_early(5, push(97)));
  EXPECT_FALSE(gate.hold_if_early(7, push(96)));
  // A stopped run's late samples are not held; a gate limited to run 9 holds only run 9's.
  msg::RunControl stop;
  stop.run_id = 5;
  stop.command = "stop";
  EXPECT_EQ(gate.on_control(stop), RunGate::Action::stop);
  EXPECT_FALSE(gate.hold_if_early(5, push(95)));
  RunGate only9(h, {9});
  EXPECT_FALSE(only9.hold_if_early(8, push(94)));
  EXPECT_TRUE(only9.hold_if_early(9, push(3)));
  // Bounded: beyond kMaxHeld the oldest are dropped (and counted as ignored).
  RunGate many(h, {});
  int n = 0;
  for (std::size_t i = 0; i < RunGate::kMaxHeld + 10; ++i) many.hold_if_early(4, [&n] { ++n; });
  const int64_t ignored_before = h.counter("ignored_samples");
  EXPECT_EQ(many.take_held(4).size(), RunGate::kMaxHeld);
  EXPECT_EQ(h.counter("ignored_samples"), ignored_before);
  EXPECT_EQ(ignored_before, 1 + 10);
  EXPECT_EQ(handled, (std::vector<int>{1, 2}));
}
