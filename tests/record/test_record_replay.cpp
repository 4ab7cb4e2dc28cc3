// `bftsmpc record` / `bftsmpc replay` with the real processes (Fast DDS): record a lockstep run,
// replay it onto another domain and count with bftsmpc-monitor; replay its planner inputs into a
// planner of the same build and get identical commands; a reader that came first gets the whole
// run. DDS domains 36 (that reader's run), 38 (the run), 96 (the
// timed replay; recorded on 95), 98 (--into planner; recorded on 97), all in the pool shared under
// BFTSMPC_DDS_POOL_LOCK; the bad-input test opens no participant.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

#include "bag.hpp"
#include "monitor_graph_support.hpp"
#include "service_test_support.hpp"

namespace bftsmpc::test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Recording {
  std::string dir, db;
  std::map<std::string, int64_t> counts;  // by topic name
};

/// Records one lockstep highway run on `domain` (each test its own: ctest runs them in parallel
/// processes). Fails the calling test with the reason when a step does not work.
Recording recording(int domain, bool require_summary = true) {
  Recording rec;
  rec.dir = temp_dir("record-" + std::to_string(domain));
  rec.db = rec.dir + "/highway.db";
  Process recorder({bin("bftsmpc"), "record", "--domain", std::to_string(domain), "--out", rec.db},
                   rec.dir + "/record.log");
  // Ready when its 12 readers are in the discovery graph of another participant.
  auto probe = transport::make_participant("fastdds", domain, {.name = "test_probe"});
  if (!probe) ADD_FAILURE() << probe.error().message;
  const bool ready = probe && transport::wait_until(
                                  [&] {
                                    auto g = (*probe)->discovered();
                                    if (!g) return false;
                                    for (const auto& p : *g)
                                      if (p.name == "bftsmpc-record" && p.endpoints.size() == 12) return true;
                                    return false;
                                  },
                                  std::chrono::steady_clock::now() + 30s, nullptr, 50ms);
  if (!ready) {
    ADD_FAILURE() << "the recorder's 12 readers never appeared; see " << rec.dir << "/record.log";
    return rec;
  }
  Process run({bin("bftsmpc"), "run", "highway", "--domain", std::to_string(domain), "--out", rec.dir + "/out",
               "--no-plots"},
              rec.dir + "/run.log");
  if (!run.wait_exit(180s) || run.exit_code() != 0) {
    ADD_FAILURE() << "bftsmpc run failed; see " << rec.dir << "/run.log";
    return rec;
  }
  // The player's summary is its last sample: once it is in the file, the run is recorded.
  const bool has_summary = transport::wait_until(
      [&] {
        auto bag = record::Bag::open(rec.db);
        if (!bag) return false;
        auto topics = (*bag)->topics();
        auto counts = (*bag)->counts();
        if (!topics || !counts) return false;
        for (const auto& t : *topics)
          for (const auto& [id, n] : *counts)
            if (t.id == id && t.name == "bftsmpc/run_summary" && n > 0) return true;
        return false;
      },
      std::chrono::steady_clock::now() + 20s, nullptr, 100ms);
  if (!has_summary && require_summary) ADD_FAILURE() << "the run's summary never reached the recording";
  if (const int rc = recorder.terminate(20s); rc != 0) {
    ADD_FAILURE() << "bftsmpc record exited with " << rc << " after SIGTERM; see " << rec.dir << "/record.log";
    return rec;
  }
  auto bag = record::Bag::open(rec.db);
  if (!bag) {
    ADD_FAILURE() << bag.error().message;
    return rec;
  }
  auto topics = (*bag)->topics();
  auto counts = (*bag)->counts();
  if (!topics || !counts) {
    ADD_FAILURE() << "cannot read " << rec.db;
    return rec;
  }
  std::map<int64_t, std::string> names;
  for (const auto& t : *topics) names[t.id] = t.name;
  for (const auto& [id, n] : *counts) rec.counts[names[id]] = n;
  return rec;
}

