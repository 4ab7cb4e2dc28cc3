#include "bftsmpc/scenario/campaign.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "bftsmpc/scenario/campaign_stats.hpp"
#include "bftsmpc/scenario/campaign_workers.hpp"
#include "bftsmpc/scenario/claims.hpp"

namespace fs = std::filesystem;

namespace bftsmpc::scenario {

namespace {

using nlohmann::json;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json ci(const Interval& i) { return json::array({num(i.lo), num(i.hi)}); }

/// FNV-1a 64 of a text, hex: a content hash that is the same on every build.
std::string content_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string varied_file(const std::string& dir, const std::string& name, std::uint64_t seed) {
  return (fs::path(dir) / "scenarios" / (name + "-seed" + std::to_string(seed) + ".yaml")).string();
}

/// The first difference between two manifests, as "key: was X, now Y".
std::string manifest_difference(const json& was, const json& now) {
  for (auto it = now.begin(); it != now.end(); ++it)
    if (!was.contains(it.key()) || was.at(it.key()) != it.value())
      return it.key() + ": was " + (was.contains(it.key()) ? was.at(it.key()).dump() : "absent") + ", now " +
             it.value().dump();
  for (auto it = was.begin(); it != was.end(); ++it)
    if (!now.contains(it.key())) return it.key() + ": was " + it.value().dump() + ", now absent";
  return "";
}

Status write_file(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) return make_error(tmp.string() + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return make_error(path.string() + ": cannot write: " + ec.message());
  return Ok{};
}

/// Reads runs.jsonl; a last line without its newline (a write cut short) is cut off the file.
Result<std::vector<RunSummary>> read_runs(const fs::path& path) {
  std::vector<RunSummary> out;
  if (!fs::exists(path)) return out;
  std::string text = read_text(path.string());
  const std::size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (complete < text.size()) {
    std::error_code ec;
    fs::resize_file(path, complete, ec);
    if (ec) return make_error(path.string() + ": cannot cut off a torn last line: " + ec.message());
    text.resize(complete);
  }
  std::istringstream lines(text);
  int n = 0;
  for (std::string line; std::getline(lines, line);) {
    ++n;
    if (line.empty()) continue;
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) return make_error(path.string() + ":" + std::to_string(n) + ": not JSON");
    auto s = summary_from_json(j);
    if (!s) return make_error(path.string() + ":" + std::to_string(n) + ": " + s.error().message);
    out.push_back(s.value());
  }
  return out;
}

json rate(long k, long n) {
  return {{"value", n > 0 ? static_cast<double>(k) / static_cast<double>(n) : 0.0}, {"ci95", ci(wilson_ci95(k, n))},
          {"runs_with", k}};
}

json spread(const std::vector<double>& all, bool low_is_critical) {
  std::vector<double> xs;
  for (double x : all)
    if (std::isfinite(x)) xs.push_back(x);
  json j = {{"runs_finite", xs.size()}, {"median", xs.empty() ? json(nullptr) : json(median(xs))}};
  if (xs.empty()) return j;
  if (low_is_critical) {
    j["p05"] = quantile_of(xs, 0.05);
    j["min"] = *std::min_element(xs.begin(), xs.end());
  } else {
    j["p95"] = quantile_of(xs, 0.95);
    j["max"] = *std::max_element(xs.begin(), xs.end());
  }
  return j;
}

json mean_ci(const std::vector<double>& xs) {
  return {{"mean", mean(xs)}, {"median", median(xs)}, {"ci95", ci(bootstrap_mean_ci95(xs))}};
}

json criticality(const std::vector<const RunSummary*>& rs) {
  std::vector<double> ttc, drac, pet;
  std::size_t n_tp = 0;
  for (const auto* r : rs) {
    ttc.push_back(r->criticality.min_ttc_s);
    drac.push_back(r->criticality.max_drac_mps2);
    pet.push_back(r->criticality.min_pet_s);
    n_tp = std::max(n_tp, r->criticality.tps.size());
  }
  json tps = json::array();
  for (std::size_t t = 0; t < n_tp; ++t) {
    std::vector<double> a, b, c;
    for (const auto* r : rs)
      if (t < r->criticality.tps.size()) {
        a.push_back(r->criticality.tps[t].min_ttc_s);
        b.push_back(r->criticality.tps[t].max_drac_mps2);
        c.push_back(r->criticality.tps[t].pet_s);
      }
    tps.push_back({{"min_ttc_s", spread(a, true)}, {"max_drac_mps2", spread(b, false)}, {"pet_s", spread(c, true)}});
  }
  long ttc_below_1 = 0;
  for (double x : ttc) ttc_below_1 += x < 1.0 ? 1 : 0;
  return {{"min_ttc_s", spread(ttc, true)},
          {"max_drac_mps2", spread(drac, false)},
          {"min_pet_s", spread(pet, true)},
          {"ttc_below_1s_rate", rate(ttc_below_1, static_cast<long>(rs.size()))},
          {"tps", tps}};
}

json risk_audit(const std::vector<const RunSummary*>& rs) {
  RiskAudit a = empty_risk_audit();
  for (const auto* r : rs) merge(a, r->risk_audit);
  json out = json::array();
  for (const auto& b : a) {
    const double n = static_cast<double>(b.constraints);
    out.push_back({{"beta_lo", b.beta_lo},
                   {"beta_hi", b.beta_hi},
                   {"constraints", b.constraints},
                   {"outside", b.outside},
                   {"allotted_outside", b.constraints ? json(b.sum_allotted_outside / n) : json(nullptr)},
                   {"observed_outside", b.constraints ? json(static_cast<double>(b.outside) / n) : json(nullptr)},
                   {"ci95", ci(wilson_ci95(b.outside, b.constraints))},
                   {"mean_scale", b.constraints ? json(b.sum_scale / n) : json(nullptr)}});
  }
  return out;
}

json j_terms(const std::vector<const RunSummary*>& rs) {
  std::map<std::string, std::vector<double>> t;
  for (const auto* r : rs) {
    t["speed"].push_back(r->j_terms.speed);
    t["lateral"].push_back(r->j_terms.lateral);
    t["lateral_speed"].push_back(r->j_terms.lateral_speed);
    t["input"].push_back(r->j_terms.input);
    t["input_rate"].push_back(r->j_terms.input_rate);
  }
  json j;
  for (const auto& [k, v] : t) j[k] = {{"mean", mean(v)}, {"ci95", ci(bootstrap_mean_ci95(v))}};
  return j;
}

/// Per seed, the value of `f` for this method minus that for `other`, over the seeds both ran.
json paired(const std::map<std::uint64_t, const RunSummary*>& mine, const std::map<std::uint64_t, const RunSummary*>& other,
            const std::function<double(const RunSummary&)>& f) {
  std::vector<double> d;
  for (const auto& [seed, r] : mine)
    if (auto it = other.find(seed); it != other.end()) d.push_back(f(*r) - f(*it->second));
  return {{"mean_diff", mean(d)}, {"ci95", ci(bootstrap_mean_ci95(d))}, {"pairs", d.size()}};
}

json method_stats(const std::string& method, const std::vector<const RunSummary*>& rs,
                  const std::map<std::string, std::map<std::uint64_t, const RunSummary*>>& by_method) {
  std::vector<double> j, speed, solve_med, solve_p99, degraded;
  long coll = 0, viol = 0, moving = 0, standing = 0, moving_steps = 0, standing_steps = 0, degraded_runs = 0;
  double solve_max = 0.0;
  for (const auto* r : rs) {
    j.push_back(r->metrics.j_sim);
    speed.push_back(r->metrics.mean_speed_mps);
    solve_med.push_back(r->solve_ms.median);
    solve_p99.push_back(r->solve_ms.p99);
    solve_max = std::max(solve_max, r->solve_ms.max);
    degraded.push_back(r->degraded_steps);
    degraded_runs += r->degraded_steps > 0 ? 1 : 0;
    coll += r->metrics.collisions > 0 ? 1 : 0;
    viol += r->metrics.safety_violations > 0 ? 1 : 0;
    moving += r->metrics.collisions_ev_moving > 0 ? 1 : 0;
    standing += r->metrics.collisions_ev_standing > 0 ? 1 : 0;
    moving_steps += r->metrics.collisions_ev_moving;
    standing_steps += r->metrics.collisions_ev_standing;
  }
  const long n = static_cast<long>(rs.size());
  json pv = json::object();
  const auto& mine = by_method.at(method);
  for (const auto& [other, theirs] : by_method)
    if (other != method) pv[other] = paired(mine, theirs, [](const RunSummary& r) { return r.metrics.j_sim; });
  double deg_total = 0.0;
  for (double d : degraded) deg_total += d;
  return {{"method", method},
          {"runs", n},
          {"j_sim", mean_ci(j)},
          {"collision_rate", rate(coll, n)},
          {"violation_rate", rate(viol, n)},
          {"paired_vs", pv},
          {"criticality", criticality(rs)},
          {"risk_audit", risk_audit(rs)},
          {"solve_ms", {{"median", median(solve_med)}, {"p99", quantile_of(solve_p99, 0.99)}, {"max", solve_max}}},
          {"degraded_steps", {{"mean", mean(degraded)}, {"total", deg_total}, {"runs_with", degraded_runs}}},
          {"collisions_ev_moving", {{"rate", rate(moving, n)}, {"steps", moving_steps}}},
          {"collisions_ev_standing", {{"rate", rate(standing, n)}, {"steps", standing_steps}}},
          {"mean_speed_mps", mean_ci(speed)},
          {"j_terms", j_terms(rs)}};
}

json claim_stats(const std::string& name, const std::map<std::uint64_t, std::map<std::string, RunSummary>>& by_seed) {
  struct Tally {
    bool asserted = false;
    long holds = 0, of = 0;
    std::string margin_text;
    std::vector<double> margins;
  };
  std::vector<std::string> order;
  std::map<std::string, Tally> t;
  for (const auto& [seed, by_method] : by_seed) {
    for (const ClaimResult& c : evaluate_claims(name, by_method)) {
      if (!t.count(c.name)) order.push_back(c.name);
      Tally& x = t[c.name];
      x.asserted = c.asserted_by_issue;
      x.holds += c.holds ? 1 : 0;
      x.of += 1;
      x.margin_text = c.margin_text;
      if (std::isfinite(c.margin)) x.margins.push_back(c.margin);
    }
  }
  json out = json::array();
  for (const auto& n : order) {
    const Tally& x = t[n];
    json c = {{"claim", n}, {"asserted", x.asserted}, {"holds", x.holds}, {"of", x.of},
              {"rate", x.of ? static_cast<double>(x.holds) / static_cast<double>(x.of) : 0.0},
              {"ci95", ci(wilson_ci95(x.holds, x.of))}};
    if (!x.margin_text.empty())
      c["margin"] = {{"what", x.margin_text}, {"mean", mean(x.margins)}, {"ci95", ci(bootstrap_mean_ci95(x.margins))},
                     {"runs", x.margins.size()}};
    out.push_back(c);
  }
  return out;
}

std::string fmt(const json& v, int prec) {
  if (!v.is_number()) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v.get<double>());
  return b;
}

