#pragma once
// The fusion stage of the DDS pipeline: per-source evidence of one step -> one fused opinion per
// TP, through scenario::FusionStage::fuse_sources (libs/scenario/pipeline.cpp): the calls of the
// in-process FusionStage::fuse in the same order, except that a measurement source's likelihood
// beliefs b_j arrive already computed (the scenario player's sensor model makes the same
// scenario::measurement_beliefs call; see bftsmpc/service/codec.hpp). The end-to-end tests check that the results are identical.
//
// Thread-safety: not thread-safe (one per run, used by the service's main thread).

#include <optional>
#include <vector>

#include "bftsmpc/belief/fusion.hpp"
#include "bftsmpc/service/codec.hpp"

namespace bftsmpc::fusion_service {

using FusedTp = scenario::FusedOpinion;

/// scenario::FusionStage plus what the service needs around it: the (source, TP) pairs expected
/// every step, and the ordering of samples that arrive in any order.
class FusionCore {
 public:
  /// `scenario` must outlive the core. Errors: a perturbation config the belief library rejects.
  static Result<FusionCore> create(const scenario::Scenario& scenario);

  /// The (source, tp) pairs that send evidence every step, in the scenario player's order.
  const std::vector<std::pair<std::size_t, std::size_t>>& expected_pairs() const { return pairs_; }

  /// One step. `evidence` in any order (sorted here by source, then TP, which is the order of
  /// World::observe per TP). Errors: as FusionStage::fuse (names the TP and source).
  Result<std::vector<FusedTp>> fuse(std::vector<service::DecodedEvidence> evidence);

 private:
  explicit FusionCore(scenario::FusionStage stage) : stage_(std::move(stage)) {}
  scenario::FusionStage stage_;
  std::vector<std::pair<std::size_t, std::size_t>> pairs_;
};

}  // namespace bftsmpc::fusion_service
