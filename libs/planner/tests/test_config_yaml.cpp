// Planner settings from YAML: every PlannerConfig field is read (a file that sets each one to a
// non-default value gives exactly the expected struct), the shipped example lists every key with
// its default, and every kind of bad file gives "FILE:LINE: key.path: message".
//
// A new PlannerConfig field breaks this test (kFieldCount) until read_planner_config(), this
// test's field list, deploy/config/planner_settings.example.yaml and docs/planner.md know it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "bftsmpc/planner/config_yaml.hpp"

using namespace bftsmpc;
using namespace bftsmpc::planner;

namespace {

// Number of members of an aggregate: the longest brace list of "convertible to anything" values
// that initialises it (no base classes, no C arrays in PlannerConfig).
struct AnyField {
  template <typename T>
  operator T() const;  // NOLINT(google-explicit-constructor): unevaluated only
};
template <typename T, typename... A>
constexpr std::size_t aggregate_field_count() {
  if constexpr (requires { T{std::declval<A>()..., std::declval<AnyField>()}; })
    return aggregate_field_count<T, A..., AnyField>();
  else
    return sizeof...(A);
}

// Every field of PlannerConfig, in the header's order.
// clang-format off
#define BFTSMPC_PLANNER_CONFIG_FIELDS(X) \
  X(sample_time_s) \
  X(horizon_steps) \
  X(q_diag) \
  X(p_diag) \
  X(r_diag) \
  X(s_diag) \
  X(v_ref_mps) \
  X(lane_centre_y_m) \
  X(lane_centres_m) \
  X(y_min_m) \
  X(y_max_m) \
  X(vx_min_mps) \
  X(vx_max_mps) \
  X(vy_min_mps) \
  X(vy_max_mps) \
  X(ax_min_mps2) \
  X(ax_max_mps2) \
  X(ay_min_mps2) \
  X(ay_max_mps2) \
  X(ev_length_m) \
  X(ev_width_m) \
  X(size_law) \
  X(footprint_enclosing_factor) \
  X(beta_cap) \
  X(beta_min_linearized) \
  X(linearized_keep_footprint) \
  X(slack_penalty) \
  X(violation_tolerance) \
  X(prune_unreachable) \
  X(degraded_choice) \
  X(contact_margin_m) \
  X(contact_sigma) \
  X(contact_horizon_s) \
  X(contact_substeps) \
  X(contact_speed_tie_mps) \
  X(failsafe_margin_m) \
  X(failsafe_sigma) \
  X(initial_guesses) \
  X(braking_guess_ax_mps2) \
  X(guess_screening_factor) \
  X(multistart) \
  X(probe_polish_count) \
  X(probe_improvement) \
  X(probe_polish_mu_init) \
  X(formulation) \
  X(linear_solver) \
  X(max_iterations) \
  X(max_cpu_time_s) \
  X(step_time_budget_s) \
  X(deadline_in_solver) \
  X(tolerance)
// clang-format on

#define BFTSMPC_COUNT_ONE(field) +1
constexpr std::size_t kFieldCount = 0 BFTSMPC_PLANNER_CONFIG_FIELDS(BFTSMPC_COUNT_ONE);
static_assert(
    aggregate_field_count<PlannerConfig>() == kFieldCount,
    "PlannerConfig gained or lost a field: extend read_planner_config() (libs/planner/src/config_yaml.cpp), "
    "BFTSMPC_PLANNER_CONFIG_FIELDS, kAllDifferentYaml and all_different() in this test, "
    "deploy/config/planner_settings.example.yaml and docs/planner.md (\"Settings file\")");

std::string names_of(const std::vector<InitialGuess>& v) {
  std::string s;
  for (auto g : v) s += std::string(s.empty() ? "" : ",") + to_string(g);
  return s;
}

void expect_same(const PlannerConfig& a, const PlannerConfig& b) {
#define BFTSMPC_EXPECT_SAME(field) EXPECT_TRUE(a.field == b.field) << #field;
  BFTSMPC_PLANNER_CONFIG_FIELDS(BFTSMPC_EXPECT_SAME)
#undef BFTSMPC_EXPECT_SAME
  EXPECT_EQ(names_of(a.initial_guesses), names_of(b.initial_guesses));
}

void expect_all_differ(const PlannerConfig& a, const PlannerConfig& b) {
#define BFTSMPC_EXPECT_DIFFER(field) EXPECT_FALSE(a.field == b.field) << #field << " is the same in both";
  BFTSMPC_PLANNER_CONFIG_FIELDS(BFTSMPC_EXPECT_DIFFER)
#undef BFTSMPC_EXPECT_DIFFER
}

// Every key set to a value that is not the default (and the whole is valid).
const char* const kAllDifferentYaml = R"(sample_time_s: 0.1
horizon_steps: 12
q_diag: [0.5, 2, 3, 4]
p_diag: [1, 2, 3, 5]
r_diag: [0.2, 0.3]
s_diag: [0.4, 5]
v_ref_mps: 25
lane_centre_y_m: 5.0
lane_centres_m: [1.5, 5.0]
y_min_m: 0.5
y_max_m: 7.5
vx_min_mps: 1
vx_max_mps: 35
vy_min_mps: -2
vy_max_mps: 2.5
ax_min_mps2: -8
ax_max_mps2: 4
ay_min_mps2: -3
ay_max_mps2: 3.5
ev_length_m: 4.5
ev_width_m: 1.8
size_law: linearized_gaussian
footprint_enclosing_factor: 1.2
beta_cap: 0.95
beta_min_linearized: 0.01
linearized_keep_footprint: false
slack_penalty: 1000
violation_tolerance: 0.01
prune_unreachable: false
degraded_choice: collision_outcome
contact_margin_m: 0.2
contact_sigma: 1.0
contact_horizon_s: 1.5
contact_substeps: 6
contact_speed_tie_mps: 0.25
failsafe_margin_m: 0.1
failsafe_sigma: 0.5
initial_guesses: [braking, shifted]
braking_guess_ax_mps2: -5
guess_screening_factor: 3
multistart: ipopt_every_guess
probe_polish_count: 2
probe_improvement: 0.01
probe_polish_mu_init: 0.1
formulation: multiple_shooting
linear_solver: mumps
max_iterations: 80
max_cpu_time_s: 0.04
step_time_budget_s: 0.2
deadline_in_solver: false
tolerance: 1.0e-7
)";