std::string fmt_ci(const json& c, int prec) { return "[" + fmt(c[0], prec) + ", " + fmt(c[1], prec) + "]"; }

}  // namespace

std::string CampaignRun::key() const {
  return scenario + "/" + to_string(size_law) + "/" + std::to_string(seed) + "/" + std::string(belief::to_string(method));
}

nlohmann::json CampaignRun::request() const {
  return {{"scenario_file", scenario_file}, {"method", std::string(belief::to_string(method))}, {"seed", seed},
          {"size_law", to_string(size_law)}};
}

std::string run_key(const RunSummary& s) {
  return s.scenario + "/" + s.size_law + "/" + std::to_string(s.seed) + "/" + s.method;
}

nlohmann::json campaign_manifest(const CampaignSpec& spec) {
  json sc = json::array();
  for (const auto& s : spec.scenarios) {
    json laws = json::array();
    for (auto l : s.size_laws) laws.push_back(to_string(l));
    sc.push_back({{"scenario", s.name}, {"file", s.path}, {"content_hash", content_hash(s.text)}, {"size_laws", laws},
                  {"vary_file", s.vary ? json(s.vary->file) : json(nullptr)},
                  {"vary_hash", s.vary ? json(content_hash(s.vary_text)) : json(nullptr)}});
  }
  json methods = json::array();
  for (auto m : spec.methods) methods.push_back(std::string(belief::to_string(m)));
  return {{"format", "bftsmpc-campaign/1"}, {"scenarios", sc}, {"first_seed", spec.first_seed}, {"seeds", spec.seeds},
          {"methods", methods}};
}

