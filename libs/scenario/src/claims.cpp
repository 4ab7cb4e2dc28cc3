#include "bftsmpc/scenario/claims.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

namespace bftsmpc::scenario {

namespace {

constexpr double kNoMargin = std::numeric_limits<double>::quiet_NaN();

std::string str(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

bool safe(const RunSummary& r) { return r.metrics.collisions == 0 && r.metrics.safety_violations == 0; }

std::string safety_detail(const RunSummary& r) {
  return r.method + ": collisions=" + std::to_string(r.metrics.collisions) +
         " violations=" + std::to_string(r.metrics.safety_violations) + " min_h=" + str(r.metrics.min_safety_value);
}

bool overtakes(const RunSummary& r, std::size_t tp) {
  return tp < r.overtake_time_s.size() && r.overtake_time_s[tp] >= 0.0;
}

}  // namespace

std::vector<ClaimResult> evaluate_claims(const std::string& name, const std::map<std::string, RunSummary>& m) {
  std::vector<ClaimResult> out;
  for (const char* k : {"most_likely", "all", "probability", "inverse_plausibility", "tightening"})
    if (!m.count(k)) return out;
  const auto& ml = m.at("most_likely");
  const auto& all = m.at("all");
  const auto& prob = m.at("probability");
  const auto& ip = m.at("inverse_plausibility");
  const auto& ct = m.at("tightening");
  if (name == "highway") {
    out.push_back({"ip_safe", true, safe(ip), safety_detail(ip), kNoMargin, ""});
    out.push_back({"ct_safe", true, safe(ct), safety_detail(ct), kNoMargin, ""});
    double vmin = std::min(ip.metrics.mean_speed_mps, ct.metrics.mean_speed_mps);
    out.push_back({"all_slower", true, all.metrics.mean_speed_mps <= 0.95 * vmin,
                   "v_all=" + str(all.metrics.mean_speed_mps) + " v_ip=" + str(ip.metrics.mean_speed_mps) +
                       " v_ct=" + str(ct.metrics.mean_speed_mps),
                   0.95 * vmin - all.metrics.mean_speed_mps, "0.95 min(v_ip, v_ct) − v_all [m/s]"});
    const double jmax = std::max(ip.metrics.j_sim, ct.metrics.j_sim);
    out.push_back({"all_costlier", true, all.metrics.j_sim > jmax,
                   "J_all=" + str(all.metrics.j_sim) + " J_ip=" + str(ip.metrics.j_sim) + " J_ct=" + str(ct.metrics.j_sim),
                   all.metrics.j_sim - jmax, "J_all − max(J_ip, J_ct)"});
    int v2 = ml.metrics.tp_safety_violations.size() > 1 ? ml.metrics.tp_safety_violations[1] : 0;
    out.push_back({"most_likely_violates_tp2", true, v2 > 0,
                   "most_likely: TP2 violations=" + std::to_string(v2) + " min_h=" + str(ml.metrics.min_safety_value), kNoMargin, ""});
    out.push_back({"ip_overtakes_tp1", false, overtakes(ip, 0), "t=" + str(ip.overtake_time_s.empty() ? -1 : ip.overtake_time_s[0]), kNoMargin, ""});
    out.push_back({"ct_overtakes_tp1", false, overtakes(ct, 0), "t=" + str(ct.overtake_time_s.empty() ? -1 : ct.overtake_time_s[0]), kNoMargin, ""});
    out.push_back({"all_never_overtakes_tp1", false, !overtakes(all, 0),
                   "t=" + str(all.overtake_time_s.empty() ? -1 : all.overtake_time_s[0]), kNoMargin, ""});
    out.push_back({"ip_cheaper_than_ct", false, ip.metrics.j_sim < ct.metrics.j_sim,
                   "J_ip=" + str(ip.metrics.j_sim) + " J_ct=" + str(ct.metrics.j_sim), ct.metrics.j_sim - ip.metrics.j_sim,
                   "J_ct − J_ip"});
    out.push_back({"probability_unsafe", false, !safe(prob), safety_detail(prob), kNoMargin, ""});
  } else if (name == "intersection") {
    double jmin = std::min({ml.metrics.j_sim, all.metrics.j_sim, prob.metrics.j_sim});
    std::string d = "J_ml=" + str(ml.metrics.j_sim) + " J_all=" + str(all.metrics.j_sim) + " J_prob=" + str(prob.metrics.j_sim);
    out.push_back({"ip_cheapest", true, ip.metrics.j_sim < jmin, "J_ip=" + str(ip.metrics.j_sim) + " " + d,
                   jmin - ip.metrics.j_sim, "min(J_ml, J_all, J_prob) − J_ip"});
    out.push_back({"ct_cheapest", true, ct.metrics.j_sim < jmin, "J_ct=" + str(ct.metrics.j_sim) + " " + d,
                   jmin - ct.metrics.j_sim, "min(J_ml, J_all, J_prob) − J_ct"});
    out.push_back({"new_methods_safe", false, safe(ip) && safe(ct), safety_detail(ip) + "; " + safety_detail(ct), kNoMargin, ""});
    out.push_back({"all_never_passes_tp1", false, !overtakes(all, 0),
                   "t=" + str(all.overtake_time_s.empty() ? -1 : all.overtake_time_s[0]), kNoMargin, ""});
    out.push_back({"most_likely_stops", false, ml.metrics.min_speed_mps < 0.5, "v_min=" + str(ml.metrics.min_speed_mps),
                   0.5 - ml.metrics.min_speed_mps, "0.5 − v_min,ml [m/s]"});
  }
  return out;
}

}  // namespace bftsmpc::scenario