PlannerConfig all_different() {
  PlannerConfig c;
  c.sample_time_s = 0.1;
  c.horizon_steps = 12;
  c.q_diag = {0.5, 2, 3, 4};
  c.p_diag = {1, 2, 3, 5};
  c.r_diag = {0.2, 0.3};
  c.s_diag = {0.4, 5};
  c.v_ref_mps = 25;
  c.lane_centre_y_m = 5.0;
  c.lane_centres_m = {1.5, 5.0};
  c.y_min_m = 0.5;
  c.y_max_m = 7.5;
  c.vx_min_mps = 1;
  c.vx_max_mps = 35;
  c.vy_min_mps = -2;
  c.vy_max_mps = 2.5;
  c.ax_min_mps2 = -8;
  c.ax_max_mps2 = 4;
  c.ay_min_mps2 = -3;
  c.ay_max_mps2 = 3.5;
  c.ev_length_m = 4.5;
  c.ev_width_m = 1.8;
  c.size_law = SizeLaw::linearized_gaussian;
  c.footprint_enclosing_factor = 1.2;
  c.beta_cap = 0.95;
  c.beta_min_linearized = 0.01;
  c.linearized_keep_footprint = false;
  c.slack_penalty = 1000;
  c.violation_tolerance = 0.01;
  c.prune_unreachable = false;
  c.degraded_choice = DegradedChoice::collision_outcome;
  c.contact_margin_m = 0.2;
  c.contact_sigma = 1.0;
  c.contact_horizon_s = 1.5;
  c.contact_substeps = 6;
  c.contact_speed_tie_mps = 0.25;
  c.failsafe_margin_m = 0.1;
  c.failsafe_sigma = 0.5;
  c.initial_guesses = {InitialGuess::braking, InitialGuess::shifted};
  c.braking_guess_ax_mps2 = -5;
  c.guess_screening_factor = 3;
  c.multistart = MultistartMode::ipopt_every_guess;
  c.probe_polish_count = 2;
  c.probe_improvement = 0.01;
  c.probe_polish_mu_init = 0.1;
  c.formulation = Formulation::multiple_shooting;
  c.linear_solver = LinearSolver::mumps;
  c.max_iterations = 80;
  c.max_cpu_time_s = 0.04;
  c.step_time_budget_s = 0.2;
  c.deadline_in_solver = false;
  c.tolerance = 1e-7;
  return c;
}