Result<CampaignPlan> prepare_campaign(const CampaignSpec& spec, const std::string& dir) {
  std::error_code ec;
  const fs::path d(dir), manifest_path = fs::path(dir) / "manifest.json";
  const json manifest = campaign_manifest(spec);
  if (fs::exists(manifest_path)) {
    json was = json::parse(read_text(manifest_path.string()), nullptr, false);
    if (was.is_discarded()) return make_error(manifest_path.string() + ": not JSON; remove DIR or choose another --out");
    const std::string diff = manifest_difference(was, manifest);
    if (!diff.empty())
      return make_error(dir + " holds a different campaign (" + diff + "); choose another --out or remove it");
  } else {
    if (fs::exists(d) && !fs::is_directory(d)) return make_error(dir + ": not a directory");
    if (fs::exists(d) && !fs::is_empty(d, ec))
      return make_error(dir + " is not empty and holds no campaign (no manifest.json); choose another --out");
    fs::create_directories(d, ec);
    if (ec) return make_error(dir + ": cannot create: " + ec.message());
    if (auto st = write_file(manifest_path, manifest.dump(2) + "\n"); !st) return make_error(st.error().message);
  }
  CampaignPlan plan;
  for (const auto& s : spec.scenarios) {
    if (s.vary) fs::create_directories(d / "scenarios", ec);
    for (int i = 0; i < spec.seeds; ++i) {
      const std::uint64_t seed = spec.first_seed + static_cast<std::uint64_t>(i);
      std::string file = fs::absolute(s.path).string();
      if (s.vary) {
        auto text = vary_scenario(s.text, *s.vary, seed);
        if (!text) return make_error(text.error().message);
        file = fs::absolute(varied_file(dir, s.name, seed)).string();
        if (auto sc = parse_scenario(text.value(), file); !sc)
          return make_error(s.vary->file + ": the scenario varied for seed " + std::to_string(seed) +
                            " is invalid (narrow the ranges):\n" + sc.error().message);
        if (!fs::exists(file) || read_text(file) != text.value())
          if (auto st = write_file(file, text.value()); !st) return make_error(st.error().message);
      }
      for (SizeLaw law : s.size_laws)
        for (auto m : spec.methods) plan.runs.push_back({s.name, law, seed, m, file});
    }
  }
  auto done = read_runs(d / "runs.jsonl");
  if (!done) return make_error(done.error().message);
  std::set<std::string> keys;
  for (const auto& r : done.value()) keys.insert(run_key(r));
  plan.done = done.value();
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    if (!keys.count(plan.runs[i].key())) plan.pending.push_back(i);
  return plan;
}

