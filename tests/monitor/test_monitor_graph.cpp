// bftsmpc-monitor's discovery graph, QoS mismatches and beliefs view against the real services
// (`bftsmpc run highway --realtime`), on Fast DDS and on Cyclone DDS, and a killed service
// leaving the graph within its lease; --echo -n/--field/--once and --list-domains. DDS domains
// 93..100 (one per test).

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "bftsmpc/monitor/canonical_topics.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "monitor_graph_support.hpp"
#include "service_test_support.hpp"

namespace bftsmpc::test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

struct Expected {
  std::string service;
  std::vector<std::string> writers, readers;
};

/// docs/services.md: what every service publishes and reads.
const std::vector<Expected> kServices = {
    {"scenario",
     {"run_spec", "run_control", "run_summary", "evidence", "scenario_step", "candidate_trajectories", "ego_state",
      "heartbeat"},
     {"control_command", "opinion", "risk_assessment", "heartbeat"}},
    {"perception_fusion", {"opinion", "heartbeat"}, {"run_spec", "run_control", "scenario_step", "evidence"}},
    {"belief", {"risk_assessment", "heartbeat"}, {"run_spec", "run_control", "opinion"}},
    {"planner",
     {"control_command", "heartbeat"},
     {"run_spec", "run_control", "scenario_step", "ego_state", "candidate_trajectories", "risk_assessment"}},
};

/// The canonical profile of a topic as the monitor prints it.
std::map<std::string, transport::Qos> canonical_qos() {
  std::map<std::string, transport::Qos> m;
  monitor::for_each_canonical_topic([&](const auto& t) { m[std::string(t.name)] = transport::qos_of(t.profile); });
  return m;
}

bool has_all_endpoints(const json& report) {
  for (const auto& s : kServices) {
    const auto* p = find_participant(report, s.service);
    if (!p) return false;
    for (const auto& w : s.writers)
      if (!find_endpoint(*p, "bftsmpc/" + w, "writer")) return false;
    for (const auto& r : s.readers)
      if (!find_endpoint(*p, "bftsmpc/" + r, "reader")) return false;
  }
  return true;
}

class MonitorGraph : public ::testing::TestWithParam<std::string> {};

