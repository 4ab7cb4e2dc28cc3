#include "bftsmpc/scenario/runner.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace bftsmpc::scenario {

namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json points(const std::vector<Vec2>& pts) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : pts) a.push_back({p.x, p.y});
  return a;
}

}  // namespace

CostWeights cost_weights(const Scenario& sc) {
  planner::PlannerConfig c = planner_config(sc, sc.planner.size_law);
  CostWeights w;
  w.q = c.q_diag;
  w.r = c.r_diag;
  w.s = c.s_diag;
  w.v_ref_mps = c.v_ref_mps;
  w.y_lane_m = c.lane_centre_y_m;
  return w;
}

void write_record_header(std::ostream& out, const Scenario& sc, const RunOptions& opt) {
  nlohmann::json h;
  h["type"] = "header";
  h["format"] = "bftsmpc-record/1";
  h["scenario"] = sc.name;
  h["description"] = sc.description;
  h["method"] = std::string(belief::to_string(opt.method));
  h["seed"] = opt.seed;
  h["size_law"] = to_string(opt.size_law);
  h["step_s"] = sc.simulation.step_s;
  h["steps"] = sc.simulation.steps;
  h["horizon_steps"] = sc.planner.horizon_steps;
  nlohmann::json lanes = nlohmann::json::array();
  for (const auto& l : sc.road.lanes) lanes.push_back({{"name", l.name}, {"centre_y_m", l.centre_y_m}});
  nlohmann::json markings = nlohmann::json::array();
  for (const auto& m : sc.road.markings) markings.push_back({{"style", m.style}, {"points", points(m.points)}});
  h["road"] = {{"lanes", lanes}, {"markings", markings}};
  if (!sc.road.lanelets.empty()) {
    nlohmann::json lanelets = nlohmann::json::array();
    for (const auto& l : sc.road.lanelets)
      lanelets.push_back({{"id", l.id}, {"left", points(l.left)}, {"right", points(l.right)}});
    h["road"]["lanelets"] = lanelets;
  }
  if (sc.road.map_frame)
    h["road"]["map_frame"] = {{"origin_m", {sc.road.map_frame->origin_m.x, sc.road.map_frame->origin_m.y}},
                              {"heading_rad", sc.road.map_frame->heading_rad}};
  if (!sc.goals.empty()) {
    nlohmann::json goals = nlohmann::json::array();
    for (const auto& g : sc.goals) {
      nlohmann::json polys = nlohmann::json::array(), circles = nlohmann::json::array();
      for (const auto& p : g.polygons) polys.push_back(points(p));
      for (const auto& c : g.circles) circles.push_back({{"centre_m", {c.centre_m.x, c.centre_m.y}}, {"radius_m", c.radius_m}});
      nlohmann::json j = {{"time_s", {g.time_s.lo, g.time_s.hi}}, {"polygons", polys}, {"circles", circles}};
      if (g.speed_mps) j["speed_mps"] = {g.speed_mps->lo, g.speed_mps->hi};
      if (g.heading_rad) j["heading_rad"] = {g.heading_rad->lo, g.heading_rad->hi};
      goals.push_back(j);
    }
    h["goals"] = goals;
  }
  h["ego"] = {{"length_m", sc.ego.length_m},
              {"width_m", sc.ego.width_m},
              {"v_ref_mps", sc.ego.v_ref_mps},
              {"reference_lane_y_m", sc.road.lanes[sc.ego.reference_lane].centre_y_m}};
  nlohmann::json tps = nlohmann::json::array();
  for (const auto& tp : sc.tps) {
    nlohmann::json cands = nlohmann::json::array();
    for (const auto& c : tp.candidates)
      cands.push_back({{"name", c.name}, {"anchor", to_string(c.anchor)}, {"speed_mps", c.speed_mps}, {"path", points(c.path)}});
    tps.push_back({{"id", tp.id}, {"type", to_string(tp.type)}, {"length_m", tp.length_m}, {"width_m", tp.width_m},
                   {"candidates", cands}});
  }
  h["tps"] = tps;
  nlohmann::json sources = nlohmann::json::array();
  for (const auto& s : sc.evidence) sources.push_back({{"name", s.name}, {"kind", to_string(s.kind)}});
  h["evidence_sources"] = sources;
  out << h.dump() << "\n";
}

