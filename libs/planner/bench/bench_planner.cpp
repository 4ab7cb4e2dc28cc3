// bench_planner: solve time per control step of the SMPC planner (all initial guesses together)
// over >= 500 warm-started closed-loop steps, for several (TPs x candidates) and horizons.
// Prints a table; --json FILE writes the figures. A benchmark program, not a test.
// --ab-deadline runs a second planner with PlannerConfig::deadline_in_solver flipped on the very
// same closed loop (both plan every step, in alternating order; the first one's command is
// applied), so the cost of the in-solver deadline is measured under the same load moment by
// moment; --budget-ms sets step_time_budget_s and reports how far past it plan() returned.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bftsmpc/common/stats.hpp"
#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/planner/prediction.hpp"

using namespace bftsmpc;
using namespace bftsmpc::planner;

namespace {

struct Case {
  int tps;
  int candidates;
  int horizon;
};

// One simulated TP: true motion = a double integrator tracking a lane at a speed.
struct SimTp {
  int id;
  TpType type;
  double length, width;
  Eigen::Vector4d state;  // x, vx, y, vy
  double lane_y;
  double speed;
  bool crossing = false;  // urban case: moves along y across the road
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

std::string machine_name() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// Candidate predictions of a TP for the planner, with belief-like risk values that jitter a bit.
TrafficParticipant observe(const SimTp& s, int n_cand, int horizon, double t, const std::vector<double>& lanes,
                           std::mt19937& rng) {
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  TrafficParticipant tp;
  tp.id = s.id;
  tp.type = s.type;
  tp.length_m = s.length;
  tp.width_m = s.width;
  if (s.crossing) {
    // Urban: crossing straight, stopping before the road, or turning along +x.
    const NoiseModel noise = default_noise_model(s.type);
    const auto gain = default_feedback_gain();
    for (int c = 0; c < n_cand; ++c) {
      std::vector<Eigen::Vector4d> ref;
      for (int k = 0; k < horizon; ++k) {
        const double tk = k * t;
        if (c % 3 == 0) ref.emplace_back(s.state(0), 0.0, s.state(2) + s.state(3) * tk, s.state(3));  // cross
        else if (c % 3 == 1) ref.emplace_back(s.state(0), 0.0, s.state(2), 0.0);                    // stop
        else ref.emplace_back(s.state(0) + s.speed * tk, s.speed, s.state(2), 0.0);                // turn
      }
      TpCandidate cand;
      cand.prediction = predict_along_reference(s.state, ref, {}, noise, gain, t, horizon);
      cand.risk.beta = std::clamp((c == 0 ? 0.7 : 0.3) + jitter(rng), 0.0, 1.0);
      tp.candidates.push_back(cand);
    }
    return tp;
  }
  // Highway: keep lane, then the neighbouring lanes (or a slower keep-lane if there is none).
  std::vector<double> targets = {s.lane_y};
  for (double y : lanes)
    if (std::abs(y - s.lane_y) > 1.0 && std::abs(y - s.lane_y) < 4.0) targets.push_back(y);
  for (int c = 0; c < n_cand; ++c) {
    TpCandidate cand;
    const bool have = c < static_cast<int>(targets.size());
    const double y = have ? targets[static_cast<size_t>(c)] : s.lane_y;
    const double v = have ? s.state(1) : 0.8 * s.state(1);
    cand.prediction = predict_lane_candidate(s.state, s.type, y, v, t, horizon);
    cand.risk.beta = std::clamp((c == 0 ? 0.85 : 0.3) + jitter(rng), 0.0, 1.0);
    tp.candidates.push_back(cand);
  }
  return tp;
}

struct CaseResult {
  Case c;
  int steps = 0;
  Summary solve_ms;
  Summary cpu_ms;  // thread CPU time of plan(): less sensitive to other load on a shared machine
  double iterations_median = 0;
  double guesses_median = 0;
  double rows_median = 0;
  double cold_start_ms = 0;
  std::map<std::string, int> statuses;
  // Degraded steps whose cause is not a constraint that cannot be met (a collision row left
  // softened after Ipopt converged, or an initial state outside the state bounds): Ipopt's
  // acceptable level or a limit, the step deadline, the brake fallback.
  int degraded_other = 0;
  double ev_distance_m = 0;
  std::string linear_solver;  // in use (automatic resolved)
  // --ab-deadline: the second planner (deadline_in_solver flipped) on the same steps.
  bool ab = false;
  Summary solve_ms_b, cpu_ms_b;
  int ab_mismatches = 0;  // steps whose commands differ (bit-wise) between the two planners
  double ab_paired_median_us = 0;  // median over the steps of (A - B) thread CPU time of plan() [us]
  // Step deadline: steps the deadline stopped a solve in, and plan() wall time minus the budget.
  int deadline_hits = 0;
  Summary overshoot_hit_ms;  // over the deadline-hit steps
  double over_budget_fraction = 0;  // steps with solve_ms > budget
  double budget_ms = 0;
};

bool degraded_for_another_reason(const PlanResult& r) {
  if (r.status == PlanStatus::optimal) return false;
  if (r.deadline_hit || r.status != PlanStatus::degraded_soft) return true;
  return r.reason.rfind("collision constraint softened", 0) != 0 && r.reason.rfind("initial state cannot meet", 0) != 0;
}

void tp_step(SimTp& s, const EgoState& ev, double t) {
  // Track the lane/speed like the prediction model's nominal (K of docs/maths.md §5), no noise. A
  // vehicle closing in on the EV from behind in the same lane does not go faster than the EV
  // (the EV cannot avoid a rear-end collision by itself).
  double speed = s.speed;
  if (!s.crossing && std::abs(s.state(2) - ev.y_m) < 2.5 && s.state(0) < ev.x_m && s.state(0) > ev.x_m - 40.0)
    speed = std::min(speed, ev.vx_mps - 0.1 * (ev.x_m - s.state(0) < 15.0 ? 10.0 : 0.0));
  const Eigen::Vector4d ref = s.crossing ? Eigen::Vector4d(s.state(0), 0.0, s.state(2), s.state(3))
                                         : Eigen::Vector4d(s.state(0), speed, s.lane_y, 0.0);
  const Eigen::Vector2d u = default_feedback_gain() * (s.state - ref);
  s.state = double_integrator_a(t) * s.state + double_integrator_b(t) * u;
}

CaseResult run_case(const Case& cs, int steps, const PlannerConfig& base, unsigned seed, std::FILE* trace, bool ab) {
  const bool urban = cs.tps == 3 && cs.candidates == 3;
  PlannerConfig cfg = base;
  cfg.horizon_steps = cs.horizon;
  if (urban) {
    cfg.v_ref_mps = 10.0;
    cfg.vx_max_mps = 14.0;
    cfg.lane_centres_m = {1.75, 5.25};
    cfg.lane_centre_y_m = 1.75;
    cfg.y_min_m = 1.0;
    cfg.y_max_m = 6.0;
  }
  const double t = cfg.sample_time_s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<SimTp> sims;
  EgoState ev{0.0, urban ? 9.0 : 27.0, 1.75, 0.0};
  auto spawn_highway = [&](int id, double x) {
    SimTp s;
    s.id = id;
    s.type = TpType::vehicle;
    s.length = 5.0;
    s.width = 2.0;
    s.lane_y = cfg.lane_centres_m[static_cast<size_t>(rng() % cfg.lane_centres_m.size())];
    s.speed = 20.0 + 8.0 * uni(rng);
    s.state = Eigen::Vector4d(x, s.speed, s.lane_y, 0.0);
    return s;
  };
  auto spawn_urban = [&](int id, double x) {
    SimTp s;
    s.id = id;
    s.type = id == 1 ? TpType::pedestrian : TpType::cyclist;
    s.length = id == 1 ? 1.0 : 2.0;
    s.width = 1.0;
    s.crossing = true;
    s.speed = id == 1 ? 1.4 : 4.0;
    const bool from_right = (rng() % 2) == 0;
    s.lane_y = from_right ? -2.0 : 9.0;
    s.state = Eigen::Vector4d(x, 0.0, s.lane_y, (from_right ? 1.0 : -1.0) * (id == 1 ? 1.4 : 3.0));
    return s;
  };
  if (cs.tps == 2 && cs.candidates == 2) {
    // The paper's highway: slower TP1 ahead in the EV's lane, TP2 in the left lane.
    SimTp a = spawn_highway(1, 25.0);
    a.lane_y = 1.75, a.speed = 20.0, a.state = Eigen::Vector4d(25.0, 20.0, 1.75, 0.0);
    SimTp b = spawn_highway(2, 5.0);
    b.lane_y = 8.75, b.speed = 27.0, b.state = Eigen::Vector4d(5.0, 27.0, 8.75, 0.0);
    sims = {a, b};
  } else if (urban) {
    for (int i = 0; i < cs.tps; ++i) sims.push_back(spawn_urban(i + 1, 20.0 + 15.0 * i));
  } else {
    for (int i = 0; i < cs.tps; ++i) sims.push_back(spawn_highway(i + 1, -60.0 + 180.0 * (i + 0.5) / cs.tps));
    // Keep the EV's own start free.
    for (auto& s : sims)
      if (std::abs(s.state(0)) < 12.0 && std::abs(s.lane_y - ev.y_m) < 1.0) s.state(0) += 25.0;
  }

  auto planner_r = Planner::create(cfg);
  if (!planner_r.ok()) {
    std::fprintf(stderr, "config: %s\n", planner_r.error().message.c_str());
    std::exit(2);
  }
  Planner planner = std::move(planner_r).value();
  PlannerConfig cfg_b = cfg;
  cfg_b.deadline_in_solver = !cfg.deadline_in_solver;
  std::optional<Planner> planner_b;
  if (ab) planner_b.emplace(std::move(Planner::create(cfg_b)).value());
  CaseResult res;
  res.ab = ab;
  res.budget_ms = cfg.step_time_budget_s * 1e3;
  std::vector<double> ms_b, cpus_b, overshoot_hit, paired_us;
  int over_budget = 0;
  res.linear_solver = to_string(planner.linear_solver());
  res.c = cs;
  std::vector<double> ms, cpus, its, guesses, rows;
  const double x0 = ev.x_m;
  for (int i = 0; i <= steps; ++i) {
    std::vector<TrafficParticipant> tps;
    for (const auto& s : sims) tps.push_back(observe(s, cs.candidates, cs.horizon, t, cfg.lane_centres_m, rng));
    PlanResult r, rb;
    double cpu = 0, cpu_b = 0;
    auto run_a = [&] {
      const double cpu0 = thread_cpu_ms();
      r = planner.plan(ev, tps);
      cpu = thread_cpu_ms() - cpu0;
    };
    auto run_b = [&] {
      const double cpu0 = thread_cpu_ms();
      rb = planner_b->plan(ev, tps);
      cpu_b = thread_cpu_ms() - cpu0;
    };
    if (!ab) {
      run_a();
    } else if (i % 2 == 0) {
      run_a(), run_b();
    } else {
      run_b(), run_a();
    }
    if (ab && i > 0) {
      ms_b.push_back(rb.solve_ms);
      cpus_b.push_back(cpu_b);
      paired_us.push_back(1e3 * (cpu - cpu_b));
      res.ab_mismatches += !(r.u0 == rb.u0);
      planner_b->set_last_applied_input(r.u0);
    }
    if (i > 0) {
      res.deadline_hits += r.deadline_hit;
      if (r.deadline_hit) overshoot_hit.push_back(r.solve_ms - res.budget_ms);
      over_budget += r.solve_ms > res.budget_ms;
    }
    if (i == 0) {
      res.cold_start_ms = r.solve_ms;  // fresh planner: no shifted plan, no multipliers
    } else {
      ms.push_back(r.solve_ms);
      cpus.push_back(cpu);
      its.push_back(r.iterations_total);
      guesses.push_back(r.guesses_solved);
      rows.push_back(r.constraint_rows);
      res.statuses[to_string(r.status)]++;
      res.degraded_other += degraded_for_another_reason(r);
    }
    if (trace != nullptr)
      std::fprintf(trace, "%d,%d,%d,%d,%.4f,%.4f,%d,%d,%d,%d,%s,%s,\"%s\",%.17g,%.17g,%.17g\n", cs.tps, cs.candidates,
                   cs.horizon, i, r.solve_ms, cpu, r.iterations_total, r.guesses_solved, r.guesses_probed, r.constraint_rows,
                   to_string(r.status), to_string(r.winning_guess), r.reason.c_str(), r.u0(0), r.u0(1), r.cost);
    ev = EgoState{ev.x_m + t * ev.vx_mps + 0.5 * t * t * r.u0(0), ev.vx_mps + t * r.u0(0),
                  ev.y_m + t * ev.vy_mps + 0.5 * t * t * r.u0(1), ev.vy_mps + t * r.u0(1)};
    for (auto& s : sims) {
      tp_step(s, ev, t);
      if (urban) {
        // Crossers re-enter ahead of the EV once they have crossed or the EV has passed them.
        if (s.state(0) < ev.x_m - 10.0 || s.state(2) > 12.0 || s.state(2) < -5.0) s = spawn_urban(s.id, ev.x_m + 30.0 + 20.0 * uni(rng));
      } else if (s.state(0) < ev.x_m - 80.0) {
        s = spawn_highway(s.id, ev.x_m + 90.0 + 30.0 * uni(rng));
        if (cs.tps == 2) s.lane_y = (s.id == 1) ? 1.75 : 8.75, s.state(2) = s.lane_y, s.speed = s.id == 1 ? 20.0 : 27.0, s.state(1) = s.speed;
      } else if (s.state(0) > ev.x_m + 140.0) {
        s = spawn_highway(s.id, ev.x_m - 70.0 - 10.0 * uni(rng));
      }
    }
  }
  res.steps = steps;
  res.solve_ms_b = summarize(ms_b);
  res.cpu_ms_b = summarize(cpus_b);
  res.ab_paired_median_us = quantile(paired_us, 0.5);
  res.overshoot_hit_ms = summarize(overshoot_hit);
  res.over_budget_fraction = static_cast<double>(over_budget) / std::max(1, steps);
  res.solve_ms = summarize(ms);
  res.cpu_ms = summarize(cpus);
  res.iterations_median = quantile(its, 0.5);
  res.guesses_median = quantile(guesses, 0.5);
  res.rows_median = quantile(rows, 0.5);
  res.ev_distance_m = ev.x_m - x0;
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_planner: SMPC planner solve time per control step"};
  std::string json_path, formulation = "automatic", size_law = "confidence_region", only;
  int steps = 500;
  unsigned seed = 1;
  double screening = std::numeric_limits<double>::infinity();
  bool no_prune = false;
  app.add_option("--json", json_path, "write the figures to this JSON file");
  app.add_option("--steps", steps, "closed-loop steps per case (>= 500 for the reported figures)")->check(CLI::PositiveNumber);
  app.add_option("--formulation", formulation, "automatic | single | multiple")
      ->check(CLI::IsMember({"automatic", "single", "multiple"}));
  app.add_option("--size-law", size_law, "confidence_region | linearized_gaussian")
      ->check(CLI::IsMember({"confidence_region", "linearized_gaussian"}));
  app.add_option("--screening", screening, "PlannerConfig::guess_screening_factor (default: solve every guess)");
  app.add_option("--seed", seed, "seed of the traffic and belief jitter");
  app.add_option("--only", only, "run only the case named TPSxCANDxN, e.g. 2x2x8");
  app.add_flag("--no-prune", no_prune, "keep collision rows the EV cannot reach");
  std::string trace_path;
  app.add_option("--trace", trace_path, "write one CSV line per step to this file");
  std::string multistart = "probe";
  double probe_improvement = PlannerConfig{}.probe_improvement;
  app.add_option("--probe-improvement", probe_improvement, "PlannerConfig::probe_improvement");
  app.add_option("--multistart", multistart, "probe (probe_then_ipopt) | every (ipopt_every_guess)")
      ->check(CLI::IsMember({"probe", "every"}));
  std::string linear_solver = to_string(PlannerConfig{}.linear_solver);
  double budget_ms = PlannerConfig{}.step_time_budget_s * 1e3, max_cpu_ms = PlannerConfig{}.max_cpu_time_s * 1e3;
  app.add_option("--budget-ms", budget_ms, "PlannerConfig::step_time_budget_s [ms]")->check(CLI::PositiveNumber);
  app.add_option("--max-cpu-ms", max_cpu_ms, "PlannerConfig::max_cpu_time_s [ms]")->check(CLI::PositiveNumber);
  std::string deadline_in_solver = "on";
  app.add_option("--deadline-in-solver", deadline_in_solver, "on | off (PlannerConfig::deadline_in_solver)")
      ->check(CLI::IsMember({"on", "off"}));
  bool ab_deadline = false;
  app.add_flag("--ab-deadline", ab_deadline,
               "also run a planner with deadline_in_solver flipped on the same steps (row B)");
  app.add_option("--linear-solver", linear_solver, "mumps | eigen_ldlt | automatic (PlannerConfig::linear_solver)")
      ->check(CLI::IsMember({"mumps", "eigen_ldlt", "automatic"}));
  CLI11_PARSE(app, argc, argv);

  PlannerConfig base;
  base.formulation = formulation == "single"     ? Formulation::single_shooting
                     : formulation == "multiple" ? Formulation::multiple_shooting
                                                 : Formulation::automatic;
  base.size_law = size_law == "confidence_region" ? SizeLaw::confidence_region : SizeLaw::linearized_gaussian;
  base.guess_screening_factor = screening;
  base.prune_unreachable = !no_prune;
  base.probe_improvement = probe_improvement;
  base.multistart = multistart == "probe" ? MultistartMode::probe_then_ipopt : MultistartMode::ipopt_every_guess;
  base.linear_solver = parse_linear_solver(linear_solver).value();
  base.step_time_budget_s = budget_ms * 1e-3;
  base.max_cpu_time_s = max_cpu_ms * 1e-3;
  base.deadline_in_solver = deadline_in_solver == "on";

  const std::vector<Case> cases = {{2, 2, 8}, {3, 3, 8}, {10, 3, 8}, {20, 3, 8}, {2, 2, 20}, {3, 3, 20}, {10, 3, 20}, {20, 3, 20},
                                   {2, 2, 25}, {20, 3, 25}};
  std::printf("bench_planner: formulation=%s size_law=%s multistart=%s linear_solver=%s steps=%d prune=%s screening=%g "
              "budget_ms=%g max_cpu_ms=%g deadline_in_solver=%s%s\n",
              formulation.c_str(), size_law.c_str(), to_string(base.multistart), to_string(base.linear_solver), steps,
              no_prune ? "no" : "yes", screening, budget_ms, max_cpu_ms, deadline_in_solver.c_str(),
              ab_deadline ? " (A/B: row B flipped)" : "");
  std::printf("%-4s %-4s %-3s %5s | %9s %9s %9s | %8s %8s | %5s %7s %4s | %8s | %7s | %-10s | %s\n", "TPs", "cand", "N", "steps",
              "median_ms", "p99_ms", "max_ms", "cpu_med", "cpu_p99", "iters", "solves", "rows", "cold_ms", "ev_m",
              "solver", "statuses");
  std::FILE* trace = trace_path.empty() ? nullptr : std::fopen(trace_path.c_str(), "w");
  if (trace != nullptr) std::fprintf(trace, "tps,candidates,horizon,step,solve_ms,cpu_ms,iterations,solves,probed,rows,status,winner,reason,u0_ax,u0_ay,cost\n");
  nlohmann::json j;
  j["machine"] = {{"cpu", machine_name()}, {"nproc", std::thread::hardware_concurrency()}};
  j["config"] = {{"formulation", formulation}, {"size_law", size_law}, {"multistart", to_string(base.multistart)},
                 {"linear_solver", to_string(base.linear_solver)},
                 {"steps", steps}, {"seed", seed}, {"prune_unreachable", !no_prune},
                 {"guess_screening_factor", std::isfinite(screening) ? nlohmann::json(screening) : nlohmann::json("inf")}};
  j["cases"] = nlohmann::json::array();
  for (const Case& cs : cases) {
    const std::string name = std::to_string(cs.tps) + "x" + std::to_string(cs.candidates) + "x" + std::to_string(cs.horizon);
    if (!only.empty() && only != name) continue;
    const CaseResult r = run_case(cs, steps, base, seed, trace, ab_deadline);
    std::string st;
    for (const auto& [k, v] : r.statuses) st += k + ":" + std::to_string(v) + " ";
    std::printf("%-4d %-4d %-3d %5d | %9.3f %9.3f %9.3f | %8.3f %8.3f | %5.0f %7.0f %4.0f | %8.3f | %7.1f | %-10s | %s\n",
                cs.tps, cs.candidates, cs.horizon, r.steps, r.solve_ms.median, r.solve_ms.p99, r.solve_ms.max,
                r.cpu_ms.median, r.cpu_ms.p99, r.iterations_median, r.guesses_median, r.rows_median, r.cold_start_ms,
                r.ev_distance_m, r.linear_solver.c_str(), st.c_str());
    if (r.ab)
      std::printf("  B deadline_in_solver=%-3s  | %9.3f %9.3f %9.3f | %8.3f %8.3f | commands differing: %d of %d steps; paired CPU A-B median %+.1f us\n",
                  base.deadline_in_solver ? "off" : "on", r.solve_ms_b.median, r.solve_ms_b.p99, r.solve_ms_b.max,
                  r.cpu_ms_b.median, r.cpu_ms_b.p99, r.ab_mismatches, r.steps, r.ab_paired_median_us);
    std::printf("  degraded for another reason than a constraint that cannot be met: %d of %d steps (%.1f%%)\n",
                r.degraded_other, r.steps, 100.0 * r.degraded_other / std::max(1, r.steps));
    std::printf("  budget %.3f ms: %d deadline hits, %.1f%% of steps over budget, overshoot of hit steps median %.3f p99 %.3f "
                "max %.3f ms\n",
                r.budget_ms, r.deadline_hits, 100.0 * r.over_budget_fraction, r.overshoot_hit_ms.median,
                r.overshoot_hit_ms.p99, r.overshoot_hit_ms.max);
    std::fflush(stdout);
    j["cases"].push_back({{"tps", cs.tps},
                          {"candidates", cs.candidates},
                          {"horizon", cs.horizon},
                          {"steps", r.steps},
                          {"solve_ms", {{"median", r.solve_ms.median}, {"p99", r.solve_ms.p99}, {"max", r.solve_ms.max}}},
                          {"cpu_ms", {{"median", r.cpu_ms.median}, {"p99", r.cpu_ms.p99}, {"max", r.cpu_ms.max}}},
                          {"iterations_median", r.iterations_median},
                          {"guesses_median", r.guesses_median},
                          {"constraint_rows_median", r.rows_median},
                          {"cold_start_ms", r.cold_start_ms},
                          {"statuses", r.statuses},
                          {"degraded_other_than_constraint", r.degraded_other},
                          {"ev_distance_m", r.ev_distance_m},
                          {"linear_solver", r.linear_solver},
                          {"budget_ms", r.budget_ms},
                          {"deadline_hits", r.deadline_hits},
                          {"over_budget_fraction", r.over_budget_fraction},
                          {"overshoot_hit_ms", {{"median", r.overshoot_hit_ms.median}, {"p99", r.overshoot_hit_ms.p99},
                                                {"max", r.overshoot_hit_ms.max}}}});
    if (r.ab)
      j["cases"].back()["b_flipped_deadline_in_solver"] = {
          {"solve_ms", {{"median", r.solve_ms_b.median}, {"p99", r.solve_ms_b.p99}, {"max", r.solve_ms_b.max}}},
          {"cpu_ms", {{"median", r.cpu_ms_b.median}, {"p99", r.cpu_ms_b.p99}, {"max", r.cpu_ms_b.max}}},
          {"commands_differing", r.ab_mismatches},
          {"paired_cpu_a_minus_b_median_us", r.ab_paired_median_us}};
  }
  if (trace != nullptr) std::fclose(trace);
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}