// One real run per backend: every service's endpoints with their QoS, a deliberately
// mismatched reader and writer of this test flagged, and the beliefs view equal to what the
// services published (collected here from DDS).
TEST_P(MonitorGraph, ServicesEndpointsQosMismatchesAndBeliefs) {
  const std::string backend = GetParam();
  const int domain = backend == "fastdds" ? 93 : 94;
  const auto dir = temp_dir("monitor-graph-" + backend);
  auto part = transport::make_participant(backend, domain, {.name = "test_mismatch"});
  ASSERT_TRUE(part.ok()) << part.error().message;
  // Mismatches: a reader requesting a 50 ms deadline from the scenario's ego_state writer
  // (infinite deadline), and a reliable reader of this test's own best-effort writer.
  transport::Qos deadline_qos = transport::qos_of(transport::QosProfile::reliable);
  deadline_qos.deadline_ns = 50'000'000;
  auto deadline_reader = (*part)->create_subscriber<msg::EgoState>(topics::ego_state.name, deadline_qos);
  ASSERT_TRUE(deadline_reader.ok()) << deadline_reader.error().message;
  auto part2 = transport::make_participant(backend, domain, {.name = "test_best_effort"});
  ASSERT_TRUE(part2.ok()) << part2.error().message;
  auto be_writer = (*part2)->create_publisher<msg::Evidence>(
      "bftsmpc/test_probe", transport::Qos{transport::Reliability::best_effort, transport::Durability::volatile_, 4});
  ASSERT_TRUE(be_writer.ok());
  auto rel_reader = (*part)->create_subscriber<msg::Evidence>(
      "bftsmpc/test_probe", transport::Qos{transport::Reliability::reliable, transport::Durability::volatile_, 4});
  ASSERT_TRUE(rel_reader.ok());
  Collector<msg::Opinion> opinions(**part, topics::opinion);
  Collector<msg::RiskAssessment> risks(**part, topics::risk_assessment);

  const std::string mon_log = dir + "/monitor.log";
  Process mon({BFTSMPC_MONITOR_EXE, "--domain", std::to_string(domain), "--transport", backend, "--json", "--period",
               "1"},
              mon_log);
  Process run({bin("bftsmpc"), "run", "highway", "--realtime", "--domain", std::to_string(domain), "--transport",
               backend, "--out", dir + "/out", "--no-plots"},
              dir + "/run.log");

  const json live = wait_for_report(mon_log, has_all_endpoints, 60s);
  ASSERT_FALSE(live.is_null()) << "no report with every service's endpoints within 60 s; see " << mon_log;
  const auto qos = canonical_qos();
  for (const auto& s : kServices) {
    const auto* p = find_participant(live, s.service);
    EXPECT_FALSE(p->at("host").get<std::string>().empty()) << s.service;
    EXPECT_GT(p->at("pid").get<int>(), 0) << s.service;
    auto check = [&](const std::string& topic, const std::string& kind) {
      const auto* e = find_endpoint(*p, "bftsmpc/" + topic, kind);
      const auto& want = qos.at("bftsmpc/" + topic);
      const auto& q = e->at("qos");
      EXPECT_EQ(q.at("reliability"), want.reliability == transport::Reliability::reliable ? "reliable" : "best_effort")
          << s.service << " " << kind << " " << topic;
      EXPECT_EQ(q.at("durability"),
                want.durability == transport::Durability::transient_local ? "transient_local" : "volatile")
          << s.service << " " << kind << " " << topic;
      if (kind == "writer")
        EXPECT_EQ(q.at("history"), want.history_depth) << s.service << " " << topic;
      else
        EXPECT_TRUE(q.at("history").is_null()) << "readers do not announce HISTORY: " << s.service << " " << topic;
      EXPECT_TRUE(q.at("deadline_s").is_null()) << s.service << " " << kind << " " << topic;
    };
    for (const auto& w : s.writers) check(w, "writer");
    for (const auto& r : s.readers) check(r, "reader");
  }

  const json flagged = wait_for_report(
      mon_log,
      [](const json& r) {
        bool deadline = false, reliability = false;
        for (const auto& m : r.at("qos_mismatches")) {
          const auto w = m.at("writer").get<std::string>(), rd = m.at("reader").get<std::string>();
          deadline |= m.at("topic") == "bftsmpc/ego_state" && m.at("policy") == "deadline" &&
                      w.rfind("scenario[", 0) == 0 && rd.rfind("test_mismatch[", 0) == 0;
          reliability |= m.at("topic") == "bftsmpc/test_probe" && m.at("policy") == "reliability" &&
                         w.rfind("test_best_effort[", 0) == 0 && rd.rfind("test_mismatch[", 0) == 0;
        }
        return deadline && reliability;
      },
      30s);
  EXPECT_FALSE(flagged.is_null()) << "the two mismatches were not flagged; see " << mon_log;
  if (!flagged.is_null())
    for (const auto& m : flagged.at("qos_mismatches"))  // nothing else: the services match each other
      EXPECT_TRUE(m.at("topic") == "bftsmpc/ego_state" || m.at("topic") == "bftsmpc/test_probe") << m.dump();

  ASSERT_TRUE(run.wait_exit(120s)) << "run did not finish; see " << dir << "/run.log";
  EXPECT_EQ(run.exit_code(), 0) << dir << "/run.log";
  // The run's last opinion and risk per TP, as published, against the monitor's last report.
  std::map<int32_t, msg::Opinion> last_op;
  std::map<int32_t, msg::RiskAssessment> last_risk;
  for (const auto& o : opinions.matching([](const msg::Opinion&) { return true; }))
    if (!last_op.count(o.tp_id) || o.step >= last_op[o.tp_id].step) last_op[o.tp_id] = o;
  for (const auto& r : risks.matching([](const msg::RiskAssessment&) { return true; }))
    if (!last_risk.count(r.tp_id) || r.step >= last_risk[r.tp_id].step) last_risk[r.tp_id] = r;
  ASSERT_FALSE(last_op.empty());
  const int64_t last_step = last_op.begin()->second.step;
  const json final_view = wait_for_report(
      mon_log,
      [&](const json& r) {
        if (r.at("beliefs").size() != last_op.size()) return false;
        for (const auto& b : r.at("beliefs"))
          if (b.at("step").is_null() || b.at("step").get<int64_t>() != last_step || b.at("risk_step").is_null() ||
              b.at("risk_step").get<int64_t>() != last_step)
            return false;
        return true;
      },
      20s);
  ASSERT_FALSE(final_view.is_null()) << "no beliefs view of step " << last_step << "; see " << mon_log;
  for (const auto& b : final_view.at("beliefs")) {
    const int32_t tp = b.at("tp_id");
    const auto& o = last_op.at(tp);
    const auto& r = last_risk.at(tp);
    EXPECT_EQ(b.at("mu").get<double>(), o.uncertainty) << "tp " << tp;
    EXPECT_EQ(b.at("conflict").get<double>(), o.conflict) << "tp " << tp;
    EXPECT_EQ(b.at("bel").get<std::vector<double>>(), o.belief) << "tp " << tp;
    EXPECT_EQ(b.at("pl").get<std::vector<double>>(), o.plausibility) << "tp " << tp;
    EXPECT_EQ(b.at("method"), r.method) << "tp " << tp;
    ASSERT_EQ(b.at("beta").size(), r.candidates.size()) << "tp " << tp;
    for (const auto& c : r.candidates) {
      EXPECT_EQ(b.at("beta")[c.candidate_index].get<double>(), c.beta) << "tp " << tp;
      EXPECT_EQ(b.at("scale")[c.candidate_index].get<double>(), c.ellipse_scale) << "tp " << tp;
      EXPECT_EQ(b.at("active")[c.candidate_index].get<bool>(), c.active) << "tp " << tp;
    }
  }
  EXPECT_EQ(mon.terminate(), 0);
}