nlohmann::json aggregate_campaign(const CampaignSpec& spec, const std::vector<RunSummary>& runs) {
  std::map<std::string, const RunSummary*> by_key;
  for (const auto& r : runs) by_key[run_key(r)] = &r;  // a duplicate line (never written twice) counts once
  json scenarios = json::array();
  for (const auto& s : spec.scenarios)
    for (SizeLaw law : s.size_laws) {
      std::map<std::string, std::map<std::uint64_t, const RunSummary*>> by_method;
      std::map<std::uint64_t, std::map<std::string, RunSummary>> by_seed;
      std::map<std::string, std::vector<const RunSummary*>> list;
      for (auto m : spec.methods) by_method[std::string(belief::to_string(m))];
      for (int i = 0; i < spec.seeds; ++i) {
        const std::uint64_t seed = spec.first_seed + static_cast<std::uint64_t>(i);
        for (auto m : spec.methods) {
          CampaignRun run{s.name, law, seed, m, ""};
          auto it = by_key.find(run.key());
          if (it == by_key.end()) continue;
          by_method[it->second->method][seed] = it->second;
          by_seed[seed][it->second->method] = *it->second;
          list[it->second->method].push_back(it->second);
        }
      }
      json methods = json::array();
      for (auto m : spec.methods) {
        const std::string name(belief::to_string(m));
        methods.push_back(method_stats(name, list[name], by_method));
      }
      scenarios.push_back({{"scenario", s.name},
                           {"size_law", to_string(law)},
                           {"seeds", spec.seeds},
                           {"first_seed", spec.first_seed},
                           {"vary_file", s.vary ? json(s.vary->file) : json(nullptr)},
                           {"methods", methods},
                           {"claims", claim_stats(s.name, by_seed)}});
    }
  return {{"format", "bftsmpc-campaign/1"},
          {"bootstrap", {{"resamples", kBootstrapResamples}, {"seed", kBootstrapSeed}, {"interval", "percentile"}}},
          {"scenarios", scenarios}};
}

