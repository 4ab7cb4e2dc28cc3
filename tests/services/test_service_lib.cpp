// libs/service without processes: strict config reader, domain precedence, scenario lookup, and
// the codec's round trips (doubles bit-exact) and validation errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/config.hpp"
#include "bftsmpc/service/paths.hpp"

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
  scenario::World world(sc.value(), 2, scenario::cost_weights(sc.value()));
  scenario::Observation obs = world.observe();
  for (const auto& e : obs.evidence) {
    auto m = encode_evidence(e, sc.value(), 0);
    ASSERT_TRUE(m.ok());
    auto d = decode_evidence(m.value(), sc.value());
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->kind, e.kind);
    if (e.kind == scenario::EvidenceKind::scripted) {
      EXPECT_EQ(d->masses, e.masses);
      EXPECT_EQ(d->uncertainty, e.uncertainty);
    } else {
      const double sigma = sc->evidence[e.source].likelihood_std_m;
      auto b = belief::likelihood_beliefs(0.0, e.candidate_offsets_m, std::span<const double>(&sigma, 1));
      EXPECT_EQ(d->beliefs, b.value());
    }
  }
  for (const auto& tp : obs.tps) {
    auto d = decode_candidates(encode_candidates(tp, sc.value(), 0), sc.value());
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
  auto back = decode_opinion(encode_opinion(op, 4, 0, 0.0, 1));
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->focal().size(), op.focal().size());
  for (std::size_t i = 0; i < op.focal().size(); ++i) {
    EXPECT_EQ(back->focal()[i].set, op.focal()[i].set);
    EXPECT_EQ(back->focal()[i].mass, op.focal()[i].mass);
  }
  auto risk = belief::compute_risk(op, belief::RiskMethod::tightening).value();
  auto rb = decode_risk(encode_risk(risk, belief::RiskMethod::tightening, 4, 0), 3);
  ASSERT_TRUE(rb.ok());
  for (std::size_t i = 0; i < risk.size(); ++i) {
    EXPECT_EQ((*rb)[i].beta, risk[i].beta);
    EXPECT_EQ((*rb)[i].scale, risk[i].scale);
    EXPECT_EQ((*rb)[i].active, risk[i].active);
  }
}

TEST(ServiceCodec, ValidationErrorsNameTheTopicKeyAndValue) {
  auto sc = scenario::load_scenario(std::string(BFTSMPC_TEST_DATA) + "/two_sources.yaml");
  ASSERT_TRUE(sc.ok());
  msg::Evidence e;
  e.step = 5;
  e.tp_id = 0;
  e.source_id = 1;  // measurement source: expects 2 singletons
  e.frame_size = 2;
  e.discount_rate = 0.1;
  e.focal_sets = {{1u, 0.5}, {2u, 0.5}, {3u, 0.0}};
  auto d = decode_evidence(e, sc.value());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("evidence step 5 tp_id 0 source_id 1: 3 focal sets, expected 2"), std::string::npos)
      << d.error().message;
  e.focal_sets = {{1u, 0.5}, {2u, 0.5}};
  e.discount_rate = 0.3;
  d = decode_evidence(e, sc.value());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("discount_rate 0.300000 but source 'radar' has 0.100000"), std::string::npos)
      << d.error().message;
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
