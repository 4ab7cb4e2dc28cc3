// bftsmpc-scenario: the scenario player service. It owns the World (TP motion, sensors, EV
// dynamics, metrics), publishes step k on DDS and applies the command the planner returns
// (DdsPipeline), records every step and writes OUT/record.jsonl, OUT/summary.json and the plots.
// A scenario with several EVs (lockstep only) runs through scenario::run_multi_ev, the loop of the
// in-process multi-EV run, with one planner process per EV answering over DDS; its record and
// summary are the in-process ones (no plots: plot_run.py draws one EV).
// Inputs, outputs, QoS and failure modes: docs/services.md.
//
//   bftsmpc-scenario --config deploy/config/scenario.yaml --out DIR [--scenario S] [--method M]
//                    [--seed N] [--realtime] [--run-id ID] [--progress] [--no-plots]
//                    [--transport T] [--domain N] [--log-level L]

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <spdlog/spdlog.h>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/service/app.hpp"
#include "bftsmpc/service/paths.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "dds_pipeline.hpp"

namespace fs = std::filesystem;
using namespace bftsmpc;
using namespace bftsmpc::service;

namespace {

struct ScenarioServiceConfig {
  CommonConfig service;
  std::string scenario;  ///< built-in name or path
  std::string method;
  int64_t seed = -1;     ///< -1: the scenario file's seed
  std::string mode;      ///< lockstep | realtime
  double step_timeout_s = 10.0;
  double startup_timeout_s = 30.0;
  /// Real time: no control_command for this long -> emergency braking (optional key).
  double emergency_after_s = 0.5;
  /// Under DDS Security: a start-up on which some stage stays silent this long re-creates the
  /// player's participant (every handshake starts again; 0: never). Optional key.
  double secure_rejoin_after_s = 10.0;
  bool record = true;
  bool plots = true;
};

Result<ScenarioServiceConfig> load_config(const std::string& path) {
  auto doc = load_yaml_file(path);
  if (!doc) return make_error(doc.error().message);
  ConfigReader r(path, doc.value());
  ScenarioServiceConfig c;
  c.service = read_common_config(r);
  r.push("scenario");
  c.scenario = r.string("scenario");
  std::vector<std::string> methods;
  for (auto m : belief::all_risk_methods()) methods.emplace_back(belief::to_string(m));
  c.method = r.string("method", methods);
  c.seed = r.integer("seed", -1, std::numeric_limits<int64_t>::max());
  c.mode = r.string("mode", {"lockstep", "realtime"});
  c.step_timeout_s = r.number("step_timeout_s", 0.01, 3600.0);
  c.startup_timeout_s = r.number("startup_timeout_s", 0.1, 3600.0);
  if (auto t = r.optional_number("emergency_after_s", 0.01, 3600.0)) c.emergency_after_s = *t;
  if (auto t = r.optional_number("secure_rejoin_after_s", 0.0, 3600.0)) c.secure_rejoin_after_s = *t;
  c.record = r.boolean("record");
  c.plots = r.boolean("plots");
  r.pop();
  if (auto st = r.finish(); !st) return make_error(st.error().message);
  return c;
}

/// The player on the DDS domain for one run: its participant, heartbeat, run_control and
/// run_summary writers and the run's pipeline (members destroyed in reverse: the participant last).
struct PlayerLink {
  Connection conn;
  std::unique_ptr<HealthReporter> health;
  std::unique_ptr<transport::Publisher<msg::RunControl>> rc_pub;
  std::unique_ptr<transport::Publisher<msg::RunSummary>> sum_pub;
  std::unique_ptr<scenario_service::DdsPipeline> pipeline;
};

/// Joins the domain and creates what the player writes and reads for `spec`, then publishes the
/// run spec. Errors: the participant or an endpoint could not be created, the spec not written.
Result<PlayerLink> open_link(const ScenarioServiceConfig& cfg, const ServiceArgs& args, const scenario::RunSpec& spec,
                             const scenario_service::DdsPipeline::Options& popt, ShutdownWatcher& shutdown) {
  PlayerLink link;
  auto conn = connect(cfg.service, args.transport, args.domain, "scenario");
  if (!conn) return make_error(conn.error().message);
  link.conn = std::move(conn.value());
  auto& part = *link.conn.participant;
  const std::string transport_name(transport::to_string(link.conn.backend));
  auto health = HealthReporter::create(part, "scenario", transport_name, cfg.service.heartbeat_period_s);
  auto rc_pub = part.create_publisher(topics::run_control);
  auto sum_pub = part.create_publisher(topics::run_summary);
  if (!health || !rc_pub || !sum_pub) return make_error("could not create the scenario's publishers");
  link.health = std::move(health.value());
  link.rc_pub = std::move(rc_pub.value());
  link.sum_pub = std::move(sum_pub.value());
  link.health->set_counter("run_id", spec.run_id);
  auto pipeline = scenario_service::DdsPipeline::create(part, spec, popt, shutdown, *link.health);
  if (!pipeline) return make_error(pipeline.error().message);
  link.pipeline = std::move(pipeline.value());
  if (auto st = link.pipeline->publish_spec(); !st) return make_error(st.error().message);
  link.health->set_state("starting");
  return link;
}

nlohmann::json ms_stats(const std::vector<double>& xs) {
  Summary s = summarize(xs);
  return {{"median", s.median}, {"p99", s.p99}, {"max", s.max}, {"mean", s.mean}};
}

}  // namespace