std::string campaign_tables(const nlohmann::json& c) {
  std::ostringstream os;
  for (const auto& s : c.at("scenarios")) {
    os << "\n**" << s.at("scenario").get<std::string>() << "**, " << s.at("size_law").get<std::string>() << ", "
       << s.at("seeds").get<int>() << " seeds from " << s.at("first_seed").get<std::uint64_t>()
       << (s.at("vary_file").is_null() ? "" : ", varied") << "\n\n"
       << "| method | runs | J_sim mean [95 % CI] | J_sim median | ΔJ vs IP [95 % CI] | collision rate [95 % CI] | "
          "violation rate [95 % CI] | EV-moving coll. rate | min TTC median (s) | degraded steps/run |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& m : s.at("methods")) {
      const std::string name = m.at("method");
      std::string d = "–";
      if (m.at("paired_vs").contains("inverse_plausibility")) {
        const auto& p = m.at("paired_vs").at("inverse_plausibility");
        d = fmt(p.at("mean_diff"), 1) + " " + fmt_ci(p.at("ci95"), 1);
      }
      os << "| " << name << " | " << m.at("runs") << " | " << fmt(m["j_sim"]["mean"], 1) << " "
         << fmt_ci(m["j_sim"]["ci95"], 1) << " | " << fmt(m["j_sim"]["median"], 1) << " | " << d << " | "
         << fmt(m["collision_rate"]["value"], 3) << " " << fmt_ci(m["collision_rate"]["ci95"], 3) << " | "
         << fmt(m["violation_rate"]["value"], 3) << " " << fmt_ci(m["violation_rate"]["ci95"], 3) << " | "
         << fmt(m["collisions_ev_moving"]["rate"]["value"], 3) << " | "
         << fmt(m["criticality"]["min_ttc_s"]["median"], 2) << " | " << fmt(m["degraded_steps"]["mean"], 2) << " |\n";
    }
    if (!s.at("claims").empty()) {
      os << "\n| claim | asserted | holds in | 95 % CI | deciding difference | mean [95 % CI] |\n|---|---|---|---|---|---|\n";
      for (const auto& cl : s.at("claims")) {
        os << "| " << cl.at("claim").get<std::string>() << " | " << (cl.at("asserted").get<bool>() ? "yes" : "no")
           << " | " << cl.at("holds") << " of " << cl.at("of") << " | " << fmt_ci(cl.at("ci95"), 2) << " | ";
        if (cl.contains("margin"))
          os << cl["margin"]["what"].get<std::string>() << " | " << fmt(cl["margin"]["mean"], 2) << " "
             << fmt_ci(cl["margin"]["ci95"], 2);
        else
          os << "– | –";
        os << " |\n";
      }
    }
  }
  return os.str();
}

