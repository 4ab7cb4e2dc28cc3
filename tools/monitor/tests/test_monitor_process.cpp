// Tests of the real bftsmpc-monitor process: the test publishes through the transport API (the
// canonical topic specs, as the services do) and reads the monitor's stdout. Domains 1..9, one per
// DDS test. Every wait has a deadline.

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/monitor/msg_json.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"
#include "child_process.hpp"

namespace {

using namespace bftsmpc;
using bftsmpc::monitor::testing::ChildProcess;
using namespace std::chrono_literals;
using nlohmann::json;

constexpr auto kMatchTimeout = 20s;
constexpr auto kReportTimeout = 30s;
constexpr auto kExitTimeout = 20s;

std::vector<std::string> monitor_args(std::vector<std::string> extra) {
  std::vector<std::string> a{BFTSMPC_MONITOR_EXE, "--log-level", "warn"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

int64_t wall_now_ns() { return SystemClock().now_ns(); }

std::optional<json> parse(const std::string& line) {
  auto j = json::parse(line, nullptr, false);
  if (j.is_discarded()) return std::nullopt;
  return j;
}

const json* find_topic(const json& report, const std::string& name) {
  for (const auto& t : report.at("topics"))
    if (t.at("topic") == name) return &t;
  return nullptr;
}

const json* find_service(const json& report, const std::string& name) {
  for (const auto& s : report.at("services"))
    if (s.at("service_name") == name) return &s;
  return nullptr;
}

std::unique_ptr<transport::Participant> participant(transport::Backend backend, int domain) {
  auto p = transport::make_participant(backend, domain, {.name = "test_monitor"});
  if (!p) ADD_FAILURE() << p.error().message;
  return p ? std::move(*p) : nullptr;
}

template <typename T>
std::unique_ptr<transport::Publisher<T>> publisher(transport::Participant& part,
                                                   const transport::Topic<T>& topic) {
  auto pub = part.create_publisher(topic);
  if (!pub) {
    ADD_FAILURE() << pub.error().message;
    return nullptr;
  }
  EXPECT_TRUE((*pub)->wait_for_matched(1, kMatchTimeout)) << "monitor reader never matched on " << topic.name;
  return std::move(*pub);
}

msg::Heartbeat heartbeat(const std::string& name, const std::string& state,
                         const std::string& transport_name) {
  msg::Heartbeat hb;
  hb.source_timestamp_ns = wall_now_ns();
  hb.step = 4;
  hb.service_name = name;
  hb.state = state;
  hb.transport = transport_name;
  hb.pid = 4242;
  hb.uptime_s = 12.5;
  hb.counters = {{"samples_in", 42}, {"errors", 1}};
  hb.last_error = "solver failed: restoration phase";
  hb.last_error_step = 3;
  return hb;
}

/// The monitor on `monitor_backend`, the test publishing on `publisher_backend`: the JSON report
/// shows each topic's sample count, last step, instances and writer, and the heartbeat's service.
void check_cross_backend(transport::Backend monitor_backend, transport::Backend publisher_backend,
                         int domain) {
  ChildProcess mon(
      monitor_args({"--transport", std::string(transport::to_string(monitor_backend)), "--domain",
                    std::to_string(domain), "--json", "--period", "0.2", "--duration", "60"}));
  auto part = participant(publisher_backend, domain);
  ASSERT_TRUE(part);
  auto step_pub = publisher(*part, topics::scenario_step);
  auto ego_pub = publisher(*part, topics::ego_state);
  auto evidence_pub = publisher(*part, topics::evidence);
  auto hb_pub = publisher(*part, topics::heartbeat);
  ASSERT_TRUE(step_pub && ego_pub && evidence_pub && hb_pub);

  constexpr int kSteps = 5;
  for (int k = 0; k < kSteps; ++k) {
    msg::ScenarioStep s;
    s.source_timestamp_ns = wall_now_ns();
    s.step = k;
    s.scenario = "overtaking";
    ASSERT_TRUE(step_pub->write(s).ok());
    msg::EgoState e;
    e.source_timestamp_ns = wall_now_ns();
    e.step = k;
    e.x_m = 10.0 * k;
    ASSERT_TRUE(ego_pub->write(e).ok());
  }
  for (auto [tp, src] : std::vector<std::pair<int, int>>{{1, 0}, {1, 1}, {2, 0}}) {
    msg::Evidence ev;
    ev.source_timestamp_ns = wall_now_ns();
    ev.step = 7;
    ev.tp_id = tp;
    ev.source_id = src;
    ev.frame_size = 2;
    ev.focal_sets = {{1u, 0.7}, {3u, 0.3}};
    ASSERT_TRUE(evidence_pub->write(ev).ok());
  }
  const std::string publisher_name(transport::to_string(publisher_backend));
  ASSERT_TRUE(hb_pub->write(heartbeat("test_planner", "running", publisher_name)).ok());

  bool saw_latency = false;
  auto line = mon.read_until(
      [&](const std::string& l) {
        auto j = parse(l);
        if (!j) return false;
        const json* ego = find_topic(*j, "bftsmpc/ego_state");
        if (ego && !ego->at("latency_s").is_null()) {
          const double med = ego->at("latency_s").at("median");
          saw_latency = saw_latency || (med >= 0.0 && med < 5.0);
        }
        const json* step = find_topic(*j, "bftsmpc/scenario_step");
        const json* ev = find_topic(*j, "bftsmpc/evidence");
        return step && ego && ev && step->at("samples") == kSteps && ego->at("samples") == kSteps &&
               ev->at("samples") == 3 && find_service(*j, "test_planner");
      },
      kReportTimeout);
  ASSERT_TRUE(line) << "no report with all samples; last lines:\n"
                    << (mon.stdout_lines().empty() ? "" : mon.stdout_lines().back()) << "\nstderr:\n"
                    << mon.stderr_text();
  const json j = *parse(*line);
  EXPECT_EQ(j["monitor"]["transport"], std::string(transport::to_string(monitor_backend)));
  EXPECT_EQ(j["monitor"]["domain_id"], domain);
  EXPECT_EQ(j["topics"].size(), 12u);

  const json& step = *find_topic(j, "bftsmpc/scenario_step");
  EXPECT_EQ(step["type"], "bftsmpc::wire::ScenarioStep");
  EXPECT_EQ(step["profile"], "reliable");
  EXPECT_EQ(step["last_step"], kSteps - 1);
  EXPECT_EQ(step["matched_writers"], 1);
  EXPECT_EQ(step["lost"], 0);
  EXPECT_EQ(step["instances"], 1);
  EXPECT_EQ(step["step_gaps"], 0);
  EXPECT_EQ(step["first_step"], 0);

  const json& ego = *find_topic(j, "bftsmpc/ego_state");
  EXPECT_EQ(ego["last_step"], kSteps - 1);
  EXPECT_EQ(ego["matched_writers"], 1);
  EXPECT_TRUE(saw_latency) << "no ego_state latency in 0..5 s reported";

  const json& ev = *find_topic(j, "bftsmpc/evidence");
  EXPECT_EQ(ev["last_step"], 7);
  EXPECT_EQ(ev["instances"], 3);  // three (tp_id, source_id) keys

  const json& hb_topic = *find_topic(j, "bftsmpc/heartbeat");
  EXPECT_EQ(hb_topic["samples"], 1);
  EXPECT_EQ(hb_topic["matched_writers"], 1);

  // Topics nobody published on: no samples, no writer.
  const json& opinion = *find_topic(j, "bftsmpc/opinion");
  EXPECT_EQ(opinion["samples"], 0);
  EXPECT_EQ(opinion["matched_writers"], 0);
  EXPECT_TRUE(opinion["last_step"].is_null());

  const json& svc = *find_service(j, "test_planner");
  EXPECT_EQ(svc["state"], "running");
  EXPECT_EQ(svc["transport"], publisher_name);
  EXPECT_EQ(svc["pid"], 4242);
  EXPECT_EQ(svc["step"], 4);
  EXPECT_EQ(svc["counters"]["samples_in"], 42);
  EXPECT_EQ(svc["counters"]["errors"], 1);
  EXPECT_EQ(svc["last_error"], "solver failed: restoration phase");
  EXPECT_EQ(svc["last_error_step"], 3);
  EXPECT_EQ(svc["stale"], false);
  EXPECT_GE(svc["age_s"].get<double>(), 0.0);

  // SIGTERM: clean exit with a final report.
  mon.signal(SIGTERM);
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code) << "monitor did not exit after SIGTERM";
  EXPECT_EQ(*code, 0) << mon.stderr_text();
  ASSERT_FALSE(mon.stdout_lines().empty());
  auto last = parse(mon.stdout_lines().back());
  ASSERT_TRUE(last);
  EXPECT_EQ((*last)["monitor"]["final"], true);
}

TEST(MonitorProcess, CycloneMonitorSeesFastddsPublisher) {
  check_cross_backend(transport::Backend::cyclonedds, transport::Backend::fastdds, 1);
}

TEST(MonitorProcess, FastddsMonitorSeesCyclonePublisher) {
  check_cross_backend(transport::Backend::fastdds, transport::Backend::cyclonedds, 2);
}

TEST(MonitorProcess, EchoPrintsEverySampleWithAllFields) {
  ChildProcess mon(monitor_args({"--transport", "cyclonedds", "--domain", "3", "--echo", "ego_state"}));
  auto part = participant(transport::Backend::fastdds, 3);
  ASSERT_TRUE(part);
  auto pub = publisher(*part, topics::ego_state);
  ASSERT_TRUE(pub);
  std::vector<msg::EgoState> sent;
  for (int k = 0; k < 3; ++k) {
    msg::EgoState e;
    e.source_timestamp_ns = wall_now_ns();
    e.step = 100 + k;
    e.time_s = 0.2 * k;
    e.x_m = 12.345678901234567 + k;
    e.vx_mps = 8.5;
    e.y_m = -1.75;
    e.vy_mps = 0.1;
    e.ax_mps2 = -0.3;
    e.ay_mps2 = 1e-9;
    e.length_m = 4.5;
    e.width_m = 1.8;
    ASSERT_TRUE(pub->write(e).ok());
    sent.push_back(e);
  }
  std::vector<msg::EgoState> echoed;
  auto done = mon.read_until(
      [&](const std::string& l) {
        auto j = parse(l);
        if (!j) return false;
        EXPECT_EQ((*j)["topic"], "bftsmpc/ego_state");
        EXPECT_EQ((*j)["type"], "bftsmpc::wire::EgoState");
        EXPECT_TRUE((*j)["latency_s"].is_number());
        EXPECT_EQ((*j)["history"], false);
        echoed.push_back((*j)["data"].get<msg::EgoState>());  // every field present, or this throws
        return echoed.size() == sent.size();
      },
      kReportTimeout);
  ASSERT_TRUE(done) << "echoed " << echoed.size() << " of " << sent.size() << "\nstderr:\n"
                    << mon.stderr_text();
  EXPECT_EQ(echoed, sent);  // field-for-field, doubles bit-exact through JSON
  ASSERT_NE(done->find("\"x_m\":14.345678901234567"), std::string::npos) << *done;
  mon.signal(SIGINT);
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0);
  // Echo mode prints samples only: every stdout line is an echo line.
  for (const auto& l : mon.stdout_lines()) {
    auto j = parse(l);
    ASSERT_TRUE(j) << l;
    EXPECT_TRUE(j->contains("data")) << l;
  }
}

TEST(MonitorProcess, UnknownEchoTopicIsAClearError) {
  ChildProcess mon(
      monitor_args({"--transport", "fastdds", "--domain", "4", "--echo", "bftsmpc/no_such_topic"}));
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code);
  EXPECT_NE(*code, 0);
  EXPECT_NE(mon.stderr_text().find("unknown topic 'bftsmpc/no_such_topic'"), std::string::npos)
      << mon.stderr_text();
  EXPECT_NE(mon.stderr_text().find("bftsmpc/heartbeat"), std::string::npos) << "lists the canonical topics";
  EXPECT_TRUE(mon.stdout_lines().empty());
}