void write_record_step(std::ostream& out, const Observation& obs, const Decision& d, const StepMetrics& m,
                       const World& world_after) {
  nlohmann::json j;
  j["type"] = "step";
  j["k"] = obs.step;
  j["t_s"] = obs.time_s;
  j["ego"] = {{"x_m", obs.ego.x_m}, {"vx_mps", obs.ego.vx_mps}, {"y_m", obs.ego.y_m}, {"vy_mps", obs.ego.vy_mps}};
  j["command"] = {{"ax_mps2", d.command.ax_mps2}, {"ay_mps2", d.command.ay_mps2}};
  j["status"] = planner::to_string(d.status);
  j["reason"] = d.reason;
  j["solve_ms"] = d.solve_ms;
  j["iterations"] = d.iterations;
  nlohmann::json plan = nlohmann::json::array();
  for (const auto& s : d.plan) plan.push_back({s.x_m, s.y_m});
  j["plan"] = plan;
  nlohmann::json tps = nlohmann::json::array();
  const auto& truth = world_after.tps();
  for (std::size_t i = 0; i < obs.tps.size(); ++i) {
    const auto& o = obs.tps[i];
    nlohmann::json t;
    t["id"] = world_after.scenario().tps[o.tp].id;
    t["measured"] = {{"x_m", o.position_m.x}, {"y_m", o.position_m.y}, {"vx_mps", o.velocity_mps.x}, {"vy_mps", o.velocity_mps.y}};
    const auto& tr = truth[o.tp];
    t["true_next"] = {{"x_m", tr.position_m.x}, {"y_m", tr.position_m.y}, {"vx_mps", tr.velocity_mps.x},
                      {"vy_mps", tr.velocity_mps.y}, {"heading_rad", tr.heading_rad},
                      {"followed", world_after.scenario().tps[o.tp].candidates[tr.followed_candidate].name}};
    nlohmann::json preds = nlohmann::json::array();
    for (const auto& c : o.candidates) {
      nlohmann::json p = nlohmann::json::array();
      for (std::size_t k = 0; k < c.positions_m.size(); ++k)
        p.push_back({c.positions_m[k](0), c.positions_m[k](1), c.position_covariance_m2[k](0, 0),
                     c.position_covariance_m2[k](1, 1)});
      preds.push_back(p);
    }
    t["predictions"] = preds;
    if (i < d.tps.size()) {
      t["opinion"] = {{"masses", d.tps[i].masses}, {"uncertainty", d.tps[i].uncertainty}};
      nlohmann::json risk = nlohmann::json::array();
      for (const auto& r : d.tps[i].risk) risk.push_back({{"beta", r.beta}, {"scale", r.scale}, {"active", r.active}});
      t["risk"] = risk;
    }
    if (i < m.tps.size())
      t["metrics"] = {{"collision", m.tps[i].collision}, {"safety_value", num(m.tps[i].safety_value)},
                      {"distance_m", num(m.tps[i].distance_m)}};
    tps.push_back(t);
  }
  j["tps"] = tps;
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& e : obs.evidence) {
    nlohmann::json x = {{"source", world_after.scenario().evidence[e.source].name},
                        {"tp", world_after.scenario().tps[e.tp].id},
                        {"kind", to_string(e.kind)}};
    if (e.kind == EvidenceKind::scripted) {
      x["masses"] = e.masses;
      x["uncertainty"] = e.uncertainty;
    } else {
      x["candidate_offsets_m"] = e.candidate_offsets_m;
    }
    ev.push_back(x);
  }
  j["evidence"] = ev;
  const EgoState& next = world_after.ego();
  j["ego_next"] = {{"x_m", next.x_m}, {"vx_mps", next.vx_mps}, {"y_m", next.y_m}, {"vy_mps", next.vy_mps}};
  j["metrics"] = {{"stage_cost", m.stage_cost},
                  {"cumulative_cost", m.cumulative_cost},
                  {"collision", m.collision},
                  {"ev_standing", m.ev_standing},
                  {"safety_violation", m.safety_violation},
                  {"min_safety_value", num(m.min_safety_value)},
                  {"min_distance_m", num(m.min_distance_m)}};
  out << j.dump() << "\n";
}

