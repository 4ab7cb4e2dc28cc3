// DDS Security: only participants with an identity from the deployment's CA join, and each
// writes only what its grant allows (docs/security.md). Certificates are made at test time by
// scripts/make_security.sh (openssl) into a temp dir. Domain ids 20..23 and 64, one per DDS test.
//
// Every "receives nothing / injects nothing" check runs next to a positive control on the same
// domain: the secured pair exchanges samples (so discovery and the handshake had their chance),
// and the intruder's own counterpart receives the intruder's samples (so the intruder is alive
// and would have been heard by anyone accepting it).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/config.hpp"
#include "launcher_test_support.hpp"
#include "service_test_support.hpp"

namespace bftsmpc::test {
namespace {

using namespace std::chrono_literals;
using transport::Backend;
using transport::ParticipantOptions;

/// Runs scripts/make_security.sh DIR CA_NAME; fails the test with the script's output if it fails.
void make_security(const std::string& dir, const std::string& ca_name) {
  const std::string log = dir + ".log";
  Process p({"/bin/bash", BFTSMPC_MAKE_SECURITY, dir, ca_name}, log);
  ASSERT_TRUE(p.wait_exit(120s)) << "make_security.sh did not finish in 120 s";
  ASSERT_EQ(p.exit_code(), 0) << "make_security.sh failed:\n" << read_text(log);
}

std::unique_ptr<transport::Participant> participant(Backend b, int domain, const std::string& name,
                                                    std::optional<transport::SecurityFiles> security) {
  ParticipantOptions o;
  o.name = name;
  o.security = std::move(security);
  auto p = transport::make_participant(b, domain, o);
  if (!p) ADD_FAILURE() << name << ": " << p.error().message;
  return p ? std::move(p.value()) : nullptr;
}

msg::ControlCommand command(const std::string& from, double ax) {
  msg::ControlCommand c;
  c.source_timestamp_ns = service::wall_now_ns();
  c.run_id = 7;
  c.ax_mps2 = ax;
  c.solver_status = "optimal";
  c.reason = from;
  return c;
}

/// The `security:` block of a service config (under `service:`), from make_security.sh's files.
std::string security_block(const std::string& sec_dir, const std::string& service) {
  const auto f = transport::security_files_in(sec_dir, service);
  return "  security:\n    identity_ca: " + f.identity_ca + "\n    identity_certificate: " + f.identity_certificate +
         "\n    private_key: " + f.private_key + "\n    permissions_ca: " + f.permissions_ca +
         "\n    governance: " + f.governance + "\n    permissions: " + f.permissions + "\n";
}

/// The in-process isolation checks run on Fast DDS only: Cyclone DDS shares one domain instance
/// between the participants of a process, so participants of one process neither authenticate
/// each other nor keep their own identities there (an unsecured one cannot even be created next
/// to a secured one). Cyclone's secured run is checked across processes (SecuredRunCompletesCyclone).
constexpr Backend kIsolationBackends[] = {Backend::fastdds};

auto from(const std::string& who) {
  return [who](const msg::ControlCommand& c) { return c.reason == who; };
}

/// The secured planner and scenario player (the EV's only command path), and an intruder with
/// its own counterpart (`witness`, which accepts it). Both writers write in turn until the player
/// has 20 planner commands and the witness 20 intruder commands; then the intruder's samples must
/// not have reached the player and the planner's must not have reached the intruder or witness.
void expect_isolated(Backend b, int domain, const std::string& secure_dir,
                     const std::function<std::unique_ptr<transport::Participant>(const std::string&)>& intruder_of) {
  auto planner = participant(b, domain, "planner", transport::security_files_in(secure_dir, "planner"));
  auto player = participant(b, domain, "scenario", transport::security_files_in(secure_dir, "scenario"));
  auto intruder = intruder_of("intruder");
  auto witness = intruder_of("witness");
  ASSERT_TRUE(planner && player && intruder && witness);
  auto planner_pub = planner->create_publisher(topics::control_command);
  ASSERT_TRUE(planner_pub) << planner_pub.error().message;
  auto intruder_pub = intruder->create_publisher(topics::control_command);
  ASSERT_TRUE(intruder_pub) << intruder_pub.error().message;
  Collector<msg::ControlCommand> at_player(*player, topics::control_command);
  Collector<msg::ControlCommand> at_intruder(*intruder, topics::control_command);
  Collector<msg::ControlCommand> at_witness(*witness, topics::control_command);
  ASSERT_TRUE(at_player.ok() && at_intruder.ok() && at_witness.ok());

  // Both write one command per poll until both positive controls have 20 samples (or 60 s).
  const bool exchanged = transport::wait_until(
      [&] {
        (void)(*planner_pub)->write(command("planner", 0.5));
        (void)(*intruder_pub)->write(command("intruder", 9.0));
        return at_player.matching(from("planner")).size() >= 20 && at_witness.matching(from("intruder")).size() >= 20;
      },
      std::chrono::steady_clock::now() + 60s, nullptr, 20ms);
  ASSERT_TRUE(exchanged) << "positive controls: player got " << at_player.matching(from("planner")).size()
                         << " planner commands, witness got " << at_witness.matching(from("intruder")).size()
                         << " intruder commands in 60 s";
  EXPECT_TRUE(at_player.matching(from("intruder")).empty())
      << at_player.matching(from("intruder")).size() << " intruder commands reached the secured player";
  EXPECT_TRUE(at_intruder.matching(from("planner")).empty())
      << at_intruder.matching(from("planner")).size() << " planner commands reached the intruder";
  EXPECT_TRUE(at_witness.matching(from("planner")).empty())
      << at_witness.matching(from("planner")).size() << " planner commands reached the intruder's counterpart";
  EXPECT_EQ(at_player.subscriber().matched_count(), 1) << "the player's reader matched a writer besides the planner's";
  EXPECT_EQ((*planner_pub)->matched_count(), 1) << "the planner's writer matched a reader besides the player's";
}

void expect_secured_run_completes(const std::string& dir, const std::string& backend) {
  const std::string out = dir + "/out-" + backend;
  // A generous step timeout: on a loaded host (load 17-20) one secured run of ~10 waited more than
  // the default 10 s for the planner's first inputs (authentication and key exchange of each pair
  // of services take longer than plain discovery).
  auto r = run_launcher({"run", "highway", "--secure", dir + "/sec", "--transport", backend, "--domain", "20", "--out",
                         out, "--no-plots", "--step-timeout", "60"},
                        dir + "/launcher-" + backend + ".log", 170s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("with DDS Security"), std::string::npos) << r.output;
  auto summary = nlohmann::json::parse(read_text(out + "/summary.json"));
  EXPECT_EQ(summary["status"], "completed");
  EXPECT_EQ(summary["dds_security"], true);
  EXPECT_EQ(summary["steps"], 75);
  // Each service ran with its own identity from the config the launcher wrote.
  for (const std::string svc : {"scenario", "fusion", "belief", "planner"})
    EXPECT_NE(read_text(out + "/config/" + svc + ".yaml").find("identity_certificate: " + dir + "/sec/" + svc + "_cert.pem"),
              std::string::npos)
        << svc;
}

TEST(Security, SecuredRunCompletesCyclone) {
  const std::string dir = temp_dir("security-run-cyclone");
  make_security(dir + "/sec", "bftsmpc CA");
  expect_secured_run_completes(dir, "cyclonedds");
}

// Until 2026-12-17 a known defect (2 of about 8 CI runs: a stage never got the run spec): a lost
// final handshake message left a pair of participants unauthenticated for good. The player now
// rejoins (SilentStageAtStartupMakesThePlayerRejoinAndTheRunCompletes; docs/security.md).
TEST(Security, SecuredRunCompletesFastdds) {
  const std::string dir = temp_dir("security-run-fastdds");
  make_security(dir + "/sec", "bftsmpc CA");
  expect_secured_run_completes(dir, "fastdds");
}

/// A secured start-up with a silent stage rejoins (docs/security.md, "Pairs that never match"):
/// the player, with fusion and the planner but no belief, re-creates its participant after
/// secure_rejoin_after_s (3 s here); belief, started only then, gets the run spec from the new
/// participant, the run completes, and fusion and the planner keep the run they already serve
/// (each starts it once). A lost handshake message itself is random (scripts/secure_loss_runs.sh
/// drops packets to show the rejoin heal one); this checks the rejoin and what survives it.
TEST(Security, SilentStageAtStartupMakesThePlayerRejoinAndTheRunCompletes) {
  constexpr int kDomain = 64;
  const std::string dir = temp_dir("security-rejoin");
  make_security(dir + "/sec", "bftsmpc CA");
  const std::string sec = dir + "/sec";
  auto stage_config = [&](const std::string& svc, const std::string& body) {
    const std::string path = dir + "/" + svc + ".yaml";
    write_file(path, service_block(kDomain, "fastdds") + security_block(sec, svc) + body);
    return path;
  };
  std::vector<std::unique_ptr<Process>> stages;
  stages.push_back(std::make_unique<Process>(
      std::vector<std::string>{bin("bftsmpc-fusion"), "--config",
                               stage_config("fusion", "fusion:\n  max_pending_steps: 16\n"), "--run-id", "71"},
      dir + "/fusion.log"));
  stages.push_back(std::make_unique<Process>(
      std::vector<std::string>{bin("bftsmpc-planner"), "--config",
                               stage_config("planner", "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  "
                                                       "max_pending_steps: 16\n  solver: {}\n"),
                               "--run-id", "71"},
      dir + "/planner.log"));
  const std::string player_cfg = stage_config(
      "scenario", "scenario:\n  scenario: " + std::string(BFTSMPC_SCENARIOS_DIR) +
                      "/highway.yaml\n  method: inverse_plausibility\n  seed: -1\n  mode: lockstep\n  "
                      "step_timeout_s: 60\n  startup_timeout_s: 90\n  secure_rejoin_after_s: 3\n  record: false\n  "
                      "plots: false\n");
  Process player({bin("bftsmpc-scenario"), "--config", player_cfg, "--out", dir + "/out", "--run-id", "71"},
                 dir + "/player.log");
  ASSERT_TRUE(transport::wait_until([&] { return read_text(dir + "/player.log").find("(rejoin 1)") != std::string::npos; },
                                    std::chrono::steady_clock::now() + 60s, nullptr, 50ms))
      << "no rejoin without belief:\n" << read_text(dir + "/player.log");
  EXPECT_NE(read_text(dir + "/player.log").find("missing: belief"), std::string::npos) << read_text(dir + "/player.log");
  stages.push_back(std::make_unique<Process>(
      std::vector<std::string>{bin("bftsmpc-belief"), "--config",
                               stage_config("belief", "belief:\n  method: from_run\n"), "--run-id", "71"},
      dir + "/belief.log"));
  ASSERT_TRUE(player.wait_exit(170s)) << read_text(dir + "/player.log");
  EXPECT_EQ(player.exit_code(), service::kExitOk) << read_text(dir + "/player.log");
  const auto summary = nlohmann::json::parse(read_text(dir + "/out/summary.json"));
  EXPECT_EQ(summary["status"], "completed") << summary.dump(2);
  EXPECT_EQ(summary["steps"], 75);
  EXPECT_GE(summary["secure_rejoins"].get<int>(), 1) << summary.dump(2);
  for (const std::string svc : {"fusion", "planner"}) {
    const std::string log = read_text(dir + "/" + svc + ".log");
    std::size_t starts = 0;
    for (auto at = log.find("run 71: scenario 'highway'"); at != std::string::npos;
         at = log.find("run 71: scenario 'highway'", at + 1))
      ++starts;
    EXPECT_EQ(starts, 1u) << svc << " started run 71 " << starts << " times:\n" << log;
  }
  for (auto& p : stages) EXPECT_EQ(p->terminate(), 0);
}

TEST(Security, UnauthenticatedParticipantReceivesNothingAndInjectsNothing) {
  const std::string dir = temp_dir("security-unauth");
  make_security(dir + "/sec", "bftsmpc CA");
  for (Backend b : kIsolationBackends) {
    SCOPED_TRACE(std::string(transport::to_string(b)));
    expect_isolated(b, 21, dir + "/sec", [b](const std::string& name) { return participant(b, 21, name, std::nullopt); });
  }
}

TEST(Security, ForeignCaParticipantReceivesNothingAndInjectsNothing) {
  const std::string dir = temp_dir("security-foreign");
  make_security(dir + "/sec", "bftsmpc CA");
  make_security(dir + "/foreign", "foreign CA");
  // The foreign set is complete and self-consistent: its planner identity may write
  // control_command under its own (foreign-signed) permissions.
  for (Backend b : kIsolationBackends) {
    SCOPED_TRACE(std::string(transport::to_string(b)));
    expect_isolated(b, 22, dir + "/sec", [&](const std::string& name) {
      return participant(b, 22, name,
                         transport::security_files_in(dir + "/foreign", name == "intruder" ? "planner" : "scenario"));
    });
  }
}

void expect_unpermitted_writer_refused(Backend b, const std::string& sec) {
  auto planner = participant(b, 23, "planner", transport::security_files_in(sec, "planner"));
  auto player = participant(b, 23, "scenario", transport::security_files_in(sec, "scenario"));
  auto monitor = participant(b, 23, "monitor", transport::security_files_in(sec, "monitor"));
  auto fusion = participant(b, 23, "fusion", transport::security_files_in(sec, "fusion"));
  ASSERT_TRUE(planner && player && monitor && fusion);

  // Neither the read-only monitor nor fusion may write control_command: refused at creation,
  // with the topic named.
  for (auto* p : {monitor.get(), fusion.get()}) {
    auto pub = p->create_publisher(topics::control_command);
    ASSERT_FALSE(pub) << "an identity without the grant created a control_command writer";
    EXPECT_NE(pub.error().message.find("bftsmpc/control_command"), std::string::npos) << pub.error().message;
    EXPECT_NE(pub.error().message.find("not permitted"), std::string::npos) << pub.error().message;
  }
  // Each grant is per topic: fusion may write opinion, the monitor may not.
  EXPECT_TRUE(fusion->create_publisher(topics::opinion));
  EXPECT_FALSE(monitor->create_publisher(topics::opinion));

  // The identities are valid: the monitor reads the planner's commands; the player gets exactly
  // the planner's, nothing else.
  auto planner_pub = planner->create_publisher(topics::control_command);
  ASSERT_TRUE(planner_pub) << planner_pub.error().message;
  Collector<msg::ControlCommand> at_player(*player, topics::control_command);
  Collector<msg::ControlCommand> at_monitor(*monitor, topics::control_command);
  ASSERT_TRUE(at_player.ok() && at_monitor.ok());
  const bool exchanged = transport::wait_until(
      [&] {
        (void)(*planner_pub)->write(command("planner", 0.5));
        return at_player.size() >= 10 && at_monitor.size() >= 10;
      },
      std::chrono::steady_clock::now() + 60s, nullptr, 20ms);
  ASSERT_TRUE(exchanged) << "player got " << at_player.size() << ", monitor " << at_monitor.size()
                         << " planner commands in 60 s";
  EXPECT_EQ(at_player.matching(from("planner")).size(), at_player.size());
  EXPECT_EQ(at_player.subscriber().matched_count(), 1);
}

TEST(Security, IdentityWithoutWritePermissionCannotMoveTheEv) {
  const std::string dir = temp_dir("security-unpermitted");
  make_security(dir + "/sec", "bftsmpc CA");
  for (Backend b : kIsolationBackends) {
    SCOPED_TRACE(std::string(transport::to_string(b)));
    expect_unpermitted_writer_refused(b, dir + "/sec");
  }
}

TEST(Security, ConfigRefusesAMissingSecurityFileNamingIt) {
  const std::string dir = temp_dir("security-config");
  make_security(dir + "/sec", "bftsmpc CA");
  const auto f = transport::security_files_in(dir + "/sec", "planner");
  const std::string path = dir + "/planner.yaml";
  write_file(path, service_block(20, "fastdds") + "  security:\n    identity_ca: " + f.identity_ca +
                       "\n    identity_certificate: " + f.identity_certificate + "\n    private_key: " + dir +
                       "/sec/nobody_key.pem\n    permissions_ca: " + f.permissions_ca + "\n    governance: " +
                       f.governance + "\n    permissions: " + f.permissions + "\n    passphrase: x\n");
  auto doc = service::load_yaml_file(path);
  ASSERT_TRUE(doc) << doc.error().message;
  service::ConfigReader r(path, doc.value());
  (void)service::read_common_config(r);
  auto st = r.finish();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("service.security.private_key: file '" + dir + "/sec/nobody_key.pem' does not exist"),
            std::string::npos)
      << st.error().message;
  EXPECT_NE(st.error().message.find("passphrase"), std::string::npos) << st.error().message;

