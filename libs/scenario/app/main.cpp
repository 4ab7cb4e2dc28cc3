// bftsmpc-sim: runs a scenario in-process (World + fusion + risk + SMPC in one process).
//
//   bftsmpc-sim SCENARIO --method M [--seed N] [--size-law L] [--out DIR] [--no-plots]
//   bftsmpc-sim SCENARIO --method all-methods ...      (same as `compare`)
//   bftsmpc-sim compare SCENARIO [--seed N] [--size-law L] [--out DIR] [--no-plots]
//   bftsmpc-sim robustness SCENARIO [--seeds N] [--first-seed S] [--vary FILE] [--jobs J] [--out DIR]
//                                  (a campaign: both size laws, all methods; docs/campaign.md)
//   bftsmpc-sim worker              (campaign worker: request lines on stdin, summary lines on stdout)
//
// SCENARIO is a file path or the name of a built-in scenario (scenarios/NAME.yaml).

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "bftsmpc/scenario/campaign.hpp"
#include "bftsmpc/scenario/claims.hpp"
#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/scenario/runner.hpp"

namespace fs = std::filesystem;
using namespace bftsmpc;
using namespace bftsmpc::scenario;

namespace {

std::string resolve_scenario(const std::string& arg) {
  if (fs::exists(arg)) return arg;
  for (const std::string& dir : {std::string(BFTSMPC_SOURCE_DIR) + "/scenarios", std::string("scenarios")}) {
    fs::path p = fs::path(dir) / (arg + ".yaml");
    if (fs::exists(p)) return p.string();
  }
  return arg;  // the loader reports it
}

void make_plots(const std::vector<std::string>& run_dirs, const std::string& out_dir) {
  std::string script = std::string(BFTSMPC_SOURCE_DIR) + "/plots/plot_run.py";
  if (!fs::exists(script)) {
    std::cerr << "plots skipped: " << script << " not found\n";
    return;
  }
  std::string cmd = "/usr/bin/python3 '" + script + "' --out '" + out_dir + "'";
  for (const auto& d : run_dirs) cmd += " '" + d + "'";
  if (std::system(cmd.c_str()) != 0) std::cerr << "plotting failed: " << cmd << "\n";
}

Result<RunSummary> run_one(const Scenario& sc, const RunOptions& opt, const std::string& dir) {
  fs::create_directories(dir);
  std::ofstream rec(dir + "/record.jsonl");
  auto r = run_in_process(sc, opt, &rec);
  if (!r) return r;
  std::ofstream(dir + "/summary.json") << to_json(r.value()).dump(2) << "\n";
  return r;
}

/// A scenario with several EVs (docs/scenarios.md "Several ego vehicles"): record.jsonl and
/// summary.json in `dir`, the table on stdout. No plots (plot_run.py draws one EV).
int run_several_evs(const Scenario& sc, const RunOptions& opt, const std::string& dir) {
  fs::create_directories(dir);
  std::ofstream rec(dir + "/record.jsonl");
  auto r = run_multi_ev(sc, opt, &rec);
  if (!r) {
    std::cerr << "error: " << r.error().message << "\n";
    return 1;
  }
  std::ofstream(dir + "/summary.json") << to_json(r.value()).dump(2) << "\n";
  std::cout << "scenario " << sc.name << ", method " << r->method << ", seed " << r->seed << ", " << ev_count(sc)
            << " EVs\n"
            << multi_ev_table(r.value());
  return 0;
}

struct Common {
  std::string scenario;
  std::uint64_t seed = 0;
  bool seed_given = false;
  std::string size_law;
  std::string linear_solver;  ///< empty: the scenario's planner.linear_solver
  int horizon = 0;            ///< 0: the scenario's planner.horizon_steps
  std::string out;
  bool no_plots = false;
};

int compare(const Scenario& sc, const Common& c, SizeLaw law) {
  std::uint64_t seed = c.seed_given ? c.seed : sc.seed;
  std::string out = c.out.empty() ? "out/" + sc.name + "-compare" : c.out;
  std::vector<RunSummary> runs;
  std::vector<std::string> dirs;
  nlohmann::json all = {{"scenario", sc.name}, {"runs", nlohmann::json::array()}};
  std::map<std::string, RunSummary> by_method;
  for (belief::RiskMethod m : belief::all_risk_methods()) {
    RunOptions opt{m, seed, law};
    std::string dir = out + "/" + std::string(belief::to_string(m));
    std::cerr << "running " << sc.name << " / " << belief::to_string(m) << " ...\n";
    auto r = run_one(sc, opt, dir);
    if (!r) {
      std::cerr << "error: " << r.error().message << "\n";
      return 1;
    }
    runs.push_back(r.value());
    by_method[r->method] = r.value();
    dirs.push_back(dir);
    all["runs"].push_back(to_json(r.value()));
  }
  std::ofstream(out + "/comparison.json") << all.dump(2) << "\n";
  std::cout << "scenario " << sc.name << ", seed " << seed << ", size law " << to_string(law) << "\n"
            << comparison_table(runs);
  for (const auto& cl : evaluate_claims(sc.name, by_method))
    std::cout << (cl.holds ? "  holds  " : "  FAILS  ") << (cl.asserted_by_issue ? "* " : "  ") << cl.name << "  ("
              << cl.detail << ")\n";
  if (!c.no_plots) make_plots(dirs, out);
  return 0;
}

/// `robustness`: a campaign over both size laws and every method (docs/campaign.md); the claims
/// come out as "holds in k of n (95 % CI)" with the differences that decide them.
int robustness(const CampaignArgs& args, int jobs, const std::string& out_arg) {
  auto spec = make_campaign_spec(args);
  if (!spec) {
    std::cerr << "bftsmpc-sim robustness: " << spec.error().message << "\n";
    return kCampaignExitRefused;
  }
  const std::string out = out_arg.empty() ? "out/" + spec->scenarios.front().name + "-robustness" : out_arg;
  static std::atomic<bool> stop{false};
  std::signal(SIGINT, [](int) { stop = true; });
  std::signal(SIGTERM, [](int) { stop = true; });
  CampaignOptions o;
  o.jobs = jobs;
  o.worker_argv = {fs::read_symlink("/proc/self/exe").string(), "worker"};
  o.stop_requested = [] { return stop.load(); };
  o.progress = &std::cerr;
  o.progress_bar = ::isatty(2) != 0;
  return campaign_command("bftsmpc-sim robustness", spec.value(), out, o, std::cout, std::cerr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bftsmpc-sim: run a scenario in-process (world, fusion, risk, SMPC) and score it"};
  app.require_subcommand(0, 1);
  Common c;
  std::string method = "inverse_plausibility";
  app.add_option("scenario", c.scenario, "scenario file or built-in name (highway, intersection)");
  app.add_option("--method", method, "most_likely | all | probability | inverse_plausibility | tightening | all-methods");
  auto* seed_opt = app.add_option("--seed", c.seed, "random seed (default: the scenario's)");
  app.add_option("--size-law", c.size_law, "confidence_region | linearized_gaussian (default: the scenario's)");
  app.add_option("--linear-solver", c.linear_solver, "mumps | eigen_ldlt | automatic (default: the scenario's planner.linear_solver)");
  app.add_option("--horizon", c.horizon, "planner horizon N in steps, 1..200 (default: the scenario's planner.horizon_steps)")
      ->check(CLI::Range(1, 200));
  app.add_option("--out", c.out, "output directory (default: out/SCENARIO-METHOD)");
  app.add_flag("--no-plots", c.no_plots, "do not call plots/plot_run.py");

  auto* cmp = app.add_subcommand("compare", "run all five methods and print the paper-style table");
  Common cc;
  cmp->add_option("scenario", cc.scenario, "scenario file or built-in name")->required();
  auto* cseed = cmp->add_option("--seed", cc.seed, "random seed");
  cmp->add_option("--size-law", cc.size_law, "confidence_region | linearized_gaussian");
  cmp->add_option("--linear-solver", cc.linear_solver, "mumps | eigen_ldlt | automatic (default: the scenario's)");
  cmp->add_option("--horizon", cc.horizon, "planner horizon N in steps, 1..200 (default: the scenario's)")
      ->check(CLI::Range(1, 200));
  cmp->add_option("--out", cc.out, "output directory (default: out/SCENARIO-compare)");
  cmp->add_flag("--no-plots", cc.no_plots, "no plots");

  auto* rob = app.add_subcommand("robustness", "a campaign: all methods x seeds x both size laws; the paper's claims "
                                               "as 'holds in k of n (95 % CI)' (docs/campaign.md)");
  std::string rscenario, rout, rvary;
  CampaignArgs rargs;
  rargs.seeds = "20";
  rargs.size_law = "both";
  int rjobs = 2;
  rob->add_option("scenario", rscenario, "scenario file or built-in name")->required();
  rob->add_option("--seeds", rargs.seeds, "number of seeds")->capture_default_str();
  rob->add_option("--first-seed", rargs.first_seed, "first seed")->capture_default_str();
  rob->add_option("--vary", rvary, "vary file of the scenario (scenarios/NAME.vary.yaml)");
  rob->add_option("--jobs", rjobs, "worker processes")->check(CLI::Range(1, 64))->capture_default_str();
  rob->add_option("--out", rout, "campaign directory (default: out/SCENARIO-robustness); a re-run continues it");

  auto* wrk = app.add_subcommand("worker", "campaign worker: run requests from stdin, one summary line each on stdout");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help: 0; every bad command line: 2 (not CLI11's own codes)
  }

  auto load = [](const std::string& arg) -> Result<Scenario> { return load_scenario(resolve_scenario(arg)); };
  // --linear-solver overrides the scenario's planner.linear_solver; false (message printed) if unknown.
  auto apply_linear_solver = [](Scenario& sc, const std::string& name) {
    if (name.empty()) return true;
    auto s = planner::parse_linear_solver(name);
    if (!s) {
      std::cerr << s.error().message << "\n";
      return false;
    }
    sc.planner.linear_solver = s.value();
    return true;
  };
  auto law_of = [](const Scenario& sc, const std::string& s) -> Result<SizeLaw> {
    if (s.empty()) return sc.planner.size_law;
    return parse_size_law(s);
  };

  if (*wrk) return serve_worker_requests(std::cin, std::cout);
  if (*rob) {
    rargs.scenario_files = {resolve_scenario(rscenario)};
    if (!rvary.empty()) rargs.vary_files = {rvary};
    return robustness(rargs, rjobs, rout);
  }
  if (*cmp) {
    cc.seed_given = cseed->count() > 0;
    auto sc = load(cc.scenario);
    if (!sc) {
      std::cerr << sc.error().message << "\n";
      return 2;
    }
    if (!apply_linear_solver(sc.value(), cc.linear_solver)) return 2;
    if (cc.horizon > 0) sc.value().planner.horizon_steps = cc.horizon;  // --horizon
    auto law = law_of(sc.value(), cc.size_law);
    if (!law) {
      std::cerr << law.error().message << "\n";
      return 2;
    }
    return compare(sc.value(), cc, law.value());
  }
  if (c.scenario.empty()) {
    std::cerr << app.help();
    return 2;
  }
  c.seed_given = seed_opt->count() > 0;
  auto sc = load(c.scenario);
  if (!sc) {
    std::cerr << sc.error().message << "\n";
    return 2;
  }
  if (!apply_linear_solver(sc.value(), c.linear_solver)) return 2;
  if (c.horizon > 0) sc.value().planner.horizon_steps = c.horizon;  // --horizon
  auto law = law_of(sc.value(), c.size_law);
  if (!law) {
    std::cerr << law.error().message << "\n";
    return 2;
  }
  if (method == "all-methods") return compare(sc.value(), c, law.value());
  auto m = belief::parse_risk_method(method);
  if (!m) {
    std::cerr << m.error().message << "\n";
    return 2;
  }
  RunOptions opt{m.value(), c.seed_given ? c.seed : sc->seed, law.value()};
  std::string out = c.out.empty() ? "out/" + sc->name + "-" + method : c.out;
  if (ev_count(sc.value()) > 1) return run_several_evs(sc.value(), opt, out);
  auto r = run_one(sc.value(), opt, out);
  if (!r) {
    std::cerr << "error: " << r.error().message << "\n";
    return 1;
  }
  std::cout << to_json(r.value()).dump(2) << "\n";
  if (!c.no_plots) make_plots({out}, out);
  return 0;
}