Result<RunSummary> run_scenario(const Scenario& sc, const RunOptions& opt, DecisionPipeline& pipeline,
                                std::ostream* record, const Clock* wall_clock, RunSummary* partial) {
  SteadyClock steady;
  const Clock& clock = wall_clock ? *wall_clock : steady;
  const int64_t t0 = clock.now_ns();
  World world(sc, opt.seed, cost_weights(sc));
  RunSummary s;
  s.scenario = sc.name;
  s.method = std::string(belief::to_string(opt.method));
  s.size_law = to_string(opt.size_law);
  s.seed = opt.seed;
  s.overtake_time_s.assign(sc.tps.size(), -1.0);
  CriticalityAccumulator crit(sc);
  RiskAuditAccumulator audit(planner_config(sc, opt.size_law).beta_cap);
  const CostWeights weights = cost_weights(sc);
  Command last_u;
  auto add_truth = [&](int k) {
    std::vector<Vec2> pos, vel;
    std::vector<double> heading;
    for (const auto& tp : world.tps()) {
      pos.push_back(tp.position_m);
      vel.push_back(tp.velocity_mps);
      heading.push_back(tp.heading_rad);
    }
    crit.add(k * sc.simulation.step_s, world.ego(), pos, vel, heading);
    audit.add_truth(k, pos);
  };
  add_truth(0);
  std::vector<bool> behind(sc.tps.size());
  for (std::size_t t = 0; t < sc.tps.size(); ++t) behind[t] = world.ego().x_m < world.tps()[t].position_m.x;
  if (record) write_record_header(*record, sc, opt);
  GoalMonitor goal(sc.goals, 0.5 * sc.simulation.step_s);
  goal.observe(world.time_s(), world.ego());
  std::vector<double> solve;
  while (!world.done()) {
    Observation obs = world.observe();
    auto d = pipeline.decide(obs);
    if (!d) {
      if (partial) {
        *partial = s;
        partial->metrics = world.metrics().summary();
        partial->solve_ms = summarize(solve);
        partial->wall_s = static_cast<double>(clock.now_ns() - t0) * 1e-9;
      }
      return make_error("step " + std::to_string(obs.step) + ": " + d.error().message);
    }
    std::vector<std::vector<planner::CandidatePrediction>> predictions;
    std::vector<std::vector<belief::CandidateRisk>> risk;
    for (std::size_t i = 0; i < obs.tps.size() && i < d->tps.size(); ++i) {
      predictions.push_back(obs.tps[i].candidates);
      risk.push_back(d->tps[i].risk);
    }
    audit.add_step(obs.step, predictions, risk);
    StepMetrics m = world.step(d->command);
    s.j_terms += stage_cost_terms(weights, world.ego(), d->command, last_u);
    last_u = d->command;
    add_truth(obs.step + 1);
    goal.observe(world.time_s(), world.ego());
    s.goal = goal.outcome();
    solve.push_back(d->solve_ms);
    s.status_counts[planner::to_string(d->status)] += 1;
    if (d->status == planner::PlanStatus::degraded_soft || d->status == planner::PlanStatus::fallback_brake)
      s.degraded_steps += 1;
    for (std::size_t t = 0; t < sc.tps.size(); ++t) {
      if (behind[t] && s.overtake_time_s[t] < 0 && world.ego().x_m > world.tps()[t].position_m.x)
        s.overtake_time_s[t] = m.time_s;
    }
    if (record) write_record_step(*record, obs, d.value(), m, world);
  }
  s.metrics = world.metrics().summary();
  s.solve_ms = summarize(solve);
  s.criticality = crit.result();
  s.risk_audit = audit.result();
  s.wall_s = static_cast<double>(clock.now_ns() - t0) * 1e-9;
  s.goal = goal.outcome();
  if (record) *record << nlohmann::json{{"type", "summary"}, {"summary", to_json(s)}}.dump() << "\n";
  return s;
}

Result<RunSummary> run_in_process(const Scenario& sc, const RunOptions& opt, std::ostream* record) {
  if (!sc.other_egos.vehicles.empty())
    return make_error("scenario '" + sc.name + "' declares " + std::to_string(1 + sc.other_egos.vehicles.size()) +
                      " EVs: run it with run_multi_ev (multi_ev.hpp)");
  auto p = InProcessPipeline::create(make_run_spec(sc, opt.method, opt.size_law, opt.seed, RunMode::lockstep, 0));
  if (!p) return make_error(p.error().message);
  return run_scenario(sc, opt, *p.value(), record);
}