std::string error_of(const std::string& text, const PlannerConfig& defaults = {}) {
  auto r = parse_planner_config(text, "s.yaml", defaults);
  EXPECT_FALSE(r.ok()) << text << " loaded but should not";
  return r.ok() ? std::string() : r.error().message;
}

std::size_t count_lines(const std::string& m) {
  return m.empty() ? 0 : std::count(m.begin(), m.end(), '\n') + 1;
}

}  // namespace

TEST(PlannerConfigYaml, EveryFieldIsRead) {
  const PlannerConfig expected = all_different();
  ASSERT_TRUE(validate(expected).ok()) << validate(expected).error().message;
  expect_all_differ(expected, PlannerConfig{});  // the file below exercises every field
  auto r = parse_planner_config(kAllDifferentYaml, "all.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_same(r.value(), expected);
  // Also with the other starting point: nothing of `defaults` survives a full file.
  auto r2 = parse_planner_config(kAllDifferentYaml, "all.yaml", PlannerConfig{});
  ASSERT_TRUE(r2.ok());
  expect_same(r2.value(), expected);
}

TEST(PlannerConfigYaml, AbsentKeysKeepTheDefaults) {
  PlannerConfig defaults = all_different();
  auto empty = parse_planner_config("{}", "e.yaml", defaults);
  ASSERT_TRUE(empty.ok()) << empty.error().message;
  expect_same(empty.value(), defaults);
  auto one = parse_planner_config("horizon_steps: 20\n", "o.yaml", defaults);
  ASSERT_TRUE(one.ok()) << one.error().message;
  defaults.horizon_steps = 20;
  expect_same(one.value(), defaults);
}

// The shipped example sets every key to its default: loaded over a config where every field
// differs, it must give PlannerConfig{} exactly (a key left out of the example keeps a
// non-default value and fails here).
TEST(PlannerConfigYaml, ShippedExampleListsEveryKeyWithItsDefault) {
  auto r = load_planner_config(BFTSMPC_PLANNER_SETTINGS_EXAMPLE, all_different());
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_same(r.value(), PlannerConfig{});
  auto root = yaml::load_file(BFTSMPC_PLANNER_SETTINGS_EXAMPLE).value();
  EXPECT_EQ(root.size(), kFieldCount);
}

TEST(PlannerConfigYaml, InfinityOnlyForTheScreeningFactor) {
  auto r = parse_planner_config("guess_screening_factor: .inf\n", "s.yaml", all_different());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->guess_screening_factor, std::numeric_limits<double>::infinity());
  EXPECT_NE(error_of("tolerance: .inf\n").find("s.yaml:1: tolerance: value .inf is not finite"),
            std::string::npos);
  EXPECT_NE(error_of("guess_screening_factor: .nan\n")
                .find("s.yaml:1: guess_screening_factor: value .nan is not finite"),
            std::string::npos);
}