// A service killed with SIGKILL (no goodbye) leaves the graph within its DDS lease (Fast DDS
// 20 s, Cyclone DDS 10 s by default), plus the monitor's 1 s period and 5 s of slack for a loaded host.
TEST_P(MonitorGraph, KilledServiceLeavesTheGraphWithinItsLease) {
  const std::string backend = GetParam();
  const int domain = backend == "fastdds" ? 95 : 96;
  const auto dir = temp_dir("monitor-kill-" + backend);
  write_file(dir + "/belief.yaml", service_block(domain, backend) + "belief:\n  method: from_run\n");
  Process belief({bin("bftsmpc-belief"), "--config", dir + "/belief.yaml"}, dir + "/belief.log");
  const std::string mon_log = dir + "/monitor.log";
  Process mon({BFTSMPC_MONITOR_EXE, "--domain", std::to_string(domain), "--transport", backend, "--json", "--period",
               "1"},
              mon_log);
  auto has_belief = [](const json& r) { return find_participant(r, "belief") != nullptr; };
  ASSERT_FALSE(wait_for_report(mon_log, has_belief, 30s).is_null()) << "belief never appeared; see " << mon_log;
  const size_t reports_before = read_reports(mon_log).size();
  ::kill(belief.pid(), SIGKILL);
  ASSERT_TRUE(belief.wait_exit(5s));
  const auto killed = std::chrono::steady_clock::now();
  const double lease_s = backend == "fastdds" ? 20.0 : 10.0;
  const json gone = wait_for_report(
      mon_log, [&](const json& r) { return !has_belief(r); },
      std::chrono::milliseconds(static_cast<int>((lease_s + 6.0) * 1000)), reports_before);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  ASSERT_FALSE(gone.is_null()) << "belief still in the graph " << took << " s after SIGKILL; see " << mon_log;
  EXPECT_LE(took, lease_s + 6.0);
  EXPECT_EQ(mon.terminate(), 0);
}

