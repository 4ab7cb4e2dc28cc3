// Decision pipeline stages: fusion of scripted and measurement evidence through libs/belief,
// the planner config of a scenario, and one in-process step; the bftsmpc-sim program's outputs.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/runner.hpp"

using namespace bftsmpc;
using namespace bftsmpc::scenario;
namespace fs = std::filesystem;

namespace {

Scenario minimal() {
  auto r = load_scenario(std::string(BFTSMPC_SCENARIO_TEST_DATA) + "/minimal.yaml");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.value();
}

EvidenceSource measurement_source(double discount) {
  EvidenceSource m;
  m.name = "lidar";
  m.kind = EvidenceKind::measurement;
  m.tps = {0};
  m.position_noise_std_m = 0.05;
  m.likelihood_std_m = 1.0;
  m.discount_rate = discount;
  m.perturbation_gain = 0.5;
  m.perturbation_window_steps = 5;
  return m;
}

RunSpec spec_of(const Scenario& sc, SizeLaw law = SizeLaw::confidence_region) {
  return make_run_spec(sc, belief::RiskMethod::inverse_plausibility, law, 1, RunMode::lockstep, 1);
}

}  // namespace

TEST(ScenarioFusion, ScriptedSampleIsTheOpinion) {
  Scenario sc = minimal();
  auto f = FusionStage::create(spec_of(sc));
  ASSERT_TRUE(f.ok()) << f.error().message;
  EvidenceSample e{0, 0, EvidenceKind::scripted, {0.3, 0.2}, 0.5, {}};
  auto ops = f->fuse({e});
  ASSERT_TRUE(ops.ok()) << ops.error().message;
  ASSERT_EQ(ops->size(), 1u);
  EXPECT_NEAR((*ops)[0].opinion.mass(belief::singleton(0)), 0.3, 1e-12);
  EXPECT_NEAR((*ops)[0].opinion.mass(belief::singleton(1)), 0.2, 1e-12);
  EXPECT_NEAR((*ops)[0].opinion.uncertainty(), 0.5, 1e-12);
}

TEST(ScenarioFusion, MeasurementFavoursTheCandidateTheTpIsOnAndDiscountingLeavesUncertainty) {
  Scenario sc = minimal();
  sc.evidence = {measurement_source(0.1)};
  auto f = FusionStage::create(spec_of(sc));
  ASSERT_TRUE(f.ok()) << f.error().message;
  World w(sc, 3, CostWeights{});
  belief::Opinion last = belief::MassFunction::vacuous(2);
  for (int k = 0; k < 6; ++k) {
    Observation o = w.observe();
    ASSERT_EQ(o.evidence.size(), 1u);
    EXPECT_EQ(o.evidence[0].kind, EvidenceKind::measurement);
    ASSERT_EQ(o.evidence[0].candidate_offsets_m.size(), 2u);
    EXPECT_NEAR(o.evidence[0].candidate_offsets_m[1], -3.5, 0.3);  // 3.5 m right of the change path
    auto ops = f->fuse(o.evidence);
    ASSERT_TRUE(ops.ok()) << ops.error().message;
    last = (*ops)[0].opinion;
    w.step({0, 0});
  }
  // On the keep path, 3.5 m (3.5 σ) from the change path: keep dominates; μ >= the discount rate.
  EXPECT_GT(last.mass(belief::singleton(0)), 0.85);
  EXPECT_LT(last.mass(belief::singleton(1)), 0.01);
  EXPECT_GE(last.uncertainty(), 0.1 - 1e-12);
}

