#include "bftsmpc/scenario/run_spec.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include "bftsmpc/belief/frame.hpp"
#include "bftsmpc/scenario/pipeline.hpp"

namespace bftsmpc::scenario {

const char* to_string(RunMode mode) { return mode == RunMode::lockstep ? "lockstep" : "realtime"; }

Result<RunMode> parse_run_mode(const std::string& name) {
  if (name == "lockstep") return RunMode::lockstep;
  if (name == "realtime") return RunMode::realtime;
  return make_error("unknown run mode '" + name + "' (valid: lockstep, realtime)");
}

RunSpec make_run_spec(const Scenario& sc, belief::RiskMethod method, SizeLaw size_law, std::uint64_t seed,
                      RunMode mode, std::uint32_t run_id) {
  RunSpec s;
  s.run_id = run_id;
  s.scenario = sc.name;
  s.mode = mode;
  s.seed = seed;
  s.total_steps = sc.simulation.steps;
  s.step_s = sc.simulation.step_s;
  for (const auto& tp : sc.tps) {
    RunTp t;
    t.name = tp.id;
    t.type = to_planner(tp.type);
    t.length_m = tp.length_m;
    t.width_m = tp.width_m;
    for (const auto& c : tp.candidates) t.candidates.push_back(c.name);
    s.tps.push_back(std::move(t));
  }
  for (const auto& src : sc.evidence) {
    SourceModel m;
    m.name = src.name;
    m.kind = src.kind;
    if (src.kind == EvidenceKind::scripted) {
      for (const auto& prof : src.profiles) m.tps.push_back(prof.tp);
    } else {
      m.tps = src.tps;
    }
    m.likelihood_std_m = src.likelihood_std_m;
    m.discount_rate = src.discount_rate;
    m.perturbation_gain = src.perturbation_gain;
    m.perturbation_window_steps = src.perturbation_window_steps;
    s.sources.push_back(std::move(m));
  }
  s.fusion_time_update = sc.fusion.time_update;
  s.method = method;
  s.risk = risk_params(sc);
  s.planner = planner_config(sc, size_law);
  if (mode == RunMode::lockstep) s.planner = apply_lockstep_limits(s.planner);
  return s;
}

Status validate(const RunSpec& s) {
  std::ostringstream err;
  auto bad = [&err](const std::string& what) { err << (err.tellp() > 0 ? "; " : "") << what; };
  if (s.total_steps < 1) bad("total_steps=" + std::to_string(s.total_steps) + " must be >= 1");
  if (!(std::isfinite(s.step_s) && s.step_s > 0.0)) bad("dt_s=" + std::to_string(s.step_s) + " must be > 0");
  if (s.tps.empty()) bad("no TPs");
  for (std::size_t t = 0; t < s.tps.size(); ++t) {
    const auto& tp = s.tps[t];
    const std::string w = "tps[" + std::to_string(t) + "] '" + tp.name + "': ";
    if (tp.candidates.empty() || tp.candidates.size() > static_cast<std::size_t>(belief::kMaxFrameSize))
      bad(w + std::to_string(tp.candidates.size()) + " candidates, must be 1..16");
    if (std::set<std::string>(tp.candidates.begin(), tp.candidates.end()).size() != tp.candidates.size())
      bad(w + "duplicate candidate names");
    if (!(std::isfinite(tp.length_m) && tp.length_m > 0.0 && std::isfinite(tp.width_m) && tp.width_m > 0.0))
      bad(w + "footprint " + std::to_string(tp.length_m) + " x " + std::to_string(tp.width_m) + " must be > 0");
  }
  std::vector<bool> reported(s.tps.size(), false);
  for (std::size_t i = 0; i < s.sources.size(); ++i) {
    const auto& src = s.sources[i];
    const std::string w = "sources[" + std::to_string(i) + "] '" + src.name + "': ";
    if (src.tps.empty()) bad(w + "reports on no TP");
    std::set<std::size_t> seen;
    for (std::size_t t : src.tps) {
      if (t >= s.tps.size()) {
        bad(w + "tp_id " + std::to_string(t) + " unknown (" + std::to_string(s.tps.size()) + " TPs)");
        continue;
      }
      if (!seen.insert(t).second) bad(w + "tp_id " + std::to_string(t) + " listed twice");
      reported[t] = true;
    }
    if (src.kind == EvidenceKind::measurement) {
      if (!(std::isfinite(src.likelihood_std_m) && src.likelihood_std_m > 0.0))
        bad(w + "likelihood_std_m=" + std::to_string(src.likelihood_std_m) + " must be > 0");
      if (!(src.discount_rate >= 0.0 && src.discount_rate <= 1.0))
        bad(w + "discount_rate=" + std::to_string(src.discount_rate) + " must be in [0, 1]");
      if (!(std::isfinite(src.perturbation_gain) && src.perturbation_gain >= 0.0))
        bad(w + "perturbation_gain=" + std::to_string(src.perturbation_gain) + " must be >= 0");
      if (src.perturbation_window_steps < 1)
        bad(w + "perturbation_window_steps=" + std::to_string(src.perturbation_window_steps) + " must be >= 1");
    }
  }
  for (std::size_t t = 0; t < s.tps.size(); ++t)
    if (!reported[t]) bad("tps[" + std::to_string(t) + "] '" + s.tps[t].name + "': no source reports on it");
  if (auto st = s.risk.validate(); !st) bad("risk: " + st.error().message);
  if (auto st = planner::validate(s.planner); !st) bad(st.error().message);
  if (s.planner.sample_time_s != s.step_s)
    bad("planner sample_time_s=" + std::to_string(s.planner.sample_time_s) + " differs from dt_s=" +
        std::to_string(s.step_s));
  std::set<std::string> ev_ids;
  std::set<std::size_t> ev_tps;
  for (std::size_t i = 0; i < s.evs.size(); ++i) {
    const RunEv& ev = s.evs[i];
    const std::string w = "evs[" + std::to_string(i) + "] '" + ev.id + "': ";
    if (ev.id.empty()) bad(w + "empty id");
    if (!ev_ids.insert(ev.id).second) bad(w + "id listed twice");
    if (ev.tp >= s.tps.size()) bad(w + "tp_id " + std::to_string(ev.tp) + " unknown (" + std::to_string(s.tps.size()) + " TPs)");
    else if (!ev_tps.insert(ev.tp).second) bad(w + "tp_id " + std::to_string(ev.tp) + " taken by another EV");
    if (auto st = planner::validate(ev.planner); !st) bad(w + st.error().message);
    if (!(ev.plan_uncertainty >= 0.0 && ev.plan_uncertainty <= 1.0))
      bad(w + "plan_uncertainty=" + std::to_string(ev.plan_uncertainty) + " must be in [0, 1]");
    if (ev.planner.sample_time_s != s.step_s || ev.planner.horizon_steps != s.planner.horizon_steps)
      bad(w + "planner sample_time_s/horizon_steps differ from the run's");
  }
  if (s.evs.size() == 1) bad("evs: one entry (a single-EV run lists none)");
  if (!s.evs.empty() && s.evs.front().id != kDefaultEvId)
    bad("evs[0]: id '" + s.evs.front().id + "', must be '" + kDefaultEvId + "'");
  if (err.tellp() > 0) return make_error("run spec " + std::to_string(s.run_id) + ": " + err.str());
  return Ok{};
}

planner::PlannerConfig with_problem(planner::PlannerConfig c, const planner::PlannerConfig& p) {
  for_each_problem_field(c, p, [](const char*, auto& to, const auto& from) { to = from; });
  return c;
}

std::vector<std::string> problem_fields_differing(const planner::PlannerConfig& a, const planner::PlannerConfig& b) {
  std::vector<std::string> names;
  for_each_problem_field(a, b, [&names](const char* name, const auto& x, const auto& y) {
    if (!(x == y)) names.emplace_back(name);
  });
  return names;
}

planner::PlannerConfig apply_lockstep_limits(planner::PlannerConfig c) {
  c.max_cpu_time_s = 10.0;
  c.step_time_budget_s = 60.0;
  return c;
}

}  // namespace bftsmpc::scenario