int main(int argc, char** argv) {
  ShutdownWatcher shutdown;
  const auto t_start = std::chrono::steady_clock::now();
  CLI::App app{"bftsmpc-scenario: the scenario player (world, sensors, EV, metrics, recording) over DDS"};
  ServiceArgs args;
  add_service_options(app, args);
  std::string out = "out";
  std::optional<std::string> scenario_arg, method_arg;
  std::optional<uint64_t> seed_arg;
  std::optional<uint32_t> run_id_arg;
  bool realtime = false, progress = false, no_plots = false;
  app.add_option("--out", out, "output directory (record.jsonl, summary.json, plots)");
  app.add_option("--scenario", scenario_arg, "scenario file or built-in name (overrides the config)");
  app.add_option("--method", method_arg, "risk method (overrides the config)");
  app.add_option("--seed", seed_arg, "random seed (overrides the config)");
  app.add_option("--run-id", run_id_arg, "run id (default: from the pid and the clock)")->check(CLI::Range(1u, 0xffffffffu));
  app.add_flag("--realtime", realtime, "real-time mode (overrides the config's mode)");
  app.add_flag("--progress", progress, "print the progress on stdout");
  app.add_flag("--no-plots", no_plots, "do not make the plots");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitConfig;  // --help: 0; every bad command line: 2 (not CLI11's own codes)
  }

  auto cfg = load_config(args.config_path);
  if (!cfg) {
    fprintf(stderr, "bftsmpc-scenario: invalid config:\n%s\n", cfg.error().message.c_str());
    return kExitConfig;
  }
  if (auto st = setup_logging("scenario", args.log_level.value_or(cfg->service.log_level)); !st) {
    fprintf(stderr, "bftsmpc-scenario: %s\n", st.error().message.c_str());
    return kExitConfig;
  }
  const std::string scenario_name = scenario_arg.value_or(cfg->scenario);
  auto path = resolve_scenario(scenario_name);
  if (!path) {
    spdlog::error("{}", path.error().message);
    return kExitConfig;
  }
  auto sc = scenario::load_scenario(path.value());
  if (!sc) {
    spdlog::error("invalid scenario:\n{}", sc.error().message);
    return kExitConfig;
  }
  auto method = belief::parse_risk_method(method_arg.value_or(cfg->method));
  if (!method) {
    spdlog::error("{}", method.error().message);
    return kExitConfig;
  }
  const bool rt = realtime || cfg->mode == "realtime";
  const std::size_t n_evs = scenario::ev_count(sc.value());
  if (n_evs > 1 && rt) {
    spdlog::error("scenario '{}' declares {} EVs: several EVs run in lockstep only, not in real time "
                  "(docs/services.md \"Several ego vehicles\")", sc->name, n_evs);
    return kExitConfig;
  }
  scenario::RunOptions opt;
  opt.method = method.value();
  opt.seed = seed_arg ? *seed_arg : (cfg->seed >= 0 ? static_cast<uint64_t>(cfg->seed) : sc->seed);
  opt.size_law = sc->planner.size_law;
  const uint32_t run_id =
      run_id_arg.value_or(static_cast<uint32_t>((static_cast<uint64_t>(::getpid()) << 16) ^
                                                static_cast<uint64_t>(wall_now_ns() / 1000)) | 1u);
  // What the stage services learn of the run: they open no scenario file.
  const scenario::RunSpec spec = scenario::make_multi_ev_run_spec(
      sc.value(), opt.method, opt.size_law, opt.seed, rt ? scenario::RunMode::realtime : scenario::RunMode::lockstep,
      run_id);
  if (auto st = scenario::validate(spec); !st) {
    spdlog::error("{}", st.error().message);
    return kExitConfig;
  }

  scenario_service::DdsPipeline::Options popt;
  popt.realtime = rt;
  popt.step_timeout_s = cfg->step_timeout_s;
  popt.progress = progress;
  popt.method = std::string(belief::to_string(opt.method));
  popt.emergency_after_s = cfg->emergency_after_s;
  std::optional<PlayerLink> link;
  // Declared after `link`, so it ends first: the signal watcher never wakes a destroyed pipeline.
  std::optional<ShutdownWatcher::CallbackScope> signal_scope;
  auto join = [&]() -> Status {
    signal_scope.reset();
    link.reset();
    auto opened = open_link(cfg.value(), args, spec, popt, shutdown);
    if (!opened) return make_error(opened.error().message);
    link.emplace(std::move(opened.value()));
    signal_scope.emplace(shutdown.on_signal([pl = link->pipeline.get()](int sig) {
      spdlog::info("signal {}: stopping the run", sig);
      pl->wake();
    }));
    return Ok{};
  };
  if (auto st = join(); !st) {
    spdlog::error("{}", st.error().message);
    return kExitTransport;
  }
  const std::string transport_name(transport::to_string(link->conn.backend));

  msg::RunControl rc;
  rc.run_id = run_id;
  rc.mode = rt ? "realtime" : "lockstep";
  rc.scenario = sc->name;
  rc.method = std::string(belief::to_string(opt.method));
  rc.seed = opt.seed;
  rc.total_steps = sc->simulation.steps;
  rc.step = -1;
  spdlog::info("run {}: {} / {} / seed {} / {} on {} domain {}", run_id, sc->name, rc.method, opt.seed, rc.mode,
               transport_name, link->conn.domain_id);
  // Under DDS Security a pair of participants sometimes never matches (every pair authenticates
  // first; with packets lost, a pair can stay unmatched for good: docs/security.md, "Pairs that
  // never match"). A stage still silent after secure_rejoin_after_s is then rejoined: this
  // participant is re-created (a new GUID: every handshake starts again) and publishes the same
  // run spec, which a stage already serving the run ignores. All within startup_timeout_s.
  const auto t_ready0 = std::chrono::steady_clock::now();
  const auto startup_timeout = std::chrono::milliseconds(static_cast<int64_t>(cfg->startup_timeout_s * 1000));
  const auto rejoin_after = std::chrono::milliseconds(static_cast<int64_t>(cfg->secure_rejoin_after_s * 1000));
  const bool may_rejoin_at_all = cfg->service.security.has_value() && rejoin_after.count() > 0;
  int rejoins = 0;
  std::optional<scenario_service::DdsPipeline::NotReady> not_ready;
  for (;;) {
    const auto left = startup_timeout - std::chrono::duration_cast<std::chrono::milliseconds>(
                                            std::chrono::steady_clock::now() - t_ready0);
    const bool may_rejoin = may_rejoin_at_all && left > rejoin_after;
    not_ready = link->pipeline->wait_ready(may_rejoin ? rejoin_after : left, t_ready0);
    if (!not_ready || !may_rejoin || not_ready->kind != scenario_service::DdsPipeline::NotReady::Kind::silent) break;
    ++rejoins;
    spdlog::warn("run {}: DDS Security: {}; re-creating this participant so that its authentication handshakes "
                 "start again (rejoin {})",
                 run_id, not_ready->message, rejoins);
    if (auto st = join(); !st) {
      spdlog::error("{}", st.error().message);
      return kExitTransport;
    }
  }
  auto& pl = *link->pipeline;
  const double ready_wait_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ready0).count();
  std::error_code ec;
  fs::create_directories(out, ec);
  nlohmann::json summary;
  scenario::RunSummary rs;
  std::optional<scenario::MultiEvSummary> multi;  // several EVs
  bool completed = false;
  bool ran = false;  // steps ran (completed or not): metrics, recording and plots of what ran
  std::string reason;
  if (not_ready) {
    reason = not_ready->message;
  } else {
    spdlog::info("services ready after {:.2f} s", ready_wait_s);
    pl.clear();
    std::ofstream rec;
    if (cfg->record) rec.open(out + "/record.jsonl");
    if (n_evs > 1) {
      const auto t_loop = std::chrono::steady_clock::now();
      auto r = scenario::run_multi_ev(sc.value(), opt, pl, cfg->record ? &rec : nullptr);
      if (r) {
        multi = r.value();
        completed = true;
        rs.metrics = multi->evs.front().metrics;  // the wire's RunSummary: EV ev0 (details_json: every EV)
        rs.metrics.collisions = multi->total_collisions();
        rs.degraded_steps = multi->evs.front().degraded_steps;
        rs.solve_ms = multi->evs.front().solve_ms;
        rs.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_loop).count();
      } else {
        reason = r.error().message;
      }
    } else {
      scenario::RunSummary partial;
      auto r = scenario::run_scenario(sc.value(), opt, pl, cfg->record ? &rec : nullptr, nullptr, &partial);
      if (r) {
        rs = r.value();
        completed = true;
      } else {
        reason = r.error().message;
        rs = partial;
      }
      ran = rs.metrics.steps > 0;
    }
  }
  const bool interrupted = !completed && shutdown.requested();
  const int exit_code = completed ? kExitOk : (interrupted ? kExitInterrupted : kExitRunFailed);
  if (multi) {
    summary = scenario::to_json(*multi);
  } else if (completed || ran) {
    summary = scenario::to_json(rs);
  } else {
    summary["scenario"] = sc->name;
    summary["method"] = rc.method;
    summary["seed"] = opt.seed;
    summary["steps"] = 0;
  }
  summary["status"] = completed ? "completed" : (interrupted ? "interrupted" : "failed");
  if (interrupted) {
    summary["interrupted_at_step"] = rs.metrics.steps;
    spdlog::warn("run {} interrupted at step {} of {}", run_id, rs.metrics.steps, sc->simulation.steps);
  } else if (!completed) {
    spdlog::error("run {} failed: {}", run_id, reason);
  }
  std::vector<double> lat, solve, overhead, hop_f, hop_b, hop_p, hop_c;
  for (const auto& t : pl.timings()) {
    lat.push_back(t.latency_ms);
    solve.push_back(t.solve_ms);
    overhead.push_back(t.latency_ms - t.solve_ms);
    if (!t.complete) continue;
    hop_f.push_back(t.fusion_hop_ms);
    hop_b.push_back(t.belief_hop_ms);
    hop_p.push_back(t.planner_in_ms);
    hop_c.push_back(t.command_hop_ms);
  }
  summary["transport"] = transport_name;
  summary["mode"] = rc.mode;
  summary["run_id"] = run_id;
  summary["domain_id"] = link->conn.domain_id;
  summary["completed"] = completed;
  summary["reason"] = reason;
  summary["step_latency_ms"] = ms_stats(lat);
  summary["dds_overhead_ms"] = ms_stats(overhead);
  summary["latency_breakdown_ms"] = {{"scenario_to_opinion", ms_stats(hop_f)},
                                     {"opinion_to_risk", ms_stats(hop_b)},
                                     {"risk_to_solve_start", ms_stats(hop_p)},
                                     {"solve", ms_stats(solve)},
                                     {"command_to_scenario", ms_stats(hop_c)}};
  summary["reused_commands"] = pl.reused_commands();
  summary["emergency_commands"] = pl.emergency_commands();
  summary["startup_wait_s"] = ready_wait_s;
  summary["secure_rejoins"] = rejoins;
  summary["loop_wall_s"] = completed ? rs.wall_s : 0.0;
  summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  summary["services"] = pl.services_state();
  summary["foreign_samples"] = pl.foreign_samples();
  if (auto others = pl.other_runs(); !others.empty()) summary["other_runs_on_domain"] = others;
  std::ofstream(out + "/summary.json") << summary.dump(2) << "\n";

  msg::RunSummary m;
  m.source_timestamp_ns = wall_now_ns();
  m.step = completed ? rs.metrics.steps : -1;
  m.run_id = run_id;
  m.scenario = sc->name;
  m.method = rc.method;
  m.transport = transport_name;
  m.seed = opt.seed;
  m.steps = rs.metrics.steps;
  m.j_sim = rs.metrics.j_sim;
  m.collisions = rs.metrics.collisions;
  m.safety_violations = rs.metrics.safety_violations;
  m.min_safety_value = rs.metrics.min_safety_value;
  m.min_distance_m = rs.metrics.min_distance_m;
  m.mean_speed_mps = rs.metrics.mean_speed_mps;
  m.degraded_steps = rs.degraded_steps;
  m.solve_time_median_s = rs.solve_ms.median * 1e-3;
  m.solve_time_p99_s = rs.solve_ms.p99 * 1e-3;
  m.solve_time_max_s = rs.solve_ms.max * 1e-3;
  m.step_latency_median_s = summarize(lat).median * 1e-3;
  m.step_latency_p99_s = summarize(lat).p99 * 1e-3;
  m.wall_s = summary["wall_s"].get<double>();
  m.completed = completed;
  m.reason = reason;
  m.details_json = summary.dump();
  (void)link->sum_pub->write(m);
  rc.command = "stop";
  rc.source_timestamp_ns = wall_now_ns();
  (void)link->rc_pub->write(rc);
  // The stop must reach every stage before this process (and its writer) goes: a stage that
  // misses it keeps serving this run and refuses the next one (seen in the 10-minute soak,
  // scripts/soak.py, where the services outlive the player). Bounded: a dead stage cannot hold us.
  if (!link->rc_pub->wait_for_acknowledgments(std::chrono::seconds(2)))
    spdlog::warn("run {}: the stop was not acknowledged by every stage within 2 s", run_id);

  if ((completed || ran) && !multi && cfg->plots && !no_plots) {
    if (auto st = make_plots({out}, out); !st) spdlog::warn("{}", st.error().message);
  }
  if (completed)
    spdlog::info("run {} done: J_sim {:.1f}, collisions {}, violations {}, {:.2f} s", run_id, rs.metrics.j_sim,
                 rs.metrics.collisions, rs.metrics.safety_violations, summary["wall_s"].get<double>());
  link->health->stop(completed ? "stopped" : "failed");
  return exit_code;
}
