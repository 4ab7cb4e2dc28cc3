#pragma once
// Scenario families (docs/campaign.md, "Vary files"): a vary file names numbers of a scenario file
// and the range each is drawn from per seed, so that a campaign samples situations, not only
// noise. Format (strict; unknown keys, a missing key, a wrong type are errors, all reported as
// FILE:LINE: key.path: message):
//
//   scenario: highway                     # the scenario name (its `name:`) the file applies to
//   vary:
//     - {key: traffic_participants[TP1].initial_state.x_m, offset: [-5.0, 5.0]}
//     - {key: evidence.sources[intention_estimate].profiles[TP2].keyframes[2], masses_offset: 0.05}
//
// `key` is a dotted path into the scenario file; `name[sel]` selects an entry of the list `name`
// by its index (0-based) or by the value of its `id`, `name` or `tp` field. Exactly one operation:
//  - offset: [lo, hi] (lo <= hi): the number at `key` gets u ~ U(lo, hi) added;
//  - masses_offset: w (0 <= w <= 0.5): at a keyframe {t_s, masses, uncertainty}, every mass and the
//    uncertainty gets its own u ~ U(−w, w), is clipped at 0, and all are rescaled to their original
//    total (so masses + uncertainty stays 1).
// The draws for seed s use std::mt19937_64(s) in file order, u = lo + (hi − lo) (g >> 11) 2⁻⁵³;
// the varied scenario's `seed:` is set to s. The varied text is re-read with the strict scenario
// loader by the caller, which catches a draw that breaks a rule (e.g. keyframe times that are no
// longer increasing): ranges must be chosen so that none can.
// Thread-safety: value types and pure functions.

#include <cstdint>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::scenario {

struct VaryEntry {
  std::string key;
  enum class Op { offset, masses_offset } op = Op::offset;
  double lo = 0.0, hi = 0.0;  ///< offset: the range; masses_offset: lo = −w, hi = w
  int line = 0;               ///< in the vary file, for messages
};

struct VarySpec {
  std::string file;
  std::string scenario;  ///< the scenario name it applies to
  std::vector<VaryEntry> entries;
};

/// Reads a vary file. Errors: unreadable, malformed, every format violation at once.
Result<VarySpec> load_vary_file(const std::string& path);

/// The scenario file text `scenario_yaml` varied for `seed`. Errors: a key that does not resolve
/// in this scenario, or resolves to the wrong kind of node ("VARYFILE:LINE: vary[i].key: ..."),
/// malformed scenario text.
Result<std::string> vary_scenario(const std::string& scenario_yaml, const VarySpec& spec, std::uint64_t seed);

}  // namespace bftsmpc::scenario