TEST(MonitorProcess, UnknownTopicsEntryIsAClearError) {
  ChildProcess mon(monitor_args({"--domain", "4", "--topics", "ego_state,egostate"}));
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code);
  EXPECT_NE(*code, 0);
  EXPECT_NE(mon.stderr_text().find("unknown topic 'egostate'"), std::string::npos) << mon.stderr_text();
}

TEST(MonitorProcess, UnknownTransportIsAClearError) {
  ChildProcess mon(monitor_args({"--transport", "zenoh", "--domain", "4"}));
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code);
  EXPECT_NE(*code, 0);
  EXPECT_NE(mon.stderr_text().find("'zenoh'"), std::string::npos) << mon.stderr_text();
  EXPECT_NE(mon.stderr_text().find("fastdds, cyclonedds"), std::string::npos) << mon.stderr_text();
}

TEST(MonitorProcess, UnknownTransportFromEnvironmentNamesTheVariable) {
  ChildProcess mon(monitor_args({"--domain", "4"}), {"BFTSMPC_TRANSPORT=opendds"});
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code);
  EXPECT_NE(*code, 0);
  EXPECT_NE(mon.stderr_text().find("'opendds'"), std::string::npos) << mon.stderr_text();
  EXPECT_NE(mon.stderr_text().find("BFTSMPC_TRANSPORT"), std::string::npos) << mon.stderr_text();
}

