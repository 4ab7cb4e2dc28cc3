#include "fusion_core.hpp"

#include <algorithm>

namespace bftsmpc::fusion_service {

Result<FusionCore> FusionCore::create(const scenario::Scenario& sc) {
  auto stage = scenario::FusionStage::create(sc);
  if (!stage) return stage.error();
  FusionCore f(std::move(stage.value()));
  for (std::size_t s = 0; s < sc.evidence.size(); ++s) {
    const auto& src = sc.evidence[s];
    if (src.kind == scenario::EvidenceKind::scripted) {
      for (const auto& prof : src.profiles) f.pairs_.emplace_back(s, prof.tp);
    } else {
      for (std::size_t t : src.tps) f.pairs_.emplace_back(s, t);
    }
  }
  return f;
}

Result<std::vector<FusedTp>> FusionCore::fuse(std::vector<service::DecodedEvidence> evidence) {
  std::stable_sort(evidence.begin(), evidence.end(), [](const auto& a, const auto& b) {
    return a.source != b.source ? a.source < b.source : a.tp < b.tp;
  });
  return stage_.fuse_sources(evidence);
}

}  // namespace bftsmpc::fusion_service