  // The same block with every file present is accepted and carried to the participant options.
  write_file(path, service_block(20, "fastdds") + security_block(dir + "/sec", "planner"));
  auto ok_doc = service::load_yaml_file(path);
  ASSERT_TRUE(ok_doc);
  service::ConfigReader ok_reader(path, ok_doc.value());
  auto c = service::read_common_config(ok_reader);
  ASSERT_TRUE(ok_reader.finish());
  ASSERT_TRUE(c.security.has_value());
  EXPECT_EQ(*c.security, f);
}

TEST(Security, LauncherRefusesAnIncompleteSecureDirNamingTheFile) {
  const std::string dir = temp_dir("security-launcher-bad");
  make_security(dir + "/sec", "bftsmpc CA");
  std::filesystem::remove(dir + "/sec/belief_key.pem");
  const std::string out = dir + "/out";
  auto r = run_launcher({"run", "highway", "--secure", dir + "/sec", "--domain-range", "20..20", "--out", out},
                        dir + "/launcher.log", 60s);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("belief: security: private_key '" + dir + "/sec/belief_key.pem' does not exist"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(started_services(r, out)) << r.output;
  auto none = run_launcher({"run", "highway", "--secure", dir + "/nowhere", "--domain-range", "20..20", "--out", out},
                           dir + "/launcher2.log", 60s);
  EXPECT_EQ(none.exit_code, 2) << none.output;
  EXPECT_NE(none.output.find("--secure '" + dir + "/nowhere': not a directory"), std::string::npos) << none.output;
  make_security(dir + "/sec", "bftsmpc CA");
  auto mixed = run_launcher({"run", "highway", "--secure", dir + "/sec", "--transport-of", "planner=cyclonedds",
                             "--domain-range", "20..20", "--out", out},
                            dir + "/launcher3.log", 60s);
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("--secure with --transport-of: a secured run needs one backend"), std::string::npos)
      << mixed.output;
  EXPECT_FALSE(started_services(mixed, out)) << mixed.output;
}

TEST(Security, ComposeSecureConfigsAreThePlainOnesPlusSecurity) {
  const std::string deploy = BFTSMPC_DEPLOY_DIR;
  for (const std::string svc : {"scenario", "fusion", "belief", "planner"}) {
    YAML::Node plain = YAML::LoadFile(deploy + "/config/" + svc + ".yaml");
    YAML::Node secure = YAML::LoadFile(deploy + "/config/secure/" + svc + ".yaml");
    ASSERT_TRUE(secure["service"]["security"].IsMap()) << svc;
    const auto want = transport::security_files_in("/opt/bftsmpc/security", svc);
    EXPECT_EQ(secure["service"]["security"]["identity_certificate"].as<std::string>(), want.identity_certificate) << svc;
    EXPECT_EQ(secure["service"]["security"]["private_key"].as<std::string>(), want.private_key) << svc;
    EXPECT_EQ(secure["service"]["security"]["identity_ca"].as<std::string>(), want.identity_ca) << svc;
    EXPECT_EQ(secure["service"]["security"]["permissions_ca"].as<std::string>(), want.permissions_ca) << svc;
    EXPECT_EQ(secure["service"]["security"]["governance"].as<std::string>(), want.governance) << svc;
    EXPECT_EQ(secure["service"]["security"]["permissions"].as<std::string>(), want.permissions) << svc;
    secure["service"].remove("security");
    EXPECT_EQ(YAML::Dump(secure), YAML::Dump(plain)) << svc << ": config/secure/" << svc
                                                     << ".yaml differs from config/" << svc << ".yaml beyond security";
  }
}

}  // namespace
}  // namespace bftsmpc::test