TEST(ScenarioFusion, TwoSourcesAreCumulativelyFusedAndTimeUpdateStartsFromIgnorance) {
  Scenario sc = minimal();
  sc.evidence.push_back(measurement_source(0.3));
  auto f = FusionStage::create(spec_of(sc));
  ASSERT_TRUE(f.ok());
  EvidenceSample scripted{0, 0, EvidenceKind::scripted, {0.3, 0.2}, 0.5, {}};
  EvidenceSample measured{1, 0, EvidenceKind::measurement, {}, 0.0, {0.0, -3.5}};
  auto ops = f->fuse({scripted, measured});
  ASSERT_TRUE(ops.ok()) << ops.error().message;
  // By hand: measured b = softmax(-d²/2) = [.99782, .00218], μ = 0 (first sample), discounted by .3
  // → [.69847, .00153 | .3]; CBF with [.3, .2 | .5] → [.67575, .09348 | .23077]; the sources
  // disagree (doc = .23529, α = .76471) → [.51671, .07148 | .41181].
  EXPECT_NEAR((*ops)[0].opinion.mass(belief::singleton(0)), 0.5167093, 1e-6);
  EXPECT_NEAR((*ops)[0].opinion.mass(belief::singleton(1)), 0.0714816, 1e-6);
  EXPECT_NEAR((*ops)[0].opinion.uncertainty(), 0.4118091, 1e-6);

  Scenario tu = minimal();
  tu.fusion.time_update = true;
  auto g = FusionStage::create(spec_of(tu));
  ASSERT_TRUE(g.ok());
  EvidenceSample sure{0, 0, EvidenceKind::scripted, {0.8, 0.1}, 0.1, {}};
  auto first = g->fuse({sure});
  ASSERT_TRUE(first.ok());
  // WBF of ω0 = [.05, .05 | .9] with [.8, .1 | .1]: pulled towards the new evidence, not equal to it.
  double b0 = (*first)[0].opinion.mass(belief::singleton(0));
  EXPECT_GT(b0, 0.5);
  EXPECT_LT(b0, 0.8);
  auto second = g->fuse({sure});
  ASSERT_TRUE(second.ok());
  EXPECT_GT((*second)[0].opinion.mass(belief::singleton(0)), b0);  // converging over time
}

TEST(ScenarioFusion, MissingEvidenceIsAnError) {
  Scenario sc = minimal();
  auto f = FusionStage::create(spec_of(sc));
  ASSERT_TRUE(f.ok());
  auto ops = f->fuse({});
  ASSERT_FALSE(ops.ok());
  EXPECT_NE(ops.error().message.find("TP1"), std::string::npos);
}

TEST(ScenarioPlannerConfig, TakesTheScenarioNumbers) {
  Scenario sc = minimal();
  auto c = planner_config(sc, SizeLaw::linearized_gaussian);
  EXPECT_DOUBLE_EQ(c.sample_time_s, 0.2);
  EXPECT_EQ(c.horizon_steps, 8);
  EXPECT_DOUBLE_EQ(c.v_ref_mps, 25.0);
  EXPECT_DOUBLE_EQ(c.lane_centre_y_m, 1.75);
  ASSERT_EQ(c.lane_centres_m.size(), 2u);
  EXPECT_DOUBLE_EQ(c.y_max_m, 6.0);
  EXPECT_DOUBLE_EQ(c.ax_min_mps2, -9.0);
  EXPECT_EQ(c.size_law, planner::SizeLaw::linearized_gaussian);
  EXPECT_TRUE(planner::validate(c).ok());
  auto p = risk_params(sc);
  EXPECT_DOUBLE_EQ(p.gamma, 0.5);
  EXPECT_DOUBLE_EQ(p.beta_all, 0.85);
}

TEST(ScenarioInProcess, ShortRunIsFiniteAndRecordsEveryStep) {
  Scenario sc = minimal();
  std::ostringstream rec;
  auto r = run_in_process(sc, RunOptions{belief::RiskMethod::inverse_plausibility, 7, SizeLaw::confidence_region}, &rec);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->metrics.steps, 10);
  EXPECT_EQ(r->metrics.collisions, 0);
  EXPECT_TRUE(std::isfinite(r->metrics.j_sim));
  EXPECT_GT(r->metrics.mean_speed_mps, 20.0);  // accelerating towards v_ref = 25 on a free lane
  int lines = 0;
  std::istringstream in(rec.str());
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 12);  // header + 10 steps + summary
  auto back = summary_from_json(to_json(r.value()));
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_DOUBLE_EQ(back->metrics.j_sim, r->metrics.j_sim);
  EXPECT_EQ(back->metrics.collisions_ev_moving, r->metrics.collisions_ev_moving);
  EXPECT_EQ(back->metrics.collisions_ev_standing, r->metrics.collisions_ev_standing);
  EXPECT_EQ(back->method, "inverse_plausibility");
}