nlohmann::json to_json(const RunSummary& s) {
  nlohmann::json j;
  j["scenario"] = s.scenario;
  j["method"] = s.method;
  j["seed"] = s.seed;
  j["size_law"] = s.size_law;
  j["steps"] = s.metrics.steps;
  j["j_sim"] = num(s.metrics.j_sim);
  j["collisions"] = s.metrics.collisions;
  j["collisions_ev_moving"] = s.metrics.collisions_ev_moving;
  j["collisions_ev_standing"] = s.metrics.collisions_ev_standing;
  j["safety_violations"] = s.metrics.safety_violations;
  j["min_safety_value"] = num(s.metrics.min_safety_value);
  j["min_distance_m"] = num(s.metrics.min_distance_m);
  j["mean_speed_mps"] = num(s.metrics.mean_speed_mps);
  j["progress_m"] = num(s.metrics.progress_m);
  j["min_speed_mps"] = num(s.metrics.min_speed_mps);
  j["tp_collisions"] = s.metrics.tp_collisions;
  j["tp_safety_violations"] = s.metrics.tp_safety_violations;
  j["degraded_steps"] = s.degraded_steps;
  j["solve_ms"] = {{"median", s.solve_ms.median}, {"p99", s.solve_ms.p99}, {"max", s.solve_ms.max}};
  j["wall_s"] = s.wall_s;
  j["status_counts"] = s.status_counts;
  nlohmann::json ot = nlohmann::json::array();
  for (double t : s.overtake_time_s) ot.push_back(t < 0 ? nlohmann::json(nullptr) : nlohmann::json(t));
  j["overtake_time_s"] = ot;
  const CostTerms& c = s.j_terms;
  j["j_terms"] = {{"speed", c.speed}, {"lateral", c.lateral}, {"lateral_speed", c.lateral_speed}, {"input", c.input},
                  {"input_rate", c.input_rate}};
  nlohmann::json ctps = nlohmann::json::array();
  for (std::size_t t = 0; t < s.criticality.tps.size(); ++t) {
    const auto& x = s.criticality.tps[t];
    ctps.push_back({{"min_ttc_s", num(x.min_ttc_s)}, {"max_drac_mps2", num(x.max_drac_mps2)}, {"pet_s", num(x.pet_s)}});
  }
  j["criticality"] = {{"min_ttc_s", num(s.criticality.min_ttc_s)},
                      {"max_drac_mps2", num(s.criticality.max_drac_mps2)},
                      {"min_pet_s", num(s.criticality.min_pet_s)},
                      {"tps", ctps}};
  nlohmann::json audit = nlohmann::json::array();
  for (const auto& b : s.risk_audit)
    audit.push_back({{"beta_lo", b.beta_lo}, {"beta_hi", b.beta_hi}, {"constraints", b.constraints},
                     {"outside", b.outside}, {"sum_allotted_outside", b.sum_allotted_outside},
                     {"sum_scale", b.sum_scale}});
  j["risk_audit"] = audit;
  if (s.goal)
    j["goal"] = {{"reached", s.goal->reached},
                 {"time_s", s.goal->reached ? nlohmann::json(s.goal->time_s) : nlohmann::json(nullptr)},
                 {"x_m", s.goal->position_m.x},
                 {"y_m", s.goal->position_m.y},
                 {"speed_mps", s.goal->speed_mps}};
  return j;
}