namespace {

std::string clock_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = std::lround(s);
  char b[32];
  std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

void report_progress(const CampaignOptions& o, std::size_t done, std::size_t total, std::size_t failed, double elapsed_s,
                     bool last) {
  if (!o.progress || total == 0) return;
  const double frac = static_cast<double>(done) / static_cast<double>(total);
  const double eta = done > 0 ? elapsed_s / static_cast<double>(done) * static_cast<double>(total - done) : NAN;
  char line[256];
  if (o.progress_bar) {
    const int width = 30, fill = static_cast<int>(frac * width);
    std::snprintf(line, sizeof line, "\r[%s%s] %zu/%zu %3.0f%%  %s elapsed, ETA %s%s", std::string(fill, '#').c_str(),
                  std::string(width - fill, '.').c_str(), done, total, 100 * frac, clock_text(elapsed_s).c_str(),
                  clock_text(eta).c_str(), failed ? (", " + std::to_string(failed) + " failed").c_str() : "");
    *o.progress << line << (last ? "\n" : "") << std::flush;
  } else {
    std::snprintf(line, sizeof line, "campaign: %zu/%zu runs (%.0f%%), %s elapsed, ETA %s%s\n", done, total, 100 * frac,
                  clock_text(elapsed_s).c_str(), clock_text(eta).c_str(),
                  failed ? (", " + std::to_string(failed) + " failed").c_str() : "");
    *o.progress << line << std::flush;
  }
}

}  // namespace

Result<CampaignOutcome> run_campaign(const CampaignSpec& spec, const CampaignPlan& plan, const std::string& dir,
                                     const CampaignOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  CampaignOutcome out;
  out.runs = plan.runs.size();
  out.resumed = plan.done.size();
  std::vector<RunSummary> all = plan.done;
  const fs::path runs_path = fs::path(dir) / "runs.jsonl";
  std::ofstream runs(runs_path, std::ios::app | std::ios::binary);
  if (!runs) return make_error(runs_path.string() + ": cannot open for appending");
  std::vector<std::string> requests;
  for (std::size_t i : plan.pending) requests.push_back(plan.runs[i].request().dump());
  const std::size_t total = plan.pending.size();
  const std::size_t step = std::max<std::size_t>(1, total / 20);  // plain lines: every 5 %
  std::string write_error;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  double last_bar = -1.0;
  auto on = [&](const WorkerOutcome& w) {
    const CampaignRun& run = plan.runs[plan.pending[w.request]];
    std::string reason;
    if (!w.ok) {
      reason = w.line;
    } else {
      json j = json::parse(w.line, nullptr, false);
      if (j.is_discarded()) {
        reason = "worker answered with a line that is not JSON";
      } else if (j.contains("error")) {
        reason = j.at("error").get<std::string>();
      } else if (auto s = summary_from_json(j); !s) {
        reason = s.error().message;
      } else if (run_key(s.value()) != run.key()) {
        reason = "worker answered for " + run_key(s.value());
      } else {
        runs << j.dump() << "\n" << std::flush;
        if (!runs && write_error.empty()) write_error = runs_path.string() + ": write failed";
        all.push_back(s.value());
        ++out.ran;
      }
    }
    if (!reason.empty()) {
      ++out.failed;
      out.failures.push_back(run.key() + ": " + reason);
    }
    const std::size_t done = out.ran + out.failed;
    const double e = elapsed();
    if (o.progress_bar ? (e - last_bar >= 0.25 || done == total) : (done % step == 0 || done == total)) {
      report_progress(o, done, total, out.failed, e, done == total);
      last_bar = e;
    }
  };
  if (total > 0) {
    if (o.progress && o.progress_bar) report_progress(o, 0, total, 0, 0.0, false);
    auto r = run_with_workers(o.worker_argv, o.jobs, requests, on, o.stop_requested);
    if (!r) return make_error(r.error().message);
    out.interrupted = r.value() < total;
    if (out.interrupted && o.progress && o.progress_bar) *o.progress << "\n";
  }
  if (!write_error.empty()) return make_error(write_error);
  out.campaign = aggregate_campaign(spec, all);
  if (auto st = write_file(fs::path(dir) / "campaign.json", out.campaign.dump(2) + "\n"); !st)
    return make_error(st.error().message);
  out.wall_s = elapsed();
  return out;
}