TEST(ScenarioSimProgram, WritesSummaryWithTheDocumentedFieldsAndRejectsBadFiles) {
  fs::path out = fs::temp_directory_path() / ("bftsmpc-sim-test-" + std::to_string(::getpid()));
  std::string sim = std::string(BFTSMPC_SIM_PROGRAM);
  std::string cmd = sim + " " + BFTSMPC_SCENARIO_TEST_DATA + "/minimal.yaml --method tightening --seed 3 --no-plots --out " +
                    out.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out / "summary.json");
  auto j = nlohmann::json::parse(in);
  for (const char* k : {"scenario", "method", "seed", "steps", "j_sim", "collisions", "collisions_ev_moving",
                        "collisions_ev_standing", "safety_violations",
                        "min_safety_value", "min_distance_m", "mean_speed_mps", "progress_m", "degraded_steps",
                        "solve_ms", "wall_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["method"], "tightening");
  EXPECT_EQ(j["seed"], 3);
  EXPECT_TRUE(j["solve_ms"].contains("median") && j["solve_ms"].contains("p99") && j["solve_ms"].contains("max"));
  EXPECT_TRUE(fs::exists(out / "record.jsonl"));
  std::string bad = sim + " " + BFTSMPC_SCENARIO_TEST_DATA + "/bad_many.yaml --method all --no-plots --out " +
                    out.string() + " 2> " + (out / "err.txt").string();
  int rc = std::system(bad.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::ifstream err(out / "err.txt");
  std::string text((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("bad_many.yaml:"), std::string::npos) << text;
  std::string badm = sim + " " + BFTSMPC_SCENARIO_TEST_DATA + "/minimal.yaml --method fastest --no-plots --out " +
                     out.string() + " 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(badm.c_str())), 2);
  fs::remove_all(out);
}

// The planner's u_{-1} (cost (10), S-term) is the input the world applied, carried in the
// observation, not the planner's own previous command (they differ after a late command).
TEST(ScenarioPlanning, UsesTheInputTheWorldApplied) {
  Scenario sc = minimal();
  World w(sc, 3, CostWeights{});
  Observation o = w.observe();
  EXPECT_DOUBLE_EQ(o.last_applied.ax_mps2, 0.0);  // step 0: nothing applied yet
  std::vector<std::vector<belief::CandidateRisk>> risk;
  for (const auto& tp : o.tps) risk.emplace_back(tp.candidates.size(), belief::CandidateRisk{0.85, 1.0, true});
  auto u0_after = [&](double applied_ay) {
    auto stage = PlanningStage::create(spec_of(sc));
    EXPECT_TRUE(stage.ok()) << stage.error().message;
    Observation obs = o;
    obs.last_applied = {0.0, applied_ay};
    return stage->plan(obs, risk).u0;
  };
  const Eigen::Vector2d left = u0_after(2.0), right = u0_after(-2.0), none = u0_after(0.0);
  // S = diag(0.1, 10) penalises a change of a_y: the command follows the applied a_y.
  EXPECT_GT(left(1), none(1) + 0.1) << left.transpose() << " vs " << none.transpose();
  EXPECT_LT(right(1), none(1) - 0.1) << right.transpose() << " vs " << none.transpose();
  // The world reports what it applied: after stepping with the planner's u0 (lockstep) the next
  // observation carries exactly that u0, so lockstep runs plan as before (the scenario claims and
  // the DDS == in-process matrix tests check the whole runs).
  auto stage = PlanningStage::create(spec_of(sc));
  ASSERT_TRUE(stage.ok());
  Observation obs = o;
  const auto first = stage->plan(obs, risk);
  w.step({first.u0(0), first.u0(1)});
  Observation o2 = w.observe();
  EXPECT_DOUBLE_EQ(o2.last_applied.ax_mps2, first.u0(0));
  EXPECT_DOUBLE_EQ(o2.last_applied.ay_mps2, first.u0(1));
}

TEST(ScenarioRunSpec, CarriesWhatTheStagesNeedAndTheModeDecidesTheTimeLimits) {
  Scenario sc = minimal();
  sc.evidence.push_back(measurement_source(0.3));
  RunSpec lock = make_run_spec(sc, belief::RiskMethod::tightening, SizeLaw::linearized_gaussian, 9, RunMode::lockstep, 42);
  EXPECT_TRUE(validate(lock).ok()) << validate(lock).error().message;
  EXPECT_EQ(lock.run_id, 42u);
  EXPECT_EQ(lock.seed, 9u);
  EXPECT_EQ(lock.method, belief::RiskMethod::tightening);
  ASSERT_EQ(lock.tps.size(), sc.tps.size());
  EXPECT_EQ(lock.tps[0].candidates.size(), sc.tps[0].candidates.size());
  ASSERT_EQ(lock.sources.size(), 2u);
  EXPECT_EQ(lock.sources[1].kind, EvidenceKind::measurement);
  EXPECT_EQ(lock.sources[1].tps, std::vector<std::size_t>{0});
  EXPECT_DOUBLE_EQ(lock.sources[1].discount_rate, 0.3);
  EXPECT_EQ(lock.planner.size_law, planner::SizeLaw::linearized_gaussian);
  EXPECT_DOUBLE_EQ(lock.planner.max_cpu_time_s, 10.0);  // lockstep: determinism over real time
  EXPECT_DOUBLE_EQ(lock.planner.step_time_budget_s, 60.0);
  RunSpec rt = make_run_spec(sc, belief::RiskMethod::tightening, SizeLaw::linearized_gaussian, 9, RunMode::realtime, 42);
  EXPECT_DOUBLE_EQ(rt.planner.max_cpu_time_s, planner::PlannerConfig{}.max_cpu_time_s);  // the library's limits
  EXPECT_DOUBLE_EQ(rt.planner.step_time_budget_s, planner::PlannerConfig{}.step_time_budget_s);
}

TEST(ScenarioRunSpec, WithProblemCopiesTheProblemAndKeepsTheSolverSettings) {
  Scenario sc = minimal();
  RunSpec spec = spec_of(sc, SizeLaw::linearized_gaussian);
  planner::PlannerConfig settings;
  settings.max_iterations = 17;
  settings.tolerance = 1e-5;
  settings.horizon_steps = 3;
  auto c = with_problem(settings, spec.planner);
  EXPECT_EQ(c.max_iterations, 17);
  EXPECT_DOUBLE_EQ(c.tolerance, 1e-5);
  EXPECT_EQ(c.horizon_steps, spec.planner.horizon_steps);
  EXPECT_DOUBLE_EQ(c.v_ref_mps, spec.planner.v_ref_mps);
  EXPECT_EQ(c.lane_centres_m, spec.planner.lane_centres_m);
  EXPECT_EQ(c.size_law, planner::SizeLaw::linearized_gaussian);
}

TEST(ScenarioRunSpec, ValidateNamesEveryInconsistency) {
  RunSpec s = spec_of(minimal());
  s.tps[0].candidates.push_back(s.tps[0].candidates[0]);  // duplicate name
  s.sources[0].tps.push_back(7);                          // unknown TP
  s.planner.horizon_steps = 0;
  s.step_s = 0.1;                                         // differs from the planner's T
  auto st = validate(s);
  ASSERT_FALSE(st.ok());
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("duplicate candidate names"), std::string::npos) << m;
  EXPECT_NE(m.find("tp_id 7 unknown"), std::string::npos) << m;
  EXPECT_NE(m.find("horizon_steps=0"), std::string::npos) << m;
  EXPECT_NE(m.find("differs from dt_s"), std::string::npos) << m;
  RunSpec silent = spec_of(minimal());
  silent.sources[0].tps.clear();
  auto st2 = validate(silent);
  ASSERT_FALSE(st2.ok());
  EXPECT_NE(st2.error().message.find("no source reports on it"), std::string::npos) << st2.error().message;
}