Result<RunSummary> summary_from_json(const nlohmann::json& j) {
  try {
    auto d = [&](const char* k, double null_value) {
      const auto& v = j.at(k);
      return v.is_null() ? null_value : v.get<double>();
    };
    const double inf = std::numeric_limits<double>::infinity();
    RunSummary s;
    s.scenario = j.at("scenario").get<std::string>();
    s.method = j.at("method").get<std::string>();
    s.size_law = j.at("size_law").get<std::string>();
    s.seed = j.at("seed").get<std::uint64_t>();
    s.metrics.steps = j.at("steps").get<int>();
    s.metrics.j_sim = d("j_sim", inf);
    s.metrics.collisions = j.at("collisions").get<int>();
    s.metrics.collisions_ev_moving = j.at("collisions_ev_moving").get<int>();
    s.metrics.collisions_ev_standing = j.at("collisions_ev_standing").get<int>();
    s.metrics.safety_violations = j.at("safety_violations").get<int>();
    s.metrics.min_safety_value = d("min_safety_value", inf);
    s.metrics.min_distance_m = d("min_distance_m", inf);
    s.metrics.mean_speed_mps = d("mean_speed_mps", 0.0);
    s.metrics.progress_m = d("progress_m", 0.0);
    s.metrics.min_speed_mps = d("min_speed_mps", inf);
    s.metrics.tp_collisions = j.at("tp_collisions").get<std::vector<int>>();
    s.metrics.tp_safety_violations = j.at("tp_safety_violations").get<std::vector<int>>();
    s.degraded_steps = j.at("degraded_steps").get<int>();
    s.solve_ms.median = j.at("solve_ms").at("median").get<double>();
    s.solve_ms.p99 = j.at("solve_ms").at("p99").get<double>();
    s.solve_ms.max = j.at("solve_ms").at("max").get<double>();
    s.wall_s = j.at("wall_s").get<double>();
    s.status_counts = j.at("status_counts").get<std::map<std::string, int>>();
    for (const auto& t : j.at("overtake_time_s")) s.overtake_time_s.push_back(t.is_null() ? -1.0 : t.get<double>());
    const auto& jt = j.at("j_terms");
    s.j_terms = {jt.at("speed").get<double>(), jt.at("lateral").get<double>(), jt.at("lateral_speed").get<double>(),
                 jt.at("input").get<double>(), jt.at("input_rate").get<double>()};
    auto inf_or = [&](const nlohmann::json& v) { return v.is_null() ? inf : v.get<double>(); };
    const auto& jc = j.at("criticality");
    s.criticality.min_ttc_s = inf_or(jc.at("min_ttc_s"));
    s.criticality.max_drac_mps2 = inf_or(jc.at("max_drac_mps2"));
    s.criticality.min_pet_s = inf_or(jc.at("min_pet_s"));
    for (const auto& t : jc.at("tps"))
      s.criticality.tps.push_back({inf_or(t.at("min_ttc_s")), inf_or(t.at("max_drac_mps2")), inf_or(t.at("pet_s"))});
    const auto& ja = j.at("risk_audit");
    if (ja.size() != s.risk_audit.size())
      return make_error("run summary: risk_audit has " + std::to_string(ja.size()) + " bins, expected " +
                        std::to_string(s.risk_audit.size()));
    for (std::size_t b = 0; b < ja.size(); ++b) {
      auto& x = s.risk_audit[b];
      x.beta_lo = ja[b].at("beta_lo").get<double>();
      x.beta_hi = ja[b].at("beta_hi").get<double>();
      x.constraints = ja[b].at("constraints").get<long>();
      x.outside = ja[b].at("outside").get<long>();
      x.sum_allotted_outside = ja[b].at("sum_allotted_outside").get<double>();
      x.sum_scale = ja[b].at("sum_scale").get<double>();
    }
    if (j.contains("goal")) {
      const auto& g = j.at("goal");
      GoalOutcome o;
      o.reached = g.at("reached").get<bool>();
      o.time_s = g.at("time_s").is_null() ? -1.0 : g.at("time_s").get<double>();
      o.position_m = {g.at("x_m").get<double>(), g.at("y_m").get<double>()};
      o.speed_mps = g.at("speed_mps").get<double>();
      s.goal = o;
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    return make_error(std::string("run summary: ") + e.what());
  }
}

std::string comparison_table(const std::vector<RunSummary>& runs) {
  std::ostringstream os;
  char line[512];
  std::snprintf(line, sizeof line, "%-22s %10s %6s %6s %6s %6s %8s %8s %8s %9s %5s %8s %8s\n", "method", "J_sim",
                "coll", "c_mov", "c_std", "viol", "min_h", "min_d_m", "v_mean", "progress", "degr", "solve_md", "solve_mx");
  os << line;
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::snprintf(line, sizeof line, "%-22s %10.1f %6d %6d %6d %6d %8.3f %8.2f %8.2f %9.1f %5d %8.2f %8.2f\n",
                  r.method.c_str(), m.j_sim, m.collisions, m.collisions_ev_moving, m.collisions_ev_standing,
                  m.safety_violations, m.min_safety_value, m.min_distance_m, m.mean_speed_mps,
                  m.progress_m, r.degraded_steps, r.solve_ms.median, r.solve_ms.max);
    os << line;
  }
  for (const auto& r : runs)
    if (r.goal) os << "goal " << r.method << ": " << describe_goal(*r.goal) << "\n";
  return os.str();
}

std::string describe_goal(const GoalOutcome& g) {
  char line[256];
  if (g.reached)
    std::snprintf(line, sizeof line, "reached at t = %.1f s, (%.1f, %.1f) m, %.2f m/s", g.time_s, g.position_m.x,
                  g.position_m.y, g.speed_mps);
  else
    std::snprintf(line, sizeof line, "not reached (at the end: (%.1f, %.1f) m, %.2f m/s)", g.position_m.x, g.position_m.y,
                  g.speed_mps);
  return line;
}

}  // namespace bftsmpc::scenario