// Every step of the run: the recorder joins the domain before the run's services and announces
// itself every 100 ms (transport::kObserverAnnouncePeriod), so each service matches it before it
// writes. With Fast DDS's default 3 s announcements a service that started after the recorder
// could miss it for a whole lockstep run (one of three runs here).
TEST(RecordReplay, RecordsEveryStepOfARunWithASummary) {
  const auto rec = recording(38);
  ASSERT_FALSE(rec.counts.empty()) << "nothing recorded";
  // The lockstep highway run: 75 steps, two TPs, one scripted evidence source per TP.
  EXPECT_EQ(rec.counts.at("bftsmpc/scenario_step"), 75);
  EXPECT_EQ(rec.counts.at("bftsmpc/ego_state"), 75);
  EXPECT_EQ(rec.counts.at("bftsmpc/control_command"), 75);
  EXPECT_EQ(rec.counts.at("bftsmpc/opinion"), 150);
  EXPECT_EQ(rec.counts.at("bftsmpc/risk_assessment"), 150);
  EXPECT_EQ(rec.counts.at("bftsmpc/run_spec"), 1);
  EXPECT_EQ(rec.counts.at("bftsmpc/run_summary"), 1);
  const std::string log = slurp(rec.dir + "/record.log");
  EXPECT_NE(log.find("bftsmpc record: "), std::string::npos) << log;
  EXPECT_NE(log.find("(stopped by signal)"), std::string::npos) << log;
  EXPECT_TRUE(std::regex_search(log, std::regex("bftsmpc/control_command +75 +[0-9]+ +0\n"))) << log;
  // Every message has its writer and both timestamps.
  auto bag = record::Bag::open(rec.db);
  ASSERT_TRUE(bag.ok());
  size_t n = 0, missing = 0;
  ASSERT_TRUE((*bag)->for_each_message({}, [&](const record::BagMessage& m) {
    ++n;
    missing += (m.writer.size() != 33 || m.reception_ns <= 0 || m.source_ns <= 0 || m.data.empty()) ? 1 : 0;
    return true;
  }));
  EXPECT_GT(n, 0u);
  EXPECT_EQ(missing, 0u);
}

// The guarantee behind the test above, for any observer: a participant that joined the domain
// first and announces itself as the recorder and the monitor do (every
// transport::kObserverAnnouncePeriod) receives every sample of a lockstep run, because the player
// starts a run only once every writer of the run has matched every reader it sees on the domain
// (service/reader_match.hpp). Without that rule a stage that matched such a reader late handed it
// only the newest risk assessment per TP (keyed_latest): on a loaded CI host a recording began at
// step 22. (With Fast DDS's default 3 s announcements the player itself may not know of the
// reader when the run starts: one run in the full suite here got no scenario_step at all.)
// DDS domain 36.
TEST(RecordReplay, AReaderThatCameFirstReceivesEverySampleOfTheRun) {
  const int domain = 36;
  const auto dir = temp_dir("reader-first");
  auto part = transport::make_participant(
      "fastdds", domain, {.name = "test_observer", .announce_period = transport::kObserverAnnouncePeriod});
  ASSERT_TRUE(part) << part.error().message;
  std::mutex mu;
  std::set<std::pair<int64_t, int32_t>> risks;
  std::set<int64_t> steps;
  auto risk_sub = (*part)->create_subscriber(topics::risk_assessment,
                                             [&](const msg::RiskAssessment& r, const transport::SampleInfo&) {
                                               std::lock_guard<std::mutex> lk(mu);
                                               risks.insert({r.step, r.tp_id});
                                             });
  ASSERT_TRUE(risk_sub) << risk_sub.error().message;
  auto step_sub = (*part)->create_subscriber(topics::scenario_step,
                                             [&](const msg::ScenarioStep& s, const transport::SampleInfo&) {
                                               std::lock_guard<std::mutex> lk(mu);
                                               steps.insert(s.step);
                                             });
  ASSERT_TRUE(step_sub) << step_sub.error().message;
  Process run({bin("bftsmpc"), "run", "highway", "--domain", std::to_string(domain), "--out", dir + "/out",
               "--no-plots"},
              dir + "/run.log");
  ASSERT_TRUE(run.wait_exit(180s)) << dir << "/run.log";
  ASSERT_EQ(run.exit_code(), 0) << slurp(dir + "/run.log");
  // The highway run: 75 steps, two TPs. Delivery of the last samples may trail the exit a little.
  auto all_here = [&] {
    std::lock_guard<std::mutex> lk(mu);
    return risks.size() == 150 && steps.size() == 75;
  };
  transport::wait_until(all_here, std::chrono::steady_clock::now() + 10s, nullptr, 50ms);
  std::lock_guard<std::mutex> lk(mu);
  EXPECT_EQ(steps.size(), 75u) << "first step received: " << (steps.empty() ? -1 : *steps.begin());
  EXPECT_EQ(risks.size(), 150u) << "first risk assessment received at step "
                                << (risks.empty() ? -1 : risks.begin()->first) << "; see " << dir << "/run.log";
  EXPECT_EQ(slurp(dir + "/run.log").find("not every reader on the DDS domain is matched"), std::string::npos)
      << slurp(dir + "/run.log");
}

