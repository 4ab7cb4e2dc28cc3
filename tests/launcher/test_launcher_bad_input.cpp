// docs/services.md "Bad input": every bad flag or file is refused with a message naming it and
// exit code 2, before any service process starts (no DIR/logs/, no DIR/config/, no "starting the
// services"). One test per row of the table. No DDS here: the launcher must refuse before it
// looks at a domain (the cases give --domain-range 48..49 so that a broken validation could
// only reach the launcher tests' own domains).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "launcher_test_support.hpp"

using namespace bftsmpc;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

class BadInput : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = test::temp_dir(std::string("launcher-") + info->name());
    out_ = dir_ + "/out";
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    if (!HasFailure()) fs::remove_all(dir_, ec);
  }
  /// `bftsmpc run ARGS... --out OUT --domain-range 48..49` (unless `plain`).
  test::LauncherResult run(std::vector<std::string> args, bool plain = false) {
    if (!plain) args.insert(args.end(), {"--out", out_, "--domain-range", "48..49"});
    return test::run_launcher(args, dir_ + "/launcher.log");
  }
  /// The refusal every row of the table asserts.
  void expect_refused(const test::LauncherResult& r, const std::string& message, int code = 2) {
    EXPECT_EQ(r.exit_code, code) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << "expected \"" << message << "\" in:\n" << r.output;
    EXPECT_FALSE(test::started_services(r, out_)) << r.output;
    EXPECT_EQ(r.output.find("bftsmpc: DDS domain "), std::string::npos) << "looked at DDS before validating: " << r.output;
  }
  std::string dir_, out_;
};

TEST_F(BadInput, UnknownScenario) {
  expect_refused(run({"run", "no_such_scenario"}),
                 "bftsmpc: scenario 'no_such_scenario' is neither a file nor a built-in scenario");
}

TEST_F(BadInput, ScenarioWithATypodKey) {
  // highway.yaml with `steps:` misspelt: the player's strict loader, FILE:LINE: key.path.
  std::ifstream in(std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml");
  std::string text, line;
  int lineno = 0, typo_line = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (typo_line == 0 && line == "  steps: 75") {
      line = "  stepz: 75";
      typo_line = lineno;
    }
    text += line + "\n";
  }
  ASSERT_GT(typo_line, 0) << "highway.yaml has no '  steps: 75' line any more";
  const std::string file = dir_ + "/typo.yaml";
  test::write_file(file, text);
  const auto r = run({"run", file});
  expect_refused(r, file + ":" + std::to_string(typo_line) + ": simulation.stepz: unknown key");
  EXPECT_NE(r.output.find("simulation.steps: missing key"), std::string::npos) << "all errors at once: " << r.output;
}

TEST_F(BadInput, MultiEvScenarioInRealTimeIsRefusedNamingItsEvs) {
  // Several EVs run in lockstep only (one planner process per EV; docs/services.md "Several ego
  // vehicles"): a real-time run of one is refused before any service starts.
  expect_refused(run({"run", "two_ev_highway", "--realtime"}),
                 "two_ev_highway.yaml declares 2 EVs: several EVs run in lockstep only (drop --realtime)");
}

TEST_F(BadInput, NegativeSeed) {
  expect_refused(run({"run", "highway", "--seed", "-1"}),
                 "bftsmpc: --seed '-1': expected an integer in 0..9223372036854775807");
}

TEST_F(BadInput, SeedThatIsNotANumber) {
  expect_refused(run({"run", "highway", "--seed", "7x"}), "bftsmpc: --seed '7x': expected an integer");
}

TEST_F(BadInput, NegativeStepTimeout) {
  expect_refused(run({"run", "highway", "--step-timeout", "-1"}),
                 "bftsmpc: --step-timeout '-1': expected seconds in 0.01..3600");
}

TEST_F(BadInput, ZeroAndNonFiniteStepTimeout) {
  for (const char* v : {"0", "nan", "inf"}) {
    SCOPED_TRACE(v);
    expect_refused(run({"run", "highway", "--step-timeout", v}),
                   std::string("bftsmpc: --step-timeout '") + v + "': expected seconds in 0.01..3600");
  }
}

TEST_F(BadInput, UnknownLogLevel) {
  expect_refused(run({"run", "highway", "--log-level", "loud"}),
                 "bftsmpc: --log-level 'loud': unknown log level (valid: trace, debug, info, warn, error, critical, "
                 "off)");
}

TEST_F(BadInput, UnknownMethod) {
  expect_refused(run({"run", "highway", "--method", "bogus"}), "bftsmpc: --method: unknown risk method 'bogus' (valid:");
}

TEST_F(BadInput, UnknownTransport) {
  expect_refused(run({"run", "highway", "--transport", "bogus"}),
                 "bftsmpc: --transport: unknown transport backend 'bogus' (available: fastdds, cyclonedds)");
}