TEST(MonitorProcess, BadDomainIsAClearError) {
  ChildProcess mon(monitor_args({"--transport", "cyclonedds", "--domain", "500"}));
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code);
  EXPECT_NE(*code, 0);
  EXPECT_NE(mon.stderr_text().find("--domain 500"), std::string::npos) << mon.stderr_text();
  EXPECT_NE(mon.stderr_text().find("0..101"), std::string::npos) << mon.stderr_text();
}

TEST(MonitorProcess, DurationEndsTheRunWithAFinalReport) {
  ChildProcess mon(monitor_args(
      {"--transport", "fastdds", "--domain", "5", "--json", "--period", "0.25", "--duration", "1"}));
  auto code = mon.wait_exit(kExitTimeout);
  ASSERT_TRUE(code) << "did not exit after --duration 1";
  EXPECT_EQ(*code, 0) << mon.stderr_text();
  const auto& lines = mon.stdout_lines();
  ASSERT_GE(lines.size(), 2u);  // periodic reports (timing-dependent number) + the final one
  for (size_t i = 0; i < lines.size(); ++i) {
    auto j = parse(lines[i]);
    ASSERT_TRUE(j) << lines[i];
    EXPECT_EQ((*j)["topics"].size(), 12u);
    EXPECT_TRUE((*j)["services"].empty());
    EXPECT_EQ((*j)["monitor"]["final"], i + 1 == lines.size());
  }
  EXPECT_GE((*parse(lines.back()))["monitor"]["elapsed_s"].get<double>(), 1.0);
}