TEST(RecordReplay, ReplayedRunShowsTheRecordedCountsInTheMonitor) {
  const auto rec = recording(95);
  ASSERT_FALSE(rec.counts.empty()) << "nothing recorded";
  const auto dir = temp_dir("replay");
  const int domain = 96;
  const std::string mon_log = dir + "/monitor.log";
  Process mon({BFTSMPC_MONITOR_EXE, "--domain", std::to_string(domain), "--json", "--period", "1"}, mon_log);
  Process replay({bin("bftsmpc"), "replay", rec.db, "--domain", std::to_string(domain), "--wait-readers", "1"},
                 dir + "/replay.log");
  ASSERT_TRUE(replay.wait_exit(120s)) << dir << "/replay.log";
  ASSERT_EQ(replay.exit_code(), 0) << slurp(dir + "/replay.log");
  // Every sample of the streams; of a keyed_latest topic (heartbeat, run_spec, run_control: the
  // newest per key) at least one and at most the recorded count, since a key's burst (a service's
  // heartbeats at its state changes, milliseconds apart) may replace a sample before delivery.
  auto same_counts = [&](const json& r) {
    for (const auto& t : r.at("topics")) {
      const auto it = rec.counts.find(t.at("topic").get<std::string>());
      const int64_t want = it == rec.counts.end() ? 0 : it->second;
      const int64_t got = t.at("samples").get<int64_t>();
      const bool latest_only = t.at("profile").get<std::string>() == "keyed_latest";
      if (latest_only ? (got > want || (got == 0) != (want == 0)) : got != want) return false;
    }
    return true;
  };
  const json r = wait_for_report(mon_log, same_counts, 30s);
  EXPECT_FALSE(r.is_null()) << "the monitor never saw the recorded counts; last report:\n"
                            << (read_reports(mon_log).empty() ? "none" : read_reports(mon_log).back().dump(1));
  EXPECT_EQ(mon.terminate(), 0);
}

TEST(RecordReplay, ReplayIntoTheSamePlannerBuildGivesIdenticalCommands) {
  // A recording whose last steps are missing (seen on loaded hosts, docs/record.md) still has to
  // give identical commands on every step it holds.
  const auto rec = recording(97, /*require_summary=*/false);
  ASSERT_FALSE(rec.counts.empty()) << "nothing recorded";
  const auto dir = temp_dir("replay-planner");
  const int domain = 98;
  // The recorded run's own planner config, on this test's domain.
  const std::string cfg = std::regex_replace(slurp(rec.dir + "/out/config/planner.yaml"),
                                             std::regex("domain_id: *[0-9]+"), "domain_id: " + std::to_string(domain));
  ASSERT_NE(cfg.find("domain_id: " + std::to_string(domain)), std::string::npos) << cfg;
  write_file(dir + "/planner.yaml", cfg);
  Process planner({bin("bftsmpc-planner"), "--config", dir + "/planner.yaml"}, dir + "/planner.log");
  Process replay({bin("bftsmpc"), "replay", rec.db, "--into", "planner", "--domain", std::to_string(domain)},
                 dir + "/replay.log");
  ASSERT_TRUE(replay.wait_exit(240s)) << dir << "/replay.log";
  const std::string out = slurp(dir + "/replay.log");
  ASSERT_EQ(replay.exit_code(), 0) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"((\d+) of (\d+) steps identical; max \|du\| 0 m/s\^2, max \|dplan\| 0\n)")))
      << out;
  EXPECT_EQ(m[1], m[2]) << out;
  EXPECT_GE(std::stoi(m[1]), 60) << "too few recorded steps to compare:\n" << out;
  EXPECT_EQ(planner.terminate(), 0) << slurp(dir + "/planner.log");
}

TEST(RecordReplay, BadInputNamesTheValue) {
  const auto dir = temp_dir("record-bad");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"record", "--domain", "500", "--out", dir + "/x.db"}, "bad --domain 500: DDS domain ids are 0..101"},
      {{"record", "--domain", "3", "--out", dir + "/x.db", "--topics", "nope"}, "unknown topic 'nope'"},
      {{"replay", dir + "/missing.db", "--domain", "3"}, "missing.db: no such recording file"},
      {{"replay", dir + "/x.txt", "--domain", "3"}, "x.txt: not a recording"},
      {{"replay", dir + "/x.txt", "--domain", "3", "--rate", "0"}, "bad --rate 0: must be > 0"},
      {{"replay", dir + "/x.txt", "--domain", "3", "--into", "fusion"}, "unknown --into 'fusion' (available: planner)"},
  };
  write_file(dir + "/x.txt", "not a database, just text that is long enough to be a header of something");
  for (const auto& c : cases) {
    std::vector<std::string> argv{bin("bftsmpc")};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    Process p(argv, dir + "/out.log");
    ASSERT_TRUE(p.wait_exit(20s));
    EXPECT_EQ(p.exit_code(), 2) << c.message;
    const std::string log = slurp(dir + "/out.log");
    EXPECT_NE(log.find(c.message), std::string::npos) << "want '" << c.message << "' in: " << log;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.db")) << "a refused record must not create its file";
}

}  // namespace
}  // namespace bftsmpc::test