TEST_F(BadInput, TransportOfWithoutEquals) {
  expect_refused(run({"run", "highway", "--transport-of", "bad"}),
                 "bftsmpc: --transport-of 'bad': expected SERVICE=BACKEND with SERVICE one of scenario, fusion, "
                 "belief, planner");
}

TEST_F(BadInput, TransportOfUnknownServiceOrBackend) {
  expect_refused(run({"run", "highway", "--transport-of", "radar=fastdds"}), "--transport-of 'radar=fastdds': expected");
  expect_refused(run({"run", "highway", "--transport-of", "planner=zenoh"}),
                 "bftsmpc: --transport-of 'planner=zenoh': unknown transport backend 'zenoh' (available: fastdds, "
                 "cyclonedds)");
}

TEST_F(BadInput, DomainOutOfRange) {
  expect_refused(run({"run", "highway", "--domain", "500"}), "bftsmpc: --domain '500': expected a DDS domain id in 0..101");
  expect_refused(run({"run", "highway", "--domain", "-3"}), "bftsmpc: --domain '-3': expected a DDS domain id in 0..101");
}

TEST_F(BadInput, BadDomainRange) {
  expect_refused(run({"run", "highway", "--domain-range", "9..3"}, true),
                 "bftsmpc: --domain-range '9..3': expected LO..HI with 0..101 and LO <= HI");
}

TEST_F(BadInput, OutUnderARegularFile) {
  test::write_file(dir_ + "/file", "x");
  out_ = dir_ + "/file/out";
  const auto r = run({"run", "highway"});
  expect_refused(r, "bftsmpc: --out '" + out_ + "': cannot create the directory: Not a directory");
}

TEST_F(BadInput, OutNotWritable) {
  fs::create_directories(out_);
  fs::permissions(out_, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                            fs::perms::others_read | fs::perms::others_exec);
  if (::geteuid() != 0) {
    expect_refused(run({"run", "highway"}), "bftsmpc: --out '" + out_ + "': not writable: Permission denied");
    return;
  }
  // Root writes into a mode-0555 directory through CAP_DAC_OVERRIDE: run the launcher as root
  // without any capability (util-linux setpriv), so the mode applies and the checkout, wherever
  // it is, stays readable.
  const std::vector<std::string> argv = {"/usr/bin/setpriv", "--bounding-set=-all", "--inh-caps=-all",
                                         test::bin("bftsmpc"), "run", "highway", "--out", out_, "--domain-range",
                                         "48..49"};
  test::Process p(argv, dir_ + "/launcher.log");
  ASSERT_TRUE(p.wait_exit(std::chrono::seconds(30)));
  test::LauncherResult r;
  r.exit_code = p.exit_code();
  r.output = test::read_text(dir_ + "/launcher.log");
  expect_refused(r, "bftsmpc: --out '" + out_ + "': not writable: Permission denied");
}

TEST_F(BadInput, OutHoldsForeignFiles) {
  fs::create_directories(out_ + "/logs");
  test::write_file(out_ + "/notes.txt", "mine");
  test::write_file(out_ + "/summary.json", "{}");
  const auto r = run({"run", "highway"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bftsmpc: --out '" + out_ + "' holds entries that are not outputs of bftsmpc (notes.txt)"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(out_ + "/notes.txt")) << "a refused run deletes nothing";
  EXPECT_TRUE(fs::exists(out_ + "/summary.json")) << "a refused run deletes nothing";
  EXPECT_EQ(r.output.find("starting the services"), std::string::npos) << r.output;
}

TEST_F(BadInput, EveryBadFlagIsReportedAtOnce) {
  const auto r = run({"run", "highway", "--seed", "-1", "--log-level", "loud", "--method", "bogus"});
  expect_refused(r, "--seed '-1'");
  EXPECT_NE(r.output.find("--log-level 'loud'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--method: unknown risk method 'bogus'"), std::string::npos) << r.output;
}

TEST_F(BadInput, UnknownFlagIsExitCode2NotCli11s) {
  expect_refused(run({"run", "highway", "--bogus-flag"}), "--bogus-flag");
}

TEST_F(BadInput, MissingScenarioIsExitCode2) { expect_refused(run({"run"}, true), "scenario is required"); }

TEST_F(BadInput, MissingSubcommandIsExitCode2) { expect_refused(run({}, true), "subcommand"); }

TEST_F(BadInput, CompareValidatesToo) {
  expect_refused(run({"compare", "highway", "--step-timeout", "-1"}), "bftsmpc: --step-timeout '-1'");
}

TEST_F(BadInput, HelpIsExitCode0) {
  const auto r = run({"run", "--help"}, true);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--domain-range"), std::string::npos) << r.output;
}

}  // namespace