namespace {

std::optional<std::int64_t> whole_number(const std::string& s, std::int64_t lo, std::int64_t hi) {
  if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  const long long v = std::stoll(s);
  if (v < lo || v > hi) return std::nullopt;
  return v;
}

}  // namespace

Result<CampaignSpec> make_campaign_spec(const CampaignArgs& a) {
  std::vector<std::string> errors;
  CampaignSpec spec;
  if (auto v = whole_number(a.seeds, 1, 100000))
    spec.seeds = static_cast<int>(*v);
  else
    errors.push_back("--seeds '" + a.seeds + "': expected a whole number in 1..100000");
  if (auto v = whole_number(a.first_seed, 0, std::numeric_limits<std::int64_t>::max()))
    spec.first_seed = static_cast<std::uint64_t>(*v);
  else
    errors.push_back("--first-seed '" + a.first_seed + "': expected a whole number in 0..9223372036854775807");
  if (a.methods.empty()) {
    for (auto m : belief::all_risk_methods()) spec.methods.push_back(m);
  } else {
    for (const auto& m : a.methods) {
      auto r = belief::parse_risk_method(m);
      if (!r)
        errors.push_back("--methods '" + m + "': " + r.error().message);
      else if (std::find(spec.methods.begin(), spec.methods.end(), r.value()) != spec.methods.end())
        errors.push_back("--methods '" + m + "': given twice");
      else
        spec.methods.push_back(r.value());
    }
  }
  std::optional<std::vector<SizeLaw>> laws;
  if (a.size_law == "both") {
    laws = std::vector<SizeLaw>{SizeLaw::confidence_region, SizeLaw::linearized_gaussian};
  } else if (!a.size_law.empty()) {
    if (auto l = parse_size_law(a.size_law))
      laws = std::vector<SizeLaw>{l.value()};
    else
      errors.push_back("--size-law '" + a.size_law + "': " + l.error().message + " (or both)");
  }
  if (a.scenario_files.empty()) errors.push_back("no scenario given");
  for (const auto& path : a.scenario_files) {
    auto sc = load_scenario(path);
    if (!sc) {
      errors.push_back("invalid scenario " + path + ":\n  " + sc.error().message);
      continue;
    }
    for (const auto& other : spec.scenarios)
      if (other.name == sc->name) errors.push_back(path + ": a second scenario named '" + sc->name + "'");
    CampaignScenario cs;
    cs.name = sc->name;
    cs.path = path;
    cs.text = read_text(path);
    cs.size_laws = laws ? *laws : std::vector<SizeLaw>{sc->planner.size_law};
    spec.scenarios.push_back(cs);
  }
  for (const auto& path : a.vary_files) {
    auto v = load_vary_file(path);
    if (!v) {
      errors.push_back("invalid vary file:\n  " + v.error().message);
      continue;
    }
    auto it = std::find_if(spec.scenarios.begin(), spec.scenarios.end(),
                           [&](const CampaignScenario& s) { return s.name == v->scenario; });
    if (it == spec.scenarios.end()) {
      errors.push_back("--vary " + path + ": for scenario '" + v->scenario + "', which is not in the campaign");
    } else if (it->vary) {
      errors.push_back("--vary " + path + ": a second vary file for scenario '" + v->scenario + "'");
    } else {
      it->vary = v.value();
      it->vary_text = read_text(path);
      // Every key must resolve now (a typo is bad input, not a failed run).
      if (auto t = vary_scenario(it->text, *it->vary, spec.first_seed); !t) errors.push_back(t.error().message);
    }
  }
  if (!errors.empty()) {
    std::string all;
    for (const auto& e : errors) all += (all.empty() ? "" : "\n") + e;
    return make_error(all);
  }
  return spec;
}

