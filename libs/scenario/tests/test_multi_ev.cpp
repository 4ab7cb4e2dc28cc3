// Several ego vehicles (multi_ev.hpp): the other_egos block, each EV as a TP of the others (its
// published plan, a deviation, the stated uncertainty), the per-EV run spec, and the two-EV
// scenarios run to their end: no collision, and without the EV-as-TP exchange the highway EVs
// would collide (so the exchange is what keeps them apart).

#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <sstream>

#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/runner.hpp"

using namespace bftsmpc;
using namespace bftsmpc::scenario;

namespace {

std::string path_of(const std::string& name) { return std::string(BFTSMPC_SCENARIOS_DIR) + "/" + name + ".yaml"; }

std::string text_of(const std::string& name) {
  std::ifstream in(path_of(name));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Scenario load(const std::string& name) {
  auto r = load_scenario(path_of(name));
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.value();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

RunOptions options_of(const Scenario& sc) { return {belief::RiskMethod::inverse_plausibility, sc.seed, sc.planner.size_law}; }

// Steps of the run where the two EVs' footprints overlap when every EV is planned alone (its
// single-EV view: it does not see the other EVs).
int collisions_of_blind_evs(const Scenario& sc) {
  const RunOptions opt = options_of(sc);
  std::vector<Scenario> views{single_ev_view(sc, 0), single_ev_view(sc, 1)};
  std::vector<std::unique_ptr<World>> worlds;
  std::vector<std::unique_ptr<InProcessPipeline>> pipelines;
  for (const auto& v : views) {
    worlds.push_back(std::make_unique<World>(v, opt.seed, cost_weights(v)));
    auto p = InProcessPipeline::create(make_run_spec(v, opt.method, opt.size_law, opt.seed, RunMode::lockstep, 0));
    EXPECT_TRUE(p.ok());
    pipelines.push_back(std::move(p.value()));
  }
  int collisions = 0;
  while (!worlds[0]->done()) {
    for (std::size_t i = 0; i < 2; ++i) {
      auto d = pipelines[i]->decide(worlds[i]->observe());
      EXPECT_TRUE(d.ok());
      worlds[i]->step(d->command);
    }
    collisions += overlap(ego_footprint(worlds[0]->ego(), sc.ego), ego_footprint(worlds[1]->ego(), ev_spec(sc, 1)));
  }
  return collisions;
}

}  // namespace

TEST(MultiEv, LoaderReadsTheOtherEgos) {
  const Scenario sc = load("two_ev_highway");
  ASSERT_EQ(ev_count(sc), 2u);
  EXPECT_EQ(ev_id(sc, 0), "ev0");
  EXPECT_EQ(ev_id(sc, 1), "ev1");
  EXPECT_EQ(ev_spec(sc, 1).initial.x_m, -30.0);
  EXPECT_EQ(ev_spec(sc, 1).reference_lane, 1u);  // middle
  EXPECT_EQ(sc.other_egos.plan_uncertainty, 0.1);
  EXPECT_EQ(find_ev(sc, "ev1").value(), 1u);
  auto missing = find_ev(sc, "ev7");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("unknown EV 'ev7'"), std::string::npos) << missing.error().message;
  EXPECT_EQ(ev_count(load("highway")), 1u);
}

TEST(MultiEv, LoaderRejectsBadOtherEgosNamingThem) {
  const std::string text = text_of("two_ev_highway");
  auto dup = parse_scenario(replaced(text, "id: ev1", "id: TP1"), "t.yaml");
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.error().message.find("other_egos.vehicles[0].id: duplicate id 'TP1'"), std::string::npos)
      << dup.error().message;
  auto lane = parse_scenario(replaced(text, "reference_lane: middle", "reference_lane: fast"), "t.yaml");
  ASSERT_FALSE(lane.ok());
  EXPECT_NE(lane.error().message.find("other_egos.vehicles[0].reference_lane: unknown lane 'fast'"), std::string::npos)
      << lane.error().message;
  // A missing key is an error, not an exception (yaml-cpp throws on a const lookup of a missing key).
  auto missing = parse_scenario(replaced(text, "      reference_lane: middle\n", ""), "t.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("reference_lane"), std::string::npos) << missing.error().message;
  for (const char* garbage : {"other_egos: 3", "other_egos: {vehicles: [{id: a}]}", "other_egos: {vehicles: [7]}"}) {
    auto r = parse_scenario(text_of("highway") + garbage + "\n", "t.yaml");
    EXPECT_FALSE(r.ok()) << garbage;
  }
  auto unknown = parse_scenario(replaced(text, "plan_uncertainty: 0.1", "plan_uncertainty: 0.1\n  colour: red"), "t.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("colour"), std::string::npos) << unknown.error().message;
  auto mu = parse_scenario(replaced(text, "plan_uncertainty: 0.1", "plan_uncertainty: 1.5"), "t.yaml");
  ASSERT_FALSE(mu.ok());
  EXPECT_NE(mu.error().message.find("1.5"), std::string::npos) << mu.error().message;
  auto yield = parse_scenario(replaced(text, "    motion_noise_std_mps2: [0.3, 0.1]\n",
                                       "    motion_noise_std_mps2: [0.3, 0.1]\n    yield_to_ev: {}\n"),
                              "t.yaml");
  ASSERT_FALSE(yield.ok());
  EXPECT_NE(yield.error().message.find("TP 'TP1' has yield_to_ev"), std::string::npos) << yield.error().message;
}

TEST(MultiEv, RunSpecOfAnEvHasTheOtherEvsAsTps) {
  const Scenario sc = load("two_ev_highway");
  for (std::size_t ev : {0u, 1u}) {
    const RunSpec spec = make_ev_run_spec(sc, ev, belief::RiskMethod::inverse_plausibility, sc.planner.size_law, 1,
                                          RunMode::lockstep, 0);
    ASSERT_TRUE(validate(spec).ok()) << validate(spec).error().message;
    ASSERT_EQ(spec.tps.size(), 3u);
    EXPECT_EQ(spec.tps[0].name, "TP1");
    EXPECT_EQ(spec.tps[2].name, ev == 0 ? "ev1" : "ev0");
    EXPECT_EQ(spec.tps[2].candidates, (std::vector<std::string>{"plan", "deviates"}));
    ASSERT_EQ(spec.sources.size(), 2u);
    EXPECT_EQ(spec.sources[1].name, "ev_plans");
    EXPECT_EQ(spec.sources[1].kind, EvidenceKind::scripted);
    EXPECT_EQ(spec.sources[1].tps, (std::vector<std::size_t>{2}));
    EXPECT_EQ(spec.planner.v_ref_mps, ev == 0 ? 28.0 : 32.0);
    EXPECT_EQ(spec.planner.lane_centre_y_m, ev == 0 ? 1.75 : 5.25);
  }
  // A single-EV scenario's spec is make_run_spec's.
  const Scenario hw = load("highway");
  const RunSpec a = make_ev_run_spec(hw, 0, belief::RiskMethod::all, hw.planner.size_law, 3, RunMode::lockstep, 7);
  const RunSpec b = make_run_spec(hw, belief::RiskMethod::all, hw.planner.size_law, 3, RunMode::lockstep, 7);
  EXPECT_EQ(a.tps.size(), b.tps.size());
  EXPECT_EQ(a.sources.size(), b.sources.size());
  EXPECT_TRUE(problem_fields_differing(a.planner, b.planner).empty());
}

// The run's spec (what the services see on the wire) lists every EV as a TP and in `evs`; each
// EV's view of it leaves out its own TP and takes its own problem, and is its pipeline's spec.
TEST(MultiEv, RunSpecListsEveryEvAndEachEvsViewLeavesOutItself) {
  const Scenario sc = load("two_ev_highway");
  const RunSpec run = make_multi_ev_run_spec(sc, belief::RiskMethod::inverse_plausibility, sc.planner.size_law, 1,
                                             RunMode::lockstep, 9);
  ASSERT_TRUE(validate(run).ok()) << validate(run).error().message;
  ASSERT_EQ(run.tps.size(), 4u);  // TP1, TP2, ev0, ev1
  EXPECT_EQ(run.tps[2].name, "ev0");
  EXPECT_EQ(run.tps[3].name, "ev1");
  ASSERT_EQ(run.evs.size(), 2u);
  EXPECT_EQ(run.evs[0].id, "ev0");
  EXPECT_EQ(run.evs[0].tp, 2u);
  EXPECT_EQ(run.evs[1].id, "ev1");
  EXPECT_EQ(run.evs[1].tp, 3u);
  EXPECT_EQ(run.evs[1].planner.v_ref_mps, 32.0);
  EXPECT_EQ(run.evs[1].plan_uncertainty, 0.1);
  EXPECT_TRUE(problem_fields_differing(run.planner, run.evs[0].planner).empty());
  EXPECT_EQ(run.sources.back().tps, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(ev_view_tps(run, 0), (std::vector<int>{0, 1, -1, 2}));
  EXPECT_EQ(ev_view_tps(run, 1), (std::vector<int>{0, 1, 2, -1}));
  const RunSpec v1 = ev_view(run, 1);
  ASSERT_EQ(v1.tps.size(), 3u);
  EXPECT_EQ(v1.tps[2].name, "ev0");
  EXPECT_EQ(v1.sources.back().tps, (std::vector<std::size_t>{2}));
  EXPECT_EQ(v1.planner.v_ref_mps, 32.0);
  EXPECT_TRUE(v1.evs.empty());
  ASSERT_TRUE(validate(v1).ok()) << validate(v1).error().message;
  EXPECT_EQ(find_run_ev(run, "ev1").value(), 1u);
  auto bad = find_run_ev(run, "ev7");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "unknown EV 'ev7' in run 9 of scenario 'two_ev_highway' (its EVs: ev0, ev1)");
  // A spec naming an EV twice, or an EV on a TP that does not exist, is refused naming it.
  RunSpec twice = run;
  twice.evs[1].id = "ev0";
  twice.evs[1].tp = 7;
  auto st = validate(twice);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("evs[1] 'ev0': id listed twice"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("evs[1] 'ev0': tp_id 7 unknown (4 TPs)"), std::string::npos) << st.error().message;
  // A single-EV scenario: make_run_spec's spec, no evs, its one EV ev0.
  const Scenario hw = load("highway");
  const RunSpec one = make_multi_ev_run_spec(hw, belief::RiskMethod::all, hw.planner.size_law, 3, RunMode::lockstep, 7);
  EXPECT_TRUE(one.evs.empty());
  EXPECT_EQ(one.tps.size(), hw.tps.size());
  EXPECT_EQ(find_run_ev(one, "ev0").value(), 0u);
  EXPECT_FALSE(find_run_ev(one, "ev1").ok());
}

TEST(MultiEv, PlanCandidateIsThePublishedPlanOneStepOn) {
  EgoSpec spec;
  PublishedPlan plan;
  for (int m = 0; m <= 3; ++m) plan.states.push_back({10.0 * m, 10.0, 2.0, 0.0});  // x, vx, y, vy
  plan.uncertainty = 0.1;
  const EgoState now{10.5, 9.0, 2.0, 0.0};
  const TpObservation o = ev_as_tp(4, now, spec, plan, TpModelSpec{}, 1.0, 3);
  EXPECT_EQ(o.tp, 4u);
  EXPECT_EQ(o.position_m.x, 10.5);
  EXPECT_EQ(o.extent_x_m, spec.length_m);
  ASSERT_EQ(o.candidates.size(), 2u);
  const auto& follows = o.candidates[0].positions_m;
  const auto& deviates = o.candidates[1].positions_m;
  ASSERT_EQ(follows.size(), 3u);
  // ξ_2, ξ_3 of the plan, then ξ_3 moved on one step at its velocity.
  EXPECT_DOUBLE_EQ(follows[0](0), 20.0);
  EXPECT_DOUBLE_EQ(follows[1](0), 30.0);
  EXPECT_DOUBLE_EQ(follows[2](0), 40.0);
  // Its current velocity held.
  EXPECT_DOUBLE_EQ(deviates[0](0), 19.5);
  EXPECT_DOUBLE_EQ(deviates[2](0), 37.5);
  EXPECT_DOUBLE_EQ(deviates[2](1), 2.0);
  // Covariance: grows along the horizon, the same for both.
  const auto& cov = o.candidates[0].position_covariance_m2;
  EXPECT_GT(cov[2](0, 0), cov[0](0, 0));
  EXPECT_GT(cov[0](1, 1), 0.0);
  EXPECT_EQ(cov[2], o.candidates[1].position_covariance_m2[2]);
  // Without a plan, both are the deviation.
  const TpObservation none = ev_as_tp(4, now, spec, PublishedPlan{}, TpModelSpec{}, 1.0, 3);
  EXPECT_EQ(none.candidates[0].positions_m, none.candidates[1].positions_m);
}

TEST(MultiEv, EvidenceStatesThePlansUncertainty) {
  EXPECT_EQ(stated_plan_uncertainty(planner::PlanStatus::optimal, 0.1), 0.1);
  EXPECT_EQ(stated_plan_uncertainty(planner::PlanStatus::degraded_acceptable, 0.2), 0.2);
  EXPECT_EQ(stated_plan_uncertainty(planner::PlanStatus::degraded_soft, 0.1), 1.0);
  EXPECT_EQ(stated_plan_uncertainty(planner::PlanStatus::fallback_brake, 0.1), 1.0);
  PublishedPlan plan;
  plan.states.resize(9);
  plan.uncertainty = 0.1;
  const EvidenceSample e = ev_plan_evidence(1, 2, plan);
  EXPECT_EQ(e.source, 1u);
  EXPECT_EQ(e.tp, 2u);
  EXPECT_EQ(e.kind, EvidenceKind::scripted);
  EXPECT_EQ(e.masses, (std::vector<double>{0.9, 0.0}));
  EXPECT_EQ(e.uncertainty, 0.1);
  const EvidenceSample vacuous = ev_plan_evidence(1, 2, PublishedPlan{});
  EXPECT_EQ(vacuous.masses, (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(vacuous.uncertainty, 1.0);
}

TEST(MultiEv, SingleEvScenarioRunsAsTheSingleEvRunner) {
  const Scenario sc = load("highway");
  auto multi = run_multi_ev(sc, options_of(sc), nullptr);
  auto single = run_in_process(sc, options_of(sc), nullptr);
  ASSERT_TRUE(multi.ok() && single.ok());
  ASSERT_EQ(multi->evs.size(), 1u);
  EXPECT_TRUE(multi->pairs.empty());
  EXPECT_EQ(multi->evs[0].metrics.j_sim, single->metrics.j_sim);
  EXPECT_EQ(multi->evs[0].metrics.min_distance_m, single->metrics.min_distance_m);
  EXPECT_EQ(multi->evs[0].status_counts, single->status_counts);
  // The single-EV runner refuses a scenario with several EVs rather than drop EVs.
  auto refused = run_in_process(load("two_ev_highway"), options_of(sc), nullptr);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("declares 2 EVs"), std::string::npos) << refused.error().message;
}

TEST(TwoEvHighway, NoCollisionAndEv1OvertakesEv0) {
  const Scenario sc = load("two_ev_highway");
  std::ostringstream rec;
  auto r = run_multi_ev(sc, options_of(sc), &rec);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->total_collisions(), 0) << to_json(r.value()).dump(2);
  ASSERT_EQ(r->pairs.size(), 1u);
  EXPECT_GT(r->pairs[0].min_distance_m, 0.5);
  EXPECT_GT(r->pairs[0].overtake_time_s, 0.0);
  EXPECT_EQ(r->pairs[0].overtaker, 1u);
  // Both faster than the traffic (TP1 20 m/s, TP2 22 m/s) on average.
  EXPECT_GT(r->evs[0].metrics.mean_speed_mps, 20.0);
  EXPECT_GT(r->evs[1].metrics.mean_speed_mps, 22.0);
  // header, one line per step, summary.
  std::istringstream lines(rec.str());
  int n = 0;
  for (std::string l; std::getline(lines, l);) ++n;
  EXPECT_EQ(n, sc.simulation.steps + 2);
  // Run again: identical.
  auto again = run_multi_ev(sc, options_of(sc), nullptr);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->evs[0].metrics.j_sim, r->evs[0].metrics.j_sim);
  EXPECT_EQ(again->evs[1].metrics.j_sim, r->evs[1].metrics.j_sim);
}

TEST(TwoEvHighway, EvsBlindToEachOtherCollide) {
  // The counterfactual: each EV planned alone runs into the other. So the EV-as-TP exchange is
  // what keeps the two apart in the test above.
  EXPECT_GT(collisions_of_blind_evs(load("two_ev_highway")), 0);
}

TEST(TwoEvIntersection, NoCollisionBothThroughTheJunction) {
  const Scenario sc = load("two_ev_intersection");
  auto r = run_multi_ev(sc, options_of(sc), nullptr);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->total_collisions(), 0) << to_json(r.value()).dump(2);
  // Both pass the junction (x = 0) well: ev0 starts at −45 m, ev1 at −60 m.
  EXPECT_GT(r->evs[0].metrics.progress_m, 60.0);
  EXPECT_GT(r->evs[1].metrics.progress_m, 75.0);
  EXPECT_GT(r->pairs[0].min_distance_m, 0.5);
  EXPECT_LT(r->pairs[0].overtake_time_s, 0.0);  // ev1 stays behind
}
