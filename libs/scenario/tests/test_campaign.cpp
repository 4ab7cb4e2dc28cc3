// Campaigns end to end on tiny campaigns of the 10-step minimal scenario: a campaign's runs equal
// the single runs of bftsmpc-sim, intervals contain their estimates, a re-run resumes, a different
// campaign in the directory is refused, a torn runs.jsonl line is cut off; vary files.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bftsmpc/scenario/campaign.hpp"

using namespace bftsmpc;
using namespace bftsmpc::scenario;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kMinimal = std::string(BFTSMPC_SCENARIO_TEST_DATA) + "/minimal.yaml";

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("bftsmpc-campaign-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

/// A summary without its timing fields (wall time and solve times differ between any two runs).
json untimed(json j) {
  j.erase("wall_s");
  j.erase("solve_ms");
  return j;
}

CampaignSpec spec_of(int seeds, std::vector<std::string> vary = {}) {
  CampaignArgs a;
  a.scenario_files = {kMinimal};
  a.seeds = std::to_string(seeds);
  a.first_seed = "3";
  a.methods = {"inverse_plausibility", "tightening"};
  a.vary_files = std::move(vary);
  auto s = make_campaign_spec(a);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.value();
}

CampaignOptions options() {
  CampaignOptions o;
  o.jobs = 2;
  o.worker_argv = {BFTSMPC_SIM_PROGRAM, "worker"};
  return o;
}

std::vector<json> lines(const fs::path& p) {
  std::vector<json> out;
  std::ifstream in(p);
  for (std::string l; std::getline(in, l);) out.push_back(json::parse(l));
  return out;
}

/// The summary.json of `bftsmpc-sim FILE --method M --seed S`.
json single_run(const std::string& file, const std::string& method, std::uint64_t seed, const fs::path& dir) {
  const std::string cmd = std::string(BFTSMPC_SIM_PROGRAM) + " '" + file + "' --method " + method + " --seed " +
                          std::to_string(seed) + " --no-plots --out '" + dir.string() + "' > /dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return json::parse(read(dir / "summary.json"));
}

void expect_inside(const json& estimate, const json& ci, const std::string& what) {
  ASSERT_TRUE(ci.is_array() && ci.size() == 2) << what;
  EXPECT_LE(ci[0].get<double>(), estimate.get<double>() + 1e-12) << what;
  EXPECT_GE(ci[1].get<double>(), estimate.get<double>() - 1e-12) << what;
}

}  // namespace

TEST(Campaign, RunsEqualTheSingleRunsAndIntervalsContainTheirEstimates) {
  const fs::path dir = fresh_dir("equal");
  const CampaignSpec spec = spec_of(2);
  auto plan = prepare_campaign(spec, dir.string());
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  ASSERT_EQ(plan->runs.size(), 4u);
  ASSERT_EQ(plan->pending.size(), 4u);
  auto r = run_campaign(spec, plan.value(), dir.string(), options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->ran, 4u);
  EXPECT_EQ(r->failed, 0u) << (r->failures.empty() ? "" : r->failures.front());
  const auto runs = lines(dir / "runs.jsonl");
  ASSERT_EQ(runs.size(), 4u);
  for (const auto& run : runs) {
    const std::string method = run.at("method");
    const std::uint64_t seed = run.at("seed");
    EXPECT_EQ(untimed(run), untimed(single_run(kMinimal, method, seed, dir / ("single-" + method + std::to_string(seed)))))
        << method << " seed " << seed;
  }
  const json c = json::parse(read(dir / "campaign.json"));
  EXPECT_EQ(c, r->campaign);
  ASSERT_EQ(c.at("scenarios").size(), 1u);
  const auto& sc = c.at("scenarios")[0];
  EXPECT_EQ(sc.at("scenario"), "minimal");
  EXPECT_EQ(sc.at("seeds"), 2);
  for (const auto& m : sc.at("methods")) {
    EXPECT_EQ(m.at("runs"), 2);
    expect_inside(m["j_sim"]["mean"], m["j_sim"]["ci95"], "j_sim");
    expect_inside(m["collision_rate"]["value"], m["collision_rate"]["ci95"], "collision_rate");
    expect_inside(m["violation_rate"]["value"], m["violation_rate"]["ci95"], "violation_rate");
    for (const auto& [other, p] : m.at("paired_vs").items()) {
      EXPECT_EQ(p.at("pairs"), 2) << other;
      expect_inside(p["mean_diff"], p["ci95"], "paired_vs " + other);
    }
    for (const auto& b : m.at("risk_audit"))
      if (b.at("constraints").get<long>() > 0) expect_inside(b["observed_outside"], b["ci95"], "risk_audit");
    for (const char* k : {"criticality", "solve_ms", "degraded_steps", "collisions_ev_moving", "collisions_ev_standing"})
      EXPECT_TRUE(m.contains(k)) << k;
  }
  // The J of each method is the mean of its runs' J.
  double sum = 0;
  for (const auto& run : runs)
    if (run.at("method") == "tightening") sum += run.at("j_sim").get<double>();
  EXPECT_NEAR(sc["methods"][1]["j_sim"]["mean"].get<double>(), sum / 2, 1e-9);
  fs::remove_all(dir);
}