TEST(MonitorProcess, TopicsFilterAndStaleServiceFlag) {
  ChildProcess mon(monitor_args({"--transport", "fastdds", "--domain", "6", "--json", "--period", "0.2",
                                 "--topics", "ego_state,bftsmpc/risk_assessment", "--stale-after", "1.5"}));
  auto part = participant(transport::Backend::cyclonedds, 6);
  ASSERT_TRUE(part);
  auto hb_pub = publisher(*part, topics::heartbeat);
  ASSERT_TRUE(hb_pub);
  ASSERT_TRUE(hb_pub->write(heartbeat("test_belief", "degraded", "cyclonedds")).ok());
  auto fresh = mon.read_until(
      [&](const std::string& l) {
        auto j = parse(l);
        return j && find_service(*j, "test_belief") &&
               !(*find_service(*j, "test_belief"))["stale"].get<bool>();
      },
      kReportTimeout);
  ASSERT_TRUE(fresh) << mon.stderr_text();
  const json j = *parse(*fresh);
  ASSERT_EQ(j["topics"].size(), 2u);  // heartbeat is subscribed for the services, not reported
  EXPECT_EQ(j["topics"][0]["topic"], "bftsmpc/ego_state");
  EXPECT_EQ(j["topics"][1]["topic"], "bftsmpc/risk_assessment");
  EXPECT_EQ((*find_service(j, "test_belief"))["state"], "degraded");
  // No more heartbeats: the service turns stale after 1.5 s.
  auto stale = mon.read_until(
      [&](const std::string& l) {
        auto j2 = parse(l);
        return j2 && find_service(*j2, "test_belief") &&
               (*find_service(*j2, "test_belief"))["stale"].get<bool>();
      },
      kReportTimeout);
  ASSERT_TRUE(stale) << mon.stderr_text();
  EXPECT_GT((*find_service(*parse(*stale), "test_belief"))["age_s"].get<double>(), 1.5);
}

TEST(MonitorProcess, TableShowsTopicsAndServices) {
  ChildProcess mon(monitor_args({"--transport", "cyclonedds", "--domain", "7", "--period", "0.2"}));
  auto part = participant(transport::Backend::cyclonedds, 7);
  ASSERT_TRUE(part);
  auto cmd_pub = publisher(*part, topics::control_command);
  auto hb_pub = publisher(*part, topics::heartbeat);
  ASSERT_TRUE(cmd_pub && hb_pub);
  msg::ControlCommand cmd;
  cmd.source_timestamp_ns = wall_now_ns();
  cmd.step = 17;
  cmd.solver_status = "optimal";
  ASSERT_TRUE(cmd_pub->write(cmd).ok());
  ASSERT_TRUE(hb_pub->write(heartbeat("test_scenario", "running", "cyclonedds")).ok());
  auto row =
      mon.read_until([](const std::string& l) { return l.rfind("test_scenario", 0) == 0; }, kReportTimeout);
  ASSERT_TRUE(row) << mon.stderr_text();
  EXPECT_NE(row->find("running"), std::string::npos) << *row;
  EXPECT_NE(row->find("samples_in=42 errors=1"), std::string::npos) << *row;
  EXPECT_NE(row->find("[step 3] solver failed"), std::string::npos) << *row;
  // The control_command row of the same or an earlier report: 1 sample, last step 17, 1 writer.
  bool found = false;
  for (const auto& l : mon.stdout_lines()) {
    if (l.rfind("bftsmpc/control_command ", 0) != 0) continue;
    if (l.find(" 17 ") != std::string::npos) found = true;
  }
  EXPECT_TRUE(found) << "no control_command row with last_step 17";
  ASSERT_GE(mon.stdout_lines().size(), 2u);
  EXPECT_NE(mon.stdout_lines()[1].find("last_step"), std::string::npos) << "header line";
}