// --echo -n N --field: exactly N values of that field, then the monitor exits by itself;
// --once: one report, then exit.
TEST(MonitorEcho, CountFieldAndOnceEndTheMonitor) {
  const int domain = 97;
  const auto dir = temp_dir("monitor-echo");
  auto part = transport::make_participant("cyclonedds", domain, {.name = "test_echo"});
  ASSERT_TRUE(part.ok()) << part.error().message;
  auto pub = (*part)->create_publisher(topics::ego_state);
  ASSERT_TRUE(pub.ok());
  const std::string log = dir + "/echo.log";
  Process mon({BFTSMPC_MONITOR_EXE, "--domain", std::to_string(domain), "--echo", "ego_state", "-n", "3", "--field",
               "x_m"},
              log);
  ASSERT_TRUE((*pub)->wait_for_matched(1, 30000ms)) << "the monitor's reader never matched";
  for (int k = 0; k < 5 && mon.running(); ++k) {
    msg::EgoState e;
    e.step = k;
    e.x_m = 10.5 + k;
    ASSERT_TRUE((*pub)->write(e).ok());
    transport::wait_until([&] { return !mon.running(); }, std::chrono::steady_clock::now() + 200ms);
  }
  ASSERT_TRUE(mon.wait_exit(20s)) << "the monitor did not stop after -n 3";
  EXPECT_EQ(mon.exit_code(), 0);
  std::vector<std::string> values;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() != '[') values.push_back(line);
  EXPECT_EQ(values, (std::vector<std::string>{"10.5", "11.5", "12.5"}));

  Process once({BFTSMPC_MONITOR_EXE, "--domain", std::to_string(domain), "--once", "--json", "--period", "0.5"},
               dir + "/once.log");
  ASSERT_TRUE(once.wait_exit(20s)) << "--once did not exit";
  EXPECT_EQ(once.exit_code(), 0);
  const auto reports = read_reports(dir + "/once.log");
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0]["monitor"]["final"], true);
}

// --list-domains names the domain of a live service; without --domain the monitor takes the
// one live domain (here: only if no other test has services up at the same moment).
TEST(MonitorDomains, ListDomainsShowsALiveService) {
  const int domain = 98;
  const auto dir = temp_dir("monitor-domains");
  write_file(dir + "/belief.yaml", service_block(domain, "fastdds") + "belief:\n  method: from_run\n");
  Process belief({bin("bftsmpc-belief"), "--config", dir + "/belief.yaml"}, dir + "/belief.log");
  auto part = transport::make_participant("fastdds", domain, {.name = "test_domains"});
  ASSERT_TRUE(part.ok());
  HeartbeatWatch hb(**part);
  ASSERT_TRUE(hb.wait("belief", [](const msg::Heartbeat&) { return true; }, 30s)) << "belief never started";
  Process list({BFTSMPC_MONITOR_EXE, "--list-domains"}, dir + "/list.log");
  ASSERT_TRUE(list.wait_exit(60s));
  EXPECT_EQ(list.exit_code(), 0);
  std::ifstream in(dir + "/list.log");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("domain 98: "), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("belief pid " + std::to_string(belief.pid())), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find(" of 102 domains carry live bftsmpc services"), std::string::npos) << ss.str();
}

INSTANTIATE_TEST_SUITE_P(Backends, MonitorGraph, ::testing::Values("fastdds", "cyclonedds"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace bftsmpc::test