TEST(Campaign, ResumesAfterATornLineAndRefusesADifferentCampaign) {
  const fs::path dir = fresh_dir("resume");
  const CampaignSpec spec = spec_of(1);
  {
    auto plan = prepare_campaign(spec, dir.string());
    ASSERT_TRUE(plan.ok()) << plan.error().message;
    auto r = run_campaign(spec, plan.value(), dir.string(), options());
    ASSERT_TRUE(r.ok()) << r.error().message;
  }
  const std::string complete = read(dir / "runs.jsonl");
  // A killed campaign: the second line cut in the middle.
  const std::size_t first_end = complete.find('\n') + 1;
  {
    std::ofstream(dir / "runs.jsonl", std::ios::trunc) << complete.substr(0, first_end + 40);
  }
  auto plan = prepare_campaign(spec, dir.string());
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_EQ(plan->done.size(), 1u);
  ASSERT_EQ(plan->pending.size(), 1u);
  EXPECT_EQ(read(dir / "runs.jsonl"), complete.substr(0, first_end));  // the torn line is gone
  auto r = run_campaign(spec, plan.value(), dir.string(), options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->resumed, 1u);
  EXPECT_EQ(r->ran, 1u);
  EXPECT_EQ(lines(dir / "runs.jsonl").size(), 2u);
  // Complete: nothing left to do.
  auto again = prepare_campaign(spec, dir.string());
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->pending.empty());
  // Another number of seeds in the same directory is refused, naming the difference.
  auto other = prepare_campaign(spec_of(2), dir.string());
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("holds a different campaign (seeds: was 1, now 2)"), std::string::npos)
      << other.error().message;
  // A directory with other files and no manifest is refused.
  const fs::path foreign = fresh_dir("foreign");
  fs::create_directories(foreign);
  std::ofstream(foreign / "notes.txt") << "mine\n";
  auto f = prepare_campaign(spec, foreign.string());
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("holds no campaign"), std::string::npos) << f.error().message;
  fs::remove_all(dir);
  fs::remove_all(foreign);
}

TEST(Campaign, BadArgumentsAreReportedAtOnceNamingTheValues) {
  CampaignArgs a;
  a.scenario_files = {kMinimal};
  a.seeds = "0";
  a.first_seed = "-1";
  a.methods = {"inverse_plausibility", "fastest"};
  a.size_law = "round";
  auto s = make_campaign_spec(a);
  ASSERT_FALSE(s.ok());
  const std::string m = s.error().message;
  for (const char* part : {"--seeds '0'", "--first-seed '-1'", "--methods 'fastest'", "--size-law 'round'"})
    EXPECT_NE(m.find(part), std::string::npos) << part << " in\n" << m;
}

TEST(Campaign, CommandExitCodes) {
  // 0 done; 2 refused (a different campaign in DIR), nothing run.
  const fs::path dir = fresh_dir("exit");
  std::ostringstream out, err;
  EXPECT_EQ(campaign_command("t", spec_of(1), dir.string(), options(), out, err), kCampaignExitOk) << err.str();
  EXPECT_EQ(campaign_command("t", spec_of(2), dir.string(), options(), out, err), kCampaignExitRefused);
  EXPECT_NE(err.str().find("holds a different campaign"), std::string::npos) << err.str();
  // 1: the worker program does not answer (it is not a worker).
  const fs::path dir2 = fresh_dir("exit-failed");
  CampaignOptions bad = options();
  bad.worker_argv = {"/bin/false"};
  EXPECT_EQ(campaign_command("t", spec_of(1), dir2.string(), bad, out, err), kCampaignExitFailed);
  EXPECT_NE(err.str().find("run failed: minimal/confidence_region/3/"), std::string::npos) << err.str();
  // 130: interrupted before any run finished; runs.jsonl keeps what was done (nothing).
  const fs::path dir3 = fresh_dir("exit-stop");
  CampaignOptions stop = options();
  stop.stop_requested = [] { return true; };
  EXPECT_EQ(campaign_command("t", spec_of(1), dir3.string(), stop, out, err), kCampaignExitInterrupted);
  for (const auto& d : {dir, dir2, dir3}) fs::remove_all(d);
}