TEST(PlannerConfigYaml, UnknownDuplicateWrongTypeAndNullAllAtOnce) {
  const std::string m = error_of(
      "horizon_step: 10\n"                    // 1 unknown (typo)
      "beta_cap: 0.9\n"                       // 2
      "beta_cap: 0.8\n"                       // 3 duplicate
      "max_iterations: 1.5\n"                 // 4 not an integer
      "tolerance:\n"                          // 5 null
      "prune_unreachable: maybe\n"            // 6 not a boolean
      "size_law: box\n"                       // 7 unknown name
      "q_diag: [1, 2, 3]\n"                   // 8 wrong length
      "r_diag: [0.1, x]\n"                    // 9 wrong entry
      "initial_guesses: [braking, u_turn]\n"  // 10 unknown guess
      "lane_centres_m: 3.5\n"                 // 11 not a list
      "linear_solver: \"mumps\"\n");          // 12 a quoted string is fine for a name
  EXPECT_NE(m.find("s.yaml:3: beta_cap: duplicate key"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:4: max_iterations: expected an integer, got '1.5'"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:5: tolerance: expected a number, got nothing (null)"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:6: prune_unreachable: expected true or false, got 'maybe'"), std::string::npos)
      << m;
  EXPECT_NE(m.find("s.yaml:7: size_law: unknown value 'box' (valid: confidence_region, linearized_gaussian)"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("s.yaml:8: q_diag: list has 3 entries, expected 4"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:9: r_diag[1]: expected a number, got 'x'"), std::string::npos) << m;
  EXPECT_NE(
      m.find("s.yaml:10: initial_guesses[1]: unknown value 'u_turn' (valid: shifted, lane_keeping, braking, "
             "swing_left, swing_right)"),
      std::string::npos)
      << m;
  EXPECT_NE(m.find("s.yaml:11: lane_centres_m: expected a list, got '3.5'"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:1: horizon_step: unknown key (valid keys here: sample_time_s, horizon_steps,"),
            std::string::npos)
      << m;
  EXPECT_EQ(count_lines(m), 10u) << m;
}

// planner::validate() decides the ranges; its problems come back at the key's line.
TEST(PlannerConfigYaml, ValidationProblemsAtTheKeysLine) {
  const std::string m = error_of(
      "horizon_steps: 0\n"
      "beta_cap: 1\n"
      "q_diag: [0, 1, -1, 1]\n"
      "y_min_m: 10\n"
      "initial_guesses: [braking, braking]\n");
  EXPECT_NE(m.find("s.yaml:1: horizon_steps: value 0 must be in [1, 100]"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:2: beta_cap: value 1 must be in (0, 1)"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:3: q_diag[2]: value -1 must be finite and >= 0"), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:4: y_min_m: value 10 must be < y_max_m="), std::string::npos) << m;
  EXPECT_NE(m.find("s.yaml:5: initial_guesses[1]: value braking is a duplicate"), std::string::npos) << m;
  EXPECT_EQ(count_lines(m), 5u) << m;
  // A cross-key problem whose other half is a default: at the map's line, marked.
  const std::string d = error_of("ax_min_mps2: -5\n");
  EXPECT_NE(d.find("s.yaml:1: braking_guess_ax_mps2: value -6 (default) must be < 0 and >= ax_min_mps2"),
            std::string::npos)
      << d;
}

TEST(PlannerConfigYaml, ABlockInsideALargerFile) {
  const std::string text =
      "service:\n  name: x\n"
      "planner_settings:\n"
      "  horizon_steps: 10\n"
      "  formulation: single_shooting\n"
      "  colour: red\n";
  yaml::KeyReader r("svc.yaml", yaml::parse(text, "svc.yaml").value());
  r.push("service");
  EXPECT_EQ(r.string("name"), "x");
  r.pop();
  auto c = read_planner_config(r, "planner_settings");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().message.rfind("svc.yaml:6: planner_settings.colour: unknown key (valid keys here: ", 0),
            0u)
      << c.error().message;
  EXPECT_EQ(count_lines(c.error().message), 1u) << c.error().message;
  auto st = r.finish();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, c.error().message);  // recorded once in the reader too

  yaml::KeyReader ok("svc.yaml", yaml::parse("planner_settings:\n  horizon_steps: 10\n", "svc.yaml").value());
  auto good = read_planner_config(ok, "planner_settings");
  ASSERT_TRUE(good.ok()) << good.error().message;
  EXPECT_EQ(good->horizon_steps, 10);
  EXPECT_TRUE(ok.finish().ok());

  yaml::KeyReader missing("svc.yaml", yaml::parse("other: 1\n", "svc.yaml").value());
  auto none = read_planner_config(missing, "planner_settings");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message, "svc.yaml:1: planner_settings: missing key");
}

TEST(PlannerConfigYaml, FilesAndGarbage) {
  auto nofile = load_planner_config("/nonexistent/planner.yaml");
  ASSERT_FALSE(nofile.ok());
  EXPECT_EQ(
      nofile.error().message.rfind("/nonexistent/planner.yaml: cannot read the planner settings file", 0), 0u)
      << nofile.error().message;
  EXPECT_NE(error_of("[1, 2]").find("s.yaml:1: expected a map, got a list"), std::string::npos);
  EXPECT_NE(error_of("a: [").find("malformed YAML"), std::string::npos);
  for (const char* s : {"~", "42", "q_diag: {a: 1}", "initial_guesses: []", "initial_guesses: [[x]]",
                        "horizon_steps: 99999999999999999999", "? [k]\n: 1\n"})
    EXPECT_FALSE(parse_planner_config(s, "g.yaml").ok()) << s;
}