int campaign_command(const std::string& name, const CampaignSpec& spec, const std::string& dir,
                     const CampaignOptions& options, std::ostream& out, std::ostream& err) {
  auto plan = prepare_campaign(spec, dir);
  if (!plan) {
    err << name << ": " << plan.error().message << "\n";
    return kCampaignExitRefused;
  }
  err << name << ": " << plan->runs.size() << " runs, " << plan->done.size() << " already in " << dir
      << "/runs.jsonl, " << plan->pending.size() << " to run with " << options.jobs << " worker process"
      << (options.jobs == 1 ? "" : "es") << "\n";
  auto r = run_campaign(spec, plan.value(), dir, options);
  if (!r) {
    err << name << ": " << r.error().message << "\n";
    return kCampaignExitFailed;
  }
  for (const auto& f : r->failures) err << name << ": run failed: " << f << "\n";
  out << campaign_tables(r->campaign) << "\n"
      << r->ran << " runs in " << r->wall_s << " s wall (" << r->resumed << " resumed, " << r->failed << " failed); "
      << dir << "/campaign.json, " << dir << "/runs.jsonl\n";
  if (r->interrupted) {
    err << name << ": interrupted; " << r->ran + r->resumed << " of " << r->runs
        << " runs are in runs.jsonl, the same command continues\n";
    return kCampaignExitInterrupted;
  }
  return r->failed > 0 ? kCampaignExitFailed : kCampaignExitOk;
}

Result<std::vector<RunSummary>> read_campaign_runs(const std::string& path) { return read_runs(path); }

Status write_campaign_file(const std::string& path, const std::string& text) { return write_file(path, text); }

int serve_worker_requests(std::istream& in, std::ostream& out) {
  std::map<std::string, Scenario> loaded;
  for (std::string line; std::getline(in, line);) {
    json answer;
    json req = json::parse(line, nullptr, false);
    try {
      if (req.is_discarded()) throw std::runtime_error("request is not JSON");
      const std::string file = req.at("scenario_file").get<std::string>();
      auto m = belief::parse_risk_method(req.at("method").get<std::string>());
      auto law = parse_size_law(req.at("size_law").get<std::string>());
      if (!m) throw std::runtime_error(m.error().message);
      if (!law) throw std::runtime_error(law.error().message);
      auto it = loaded.find(file);
      if (it == loaded.end()) {
        auto sc = load_scenario(file);
        if (!sc) throw std::runtime_error(sc.error().message);
        it = loaded.emplace(file, sc.value()).first;
      }
      auto r = run_in_process(it->second, RunOptions{m.value(), req.at("seed").get<std::uint64_t>(), law.value()}, nullptr);
      answer = r ? to_json(r.value()) : json{{"error", r.error().message}};
    } catch (const std::exception& e) {
      answer = {{"error", std::string("worker: ") + e.what()}};
    }
    out << answer.dump() << "\n" << std::flush;
  }
  return 0;
}

}  // namespace bftsmpc::scenario