TEST(MonitorProcess, BestEffortQosSeesSamplesOnceTheReaderHasMatched) {
  // --qos monitor: best-effort volatile readers match the reliable transient-local writers; they
  // only lose what is sent before the reader has discovered the writer, so publish after the
  // monitor itself reports the writer as matched.
  ChildProcess mon(monitor_args(
      {"--transport", "fastdds", "--domain", "9", "--json", "--period", "0.2", "--qos", "monitor"}));
  auto part = participant(transport::Backend::cyclonedds, 9);
  ASSERT_TRUE(part);
  auto risk_pub = publisher(*part, topics::risk_assessment);
  ASSERT_TRUE(risk_pub);
  auto matched = mon.read_until(
      [&](const std::string& l) {
        auto j = parse(l);
        return j && find_topic(*j, "bftsmpc/risk_assessment")->at("matched_writers") == 1;
      },
      kReportTimeout);
  ASSERT_TRUE(matched) << mon.stderr_text();
  EXPECT_EQ((*parse(*matched))["monitor"]["qos"], "monitor");
  for (int tp = 1; tp <= 4; ++tp) {
    msg::RiskAssessment r;
    r.source_timestamp_ns = wall_now_ns();
    r.step = 30;
    r.tp_id = tp;
    r.method = "inverse_plausibility";
    r.candidates = {{0, 0.05, 1.0, true}, {1, 0.2, 1.0, false}};
    ASSERT_TRUE(risk_pub->write(r).ok());
  }
  auto line = mon.read_until(
      [&](const std::string& l) {
        auto j = parse(l);
        return j && find_topic(*j, "bftsmpc/risk_assessment")->at("samples") == 4;
      },
      kReportTimeout);
  ASSERT_TRUE(line) << mon.stderr_text();
  const json report = *parse(*line);
  const json& t = *find_topic(report, "bftsmpc/risk_assessment");
  EXPECT_EQ(t["instances"], 4);
  EXPECT_EQ(t["last_step"], 30);
  EXPECT_EQ(t["history_samples"], 0);
}

TEST(MonitorProcess, CanonicalQosReceivesLatchedHistory) {
  // A latched command and a heartbeat written BEFORE the monitor starts: with --qos canonical
  // (transient-local readers) the monitor gets both on joining and counts them as history.
  auto part = participant(transport::Backend::fastdds, 8);
  ASSERT_TRUE(part);
  auto rc_pub = part->create_publisher(topics::run_control);
  auto hb_pub = part->create_publisher(topics::heartbeat);
  ASSERT_TRUE(rc_pub && hb_pub);
  msg::RunControl rc;
  rc.source_timestamp_ns = wall_now_ns();
  rc.step = -1;
  rc.run_id = 9;
  rc.command = "stop";
  ASSERT_TRUE((*rc_pub)->write(rc).ok());
  ASSERT_TRUE((*hb_pub)->write(heartbeat("test_launcher", "running", "fastdds")).ok());

  ChildProcess mon(monitor_args({"--transport", "cyclonedds", "--domain", "8", "--json", "--period",
                                 "0.2"}));  // canonical: the default
  auto line = mon.read_until(
      [&](const std::string& l) {
        auto j = parse(l);
        if (!j) return false;
        const json* t = find_topic(*j, "bftsmpc/run_control");
        return t && t->at("samples") == 1 && find_service(*j, "test_launcher");
      },
      kReportTimeout);
  ASSERT_TRUE(line) << mon.stderr_text();
  const json j = *parse(*line);
  EXPECT_EQ(j["monitor"]["qos"], "canonical");
  const json& t = *find_topic(j, "bftsmpc/run_control");
  EXPECT_EQ(t["history_samples"], 1);
  EXPECT_EQ(t["last_step"], -1);
  EXPECT_TRUE(t["latency_s"].is_null()) << "history is kept out of the latency";
  EXPECT_EQ(t["rate_hz"], 0.0) << "history is kept out of the rate";
}

}  // namespace