TEST(CampaignVary, VariedRunsEqualSingleRunsOnTheWrittenFileAndAreReproducible) {
  const fs::path dir = fresh_dir("vary");
  fs::create_directories(dir);
  const fs::path vary = dir / "minimal.vary.yaml";
  std::ofstream(vary) << "scenario: minimal\nvary:\n"
                         "  - {key: ego.initial_state.vx_mps, offset: [-1.0, 1.0]}\n"
                         "  - {key: \"traffic_participants[0].initial_state.speed_mps\", offset: [-0.5, 0.5]}\n";
  const fs::path out = dir / "campaign";
  const CampaignSpec spec = spec_of(2, {vary.string()});
  auto plan = prepare_campaign(spec, out.string());
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  auto r = run_campaign(spec, plan.value(), out.string(), options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->failed, 0u) << r->failures.front();
  const fs::path f3 = out / "scenarios" / "minimal-seed3.yaml", f4 = out / "scenarios" / "minimal-seed4.yaml";
  ASSERT_TRUE(fs::exists(f3) && fs::exists(f4));
  EXPECT_NE(read(f3), read(f4));
  // The same seed gives the same file.
  auto again = vary_scenario(read(kMinimal), spec.scenarios[0].vary.value(), 3);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again.value(), read(f3));
  for (const auto& run : lines(out / "runs.jsonl")) {
    const std::uint64_t seed = run.at("seed");
    const std::string method = run.at("method");
    EXPECT_EQ(untimed(run), untimed(single_run((seed == 3 ? f3 : f4).string(), method, seed,
                                               dir / ("single-" + method + std::to_string(seed)))));
  }
  fs::remove_all(dir);
}

TEST(CampaignVary, OffsetsStayInTheirRangesAndMassesKeepTheirTotal) {
  const fs::path dir = fresh_dir("vary-ranges");
  fs::create_directories(dir);
  const fs::path vary = dir / "v.yaml";
  std::ofstream(vary) << "scenario: minimal\nvary:\n"
                         "  - {key: ego.initial_state.vx_mps, offset: [2.0, 3.0]}\n"
                         "  - {key: \"evidence.sources[0].profiles[0].keyframes[0]\", masses_offset: 0.1}\n";
  auto v = load_vary_file(vary.string());
  ASSERT_TRUE(v.ok()) << v.error().message;
  auto base = load_scenario(kMinimal);
  ASSERT_TRUE(base.ok());
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    auto text = vary_scenario(read(kMinimal), v.value(), seed);
    ASSERT_TRUE(text.ok()) << text.error().message;
    auto sc = parse_scenario(text.value(), "varied");
    ASSERT_TRUE(sc.ok()) << sc.error().message;  // the loader checks masses + uncertainty = 1
    EXPECT_EQ(sc->seed, seed);
    const double dv = sc->ego.initial.vx_mps - base->ego.initial.vx_mps;
    EXPECT_GE(dv, 2.0);
    EXPECT_LE(dv, 3.0);
  }
  fs::remove_all(dir);
}

TEST(CampaignVary, StrictFileAndKeysThatDoNotResolve) {
  const fs::path dir = fresh_dir("vary-bad");
  fs::create_directories(dir);
  const fs::path bad = dir / "bad.yaml";
  std::ofstream(bad) << "scenario: minimal\nvary:\n"
                        "  - {key: a.b, offset: [1.0, 0.0]}\n"
                        "  - {key: a.b, offset: [0.0, 1.0], masses_offset: 0.1}\n"
                        "  - {key: a.b, scale: 2}\n";
  auto v = load_vary_file(bad.string());
  ASSERT_FALSE(v.ok());
  const std::string m = v.error().message;
  for (const char* part : {"bad.yaml:3: vary[0].offset: lo > hi", "bad.yaml:4: vary[1]: give exactly one",
                           "bad.yaml:5: vary[2]", "scale"})
    EXPECT_NE(m.find(part), std::string::npos) << part << " in\n" << m;
  const fs::path typo = dir / "typo.yaml";
  std::ofstream(typo) << "scenario: minimal\nvary:\n  - {key: \"traffic_participants[TP9].initial_state.x_m\", "
                         "offset: [0.0, 1.0]}\n";
  auto t = load_vary_file(typo.string());
  ASSERT_TRUE(t.ok()) << t.error().message;
  auto r = vary_scenario(read(kMinimal), t.value(), 1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("typo.yaml:3: vary[0].key 'traffic_participants[TP9].initial_state.x_m': "
                                   "'traffic_participants[TP9]': no entry with id/name/tp 'TP9'"),
            std::string::npos)
      << r.error().message;
  // A vary file for a scenario not in the campaign.
  CampaignArgs a;
  a.scenario_files = {kMinimal};
  std::ofstream(dir / "other.yaml") << "scenario: highway\nvary:\n  - {key: seed, offset: [0.0, 1.0]}\n";
  a.vary_files = {(dir / "other.yaml").string()};
  auto s = make_campaign_spec(a);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("for scenario 'highway', which is not in the campaign"), std::string::npos)
      << s.error().message;
  fs::remove_all(dir);
}
