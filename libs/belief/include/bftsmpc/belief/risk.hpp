#pragma once
// From an opinion to per-candidate risk parameters for the planner (docs/maths.md §5, paper §IV).
//
//   | method                | β_i                                   | scale | active          |
//   |-----------------------|---------------------------------------|-------|-----------------|
//   | most_likely           | beta_most_likely for argmax eq. (9)   | 1     | only the argmax |
//   | all                   | beta_all                              | 1     | all             |
//   | probability           | p_i of eq. (9) (normalized_singletons)| 1     | all             |
//   | inverse_plausibility  | p_i of eq. (7)–(8)                    | 1     | all             |
//   | tightening            | b_θi = m({θi})                        | γ^λ   | all not ignored |
//
// `scale` multiplies the planner's ellipse matrix A (A' = scale · A; semi-axes / √scale).
// Inactive candidates get beta = 0, scale = 1 (their values carry no meaning).
// most_likely ties (e.g. total ignorance, where eq. (9) is uniform) go to the lowest index.
// The planner caps β (β → 1 is infeasible); this mapping does not.
//
// Thread-safety: pure functions.

#include <span>
#include <string_view>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// String names, used everywhere (config, CLI, topics, output): "most_likely", "all",
/// "probability", "inverse_plausibility", "tightening".
enum class RiskMethod { most_likely, all, probability, inverse_plausibility, tightening };

/// The exact string name of `method`.
std::string_view to_string(RiskMethod method);
/// Parses an exact name. Error: "unknown risk method 'x' (valid: most_likely, all, probability,
/// inverse_plausibility, tightening)".
Result<RiskMethod> parse_risk_method(std::string_view name);
/// All methods in declaration order.
std::span<const RiskMethod> all_risk_methods();

/// Tuning of the mapping. The paper gives β = 0.85 for the baselines and no γ, α.
struct RiskParams {
  /// β of every candidate for `all`; in [0, 1).
  double beta_all = 0.85;
  /// β of the most likely candidate for `most_likely`; in [0, 1).
  double beta_most_likely = 0.85;
  /// γ of the tightening factor; in (0, 1).
  double gamma = 0.5;
  /// α of the tightening factor (plausibility threshold); in (0, 1).
  double alpha = 0.2;
  /// Errors list every bad key with its value, e.g. "gamma=1.5 must be in (0, 1)".
  Status validate() const;
};

/// Risk parameters of one candidate.
struct CandidateRisk {
  /// Risk parameter β_i in [0, 1]: required probability of being collision-free w.r.t. i.
  double beta = 0.0;
  /// Factor on the ellipse matrix A (1 = unchanged; < 1 grows the ellipse, > 1 shrinks it).
  double scale = 1.0;
  /// False: the planner drops this candidate's collision constraints.
  bool active = true;
};

/// Per-candidate (β, scale, active), in candidate order (size = opinion.frame_size()).
/// Errors: params.validate() errors; `opinion` not an opinion (validate_opinion).
Result<std::vector<CandidateRisk>> compute_risk(const MassFunction& opinion, RiskMethod method,
                                                const RiskParams& params = {});

/// The risk of a TP whose opinion is stale or missing, treated as total ignorance, conservatively:
/// every one of `frame_size` candidates active; tightening: compute_risk of the vacuous opinion
/// (the tightening maximum, scale γ, for every candidate); every other method: β =
/// max(beta_all, beta_most_likely) for every candidate (the high β of the baselines), scale 1.
/// Errors: params.validate() errors; frame_size outside the MassFunction's frame sizes.
Result<std::vector<CandidateRisk>> ignorance_risk(int frame_size, RiskMethod method, const RiskParams& params = {});

}  // namespace bftsmpc::belief
