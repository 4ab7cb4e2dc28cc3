#include "fusion_core.hpp"

#include <algorithm>

#include "bftsmpc/belief/combination.hpp"
#include "bftsmpc/common/check.hpp"

namespace bftsmpc::fusion_service {

Result<FusionCore> FusionCore::create(const scenario::Scenario& sc) {
  FusionCore f;
  f.scenario_ = &sc;
  for (const auto& tp : sc.tps) f.frame_sizes_.push_back(static_cast<int>(tp.candidates.size()));
  f.estimate_.resize(sc.tps.size());
  f.estimators_.resize(sc.evidence.size());
  for (std::size_t s = 0; s < sc.evidence.size(); ++s) {
    const auto& src = sc.evidence[s];
    if (src.kind == scenario::EvidenceKind::scripted) {
      for (const auto& prof : src.profiles) f.pairs_.emplace_back(s, prof.tp);
      continue;
    }
    for (std::size_t t : src.tps) f.pairs_.emplace_back(s, t);
    belief::PerturbationConfig cfg;
    cfg.gain = src.perturbation_gain;
    cfg.window = src.perturbation_window_steps;
    for (std::size_t t = 0; t < sc.tps.size(); ++t) {
      auto est = belief::PerturbationEstimator::create(f.frame_sizes_[t], cfg);
      if (!est) return make_error("evidence source '" + src.name + "': " + est.error().message);
      f.estimators_[s].push_back(std::move(est.value()));
    }
  }
  return f;
}

Result<std::vector<FusedTp>> FusionCore::fuse(std::vector<service::DecodedEvidence> evidence) {
  const auto& sc = *scenario_;
  std::stable_sort(evidence.begin(), evidence.end(), [](const auto& a, const auto& b) {
    return a.source != b.source ? a.source < b.source : a.tp < b.tp;
  });
  std::vector<std::vector<belief::Opinion>> per_tp(sc.tps.size());
  for (const auto& e : evidence) {
    BFTSMPC_CHECK(e.tp < sc.tps.size() && e.source < sc.evidence.size(), "tp=" << e.tp << " source=" << e.source);
    const auto& src = sc.evidence[e.source];
    const std::string where = "TP '" + sc.tps[e.tp].id + "', source '" + src.name + "': ";
    if (e.kind == scenario::EvidenceKind::scripted) {
      auto op = belief::MassFunction::from_singletons(e.masses, e.uncertainty, 1e-9);
      if (!op) return make_error(where + op.error().message);
      per_tp[e.tp].push_back(std::move(op.value()));
    } else {
      auto op = estimators_[e.source][e.tp].update_opinion(e.beliefs);
      if (!op) return make_error(where + op.error().message);
      auto disc = belief::discount(op.value(), src.discount_rate);
      if (!disc) return make_error(where + disc.error().message);
      per_tp[e.tp].push_back(std::move(disc.value()));
    }
  }
  std::vector<FusedTp> out;
  for (std::size_t t = 0; t < sc.tps.size(); ++t) {
    const auto& ops = per_tp[t];
    if (ops.empty()) return make_error("TP '" + sc.tps[t].id + "': no evidence this step");
    belief::Opinion fused = ops.front();
    double conflict = 0.0;
    if (ops.size() > 1) {
      auto cbf = belief::cumulative_fusion(ops);
      if (!cbf) return make_error("TP '" + sc.tps[t].id + "': " + cbf.error().message);
      auto c2u = belief::conflict_to_uncertainty(cbf.value(), ops);
      if (!c2u) return make_error("TP '" + sc.tps[t].id + "': " + c2u.error().message);
      fused = c2u.value();
      int pairs = 0;
      for (std::size_t i = 0; i < ops.size(); ++i)
        for (std::size_t j = i + 1; j < ops.size(); ++j) {
          auto d = belief::degree_of_conflict(ops[i], ops[j]);
          if (d) conflict += d.value();
          ++pairs;
        }
      conflict /= pairs;
    }
    if (sc.fusion.time_update) {
      if (!estimate_[t]) {
        auto init = belief::initial_opinion(frame_sizes_[t]);
        if (!init) return make_error(init.error().message);
        estimate_[t] = init.value();
      }
      auto upd = belief::time_update(*estimate_[t], fused);
      if (!upd) return make_error("TP '" + sc.tps[t].id + "': " + upd.error().message);
      fused = upd.value();
    }
    estimate_[t] = fused;
    out.push_back({fused, conflict, static_cast<uint32_t>(ops.size())});
  }
  return out;
}

}  // namespace bftsmpc::fusion_service
