// `bftsmpc campaign --backend slurm` through a real single-node Slurm cluster (slurm_cluster.hpp,
// started and stopped by this test): a 40-run campaign as a 4-task job array gives exactly the
// runs and campaign.json of the same campaign on the local backend (timings aside); a task whose
// runs are lost is listed by merge (exit 1) and resubmitted alone, after which the campaign is
// whole and equal again. Fails with the daemons' logs when the cluster cannot start.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "launcher_test_support.hpp"
#include "slurm_cluster.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// `j` without the timing keys (wall_s, solve_ms) anywhere: what two runs of the same campaign
/// must agree on.
json without_timings(json j) {
  if (j.is_object()) {
    j.erase("wall_s");
    j.erase("solve_ms");
    for (auto& [k, v] : j.items()) v = without_timings(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = without_timings(v);
  }
  return j;
}

/// runs.jsonl by run key ("scenario/size_law/seed/method"), timings removed.
std::map<std::string, json> runs_by_key(const std::string& path) {
  std::map<std::string, json> out;
  std::istringstream in(test::read_text(path));
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    const json j = json::parse(line);
    const std::string key = j.at("scenario").get<std::string>() + "/" + j.at("size_law").get<std::string>() +
                            "/" + std::to_string(j.at("seed").get<std::uint64_t>()) + "/" +
                            j.at("method").get<std::string>();
    EXPECT_EQ(out.count(key), 0u) << "a run twice in " << path << ": " << key;
    out[key] = without_timings(j);
  }
  return out;
}

void expect_same_campaign(const std::string& local, const std::string& slurm) {
  const auto a = runs_by_key(local + "/runs.jsonl"), b = runs_by_key(slurm + "/runs.jsonl");
  EXPECT_EQ(a.size(), 40u);
  EXPECT_EQ(b.size(), 40u);
  for (const auto& [key, run] : a) {
    ASSERT_TRUE(b.count(key)) << key << " missing from the Slurm campaign";
    EXPECT_EQ(run, b.at(key)) << key;
  }
  EXPECT_EQ(without_timings(json::parse(test::read_text(local + "/campaign.json"))),
            without_timings(json::parse(test::read_text(slurm + "/campaign.json"))));
}

}  // namespace

TEST(CampaignSlurm, FortyRunArrayEqualsTheLocalCampaignAndAFailedTaskIsResubmittedAlone) {
  const std::string dir = test::temp_dir("campaign-slurm");
  test::SlurmCluster cluster(dir + "/cluster");
  const Status up = cluster.start(120000ms);
  ASSERT_TRUE(up) << up.error().message;

  const std::string local = dir + "/local", slurm = dir + "/slurm";
  const std::vector<std::string> campaign = {"campaign", BFTSMPC_MINIMAL_SCENARIO, "--seeds",
                                             "8"};  // × 5 methods
  std::vector<std::string> a = campaign, b = campaign;
  for (const std::string& x : {"--jobs", "2", "--out", local.c_str()}) a.push_back(x);
  for (const std::string& x : {"--backend", "slurm", "--tasks", "4", "--wait", "--out", slurm.c_str()})
    b.push_back(x);
  auto rl = test::run_launcher(a, dir + "/local.txt", 240000ms);
  ASSERT_EQ(rl.exit_code, 0) << rl.output;
  auto rs = test::run_launcher(b, dir + "/slurm.txt", 240000ms);
  ASSERT_EQ(rs.exit_code, 0) << rs.output;
  EXPECT_NE(rs.output.find("40 to run in 4 Slurm array tasks"), std::string::npos) << rs.output;
  EXPECT_NE(rs.output.find("(tasks 0,1,2,3)"), std::string::npos) << rs.output;
  EXPECT_NE(rs.output.find("40 of 40 runs in"), std::string::npos) << rs.output;
  EXPECT_NE(rs.output.find("| tightening | 8 |"), std::string::npos) << rs.output;  // the same table as local
  for (int k = 0; k < 4; ++k)  // each task ran its own share into its own runs file
    EXPECT_EQ(runs_by_key(slurm + "/slurm/task-" + std::to_string(k) + "/runs.jsonl").size(), 10u) << k;
  expect_same_campaign(local, slurm);

  // Task 2's runs are lost (its node's disk, say): merge lists it and only it, resubmit runs it alone.
  fs::remove_all(slurm + "/slurm/task-2");
  fs::remove(slurm + "/runs.jsonl");
  auto merged = test::run_launcher({"campaign", "merge", slurm}, dir + "/merge.txt", 60000ms);
  EXPECT_EQ(merged.exit_code, 1) << merged.output;
  EXPECT_NE(merged.output.find("task 2 failed: 10 of 10 runs missing"), std::string::npos) << merged.output;
  EXPECT_EQ(merged.output.find("task 1 failed"), std::string::npos) << merged.output;
  EXPECT_NE(merged.output.find("campaign resubmit " + slurm + " --tasks 2"), std::string::npos)
      << merged.output;
  EXPECT_NE(merged.output.find("30 of 40 runs in"), std::string::npos) << merged.output;
  auto again = test::run_launcher({"campaign", "resubmit", slurm, "--wait"}, dir + "/resubmit.txt", 240000ms);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("(tasks 2)"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("merged 10 runs"), std::string::npos) << again.output;
  expect_same_campaign(local, slurm);

  // A second submission into the same directory is refused, naming the way forward.
  auto twice = test::run_launcher(b, dir + "/twice.txt", 60000ms);
  EXPECT_EQ(twice.exit_code, 2) << twice.output;
  EXPECT_NE(twice.output.find("already holds a campaign submitted to Slurm"), std::string::npos)
      << twice.output;
  cluster.stop();
  fs::remove_all(dir);
}

TEST(CampaignSlurm, SharesDealThePendingRunsRoundRobinToAtMostOneTaskPerRun) {
  scenario::CampaignPlan plan;
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    plan.runs.push_back(
        {"s", scenario::SizeLaw::confidence_region, seed, belief::RiskMethod::tightening, ""});
  plan.pending = {0, 2, 3, 4};  // run 1 (seed 2) is done
  const auto two = scenario::slurm_shares(plan, 2);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0], (std::vector<std::string>{"s/confidence_region/1/tightening",
                                              "s/confidence_region/4/tightening"}));
  EXPECT_EQ(two[1], (std::vector<std::string>{"s/confidence_region/3/tightening",
                                              "s/confidence_region/5/tightening"}));
  EXPECT_EQ(scenario::slurm_shares(plan, 10).size(), 4u);  // never an empty task
  plan.pending.clear();
  EXPECT_TRUE(scenario::slurm_shares(plan, 3).empty());
}

TEST(CampaignSlurm, MergeOfADirectoryNotSubmittedToSlurmIsRefusedNamingIt) {
  const std::string dir = test::temp_dir("campaign-slurm-merge");
  auto r = test::run_launcher({"campaign", "merge", dir}, dir + "/merge.txt");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(dir + ": not a campaign submitted to Slurm"), std::string::npos) << r.output;
  fs::remove_all(dir);
}
