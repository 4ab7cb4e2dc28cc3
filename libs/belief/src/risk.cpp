#include "bftsmpc/belief/risk.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "bftsmpc/belief/tightening.hpp"
#include "bftsmpc/belief/transforms.hpp"
#include "bftsmpc/common/check.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

using detail::fmt;

namespace {
constexpr std::array<RiskMethod, 5> kMethods{RiskMethod::most_likely, RiskMethod::all,
                                             RiskMethod::probability, RiskMethod::inverse_plausibility,
                                             RiskMethod::tightening};
}  // namespace

std::string_view to_string(RiskMethod method) {
  switch (method) {
    case RiskMethod::most_likely:
      return "most_likely";
    case RiskMethod::all:
      return "all";
    case RiskMethod::probability:
      return "probability";
    case RiskMethod::inverse_plausibility:
      return "inverse_plausibility";
    case RiskMethod::tightening:
      return "tightening";
  }
  BFTSMPC_CHECK(false, "method=" << static_cast<int>(method));
  return {};
}

Result<RiskMethod> parse_risk_method(std::string_view name) {
  std::string valid;
  for (RiskMethod m : kMethods) {
    if (to_string(m) == name) return m;
    if (!valid.empty()) valid += ", ";
    valid += std::string(to_string(m));
  }
  return make_error("unknown risk method '" + std::string(name) + "' (valid: " + valid + ")");
}

std::span<const RiskMethod> all_risk_methods() { return kMethods; }

Status RiskParams::validate() const {
  std::string err;
  auto add = [&](const std::string& e) {
    if (!err.empty()) err += "; ";
    err += e;
  };
  if (!std::isfinite(beta_all) || beta_all < 0 || beta_all >= 1)
    add("beta_all=" + fmt(beta_all) + " must be in [0, 1)");
  if (!std::isfinite(beta_most_likely) || beta_most_likely < 0 || beta_most_likely >= 1) {
    add("beta_most_likely=" + fmt(beta_most_likely) + " must be in [0, 1)");
  }
  if (!std::isfinite(gamma) || gamma <= 0 || gamma >= 1) add("gamma=" + fmt(gamma) + " must be in (0, 1)");
  if (!std::isfinite(alpha) || alpha <= 0 || alpha >= 1) add("alpha=" + fmt(alpha) + " must be in (0, 1)");
  if (!err.empty()) return make_error("RiskParams: " + err);
  return Ok{};
}

Result<std::vector<CandidateRisk>> compute_risk(const MassFunction& opinion, RiskMethod method,
                                                const RiskParams& params) {
  if (auto s = params.validate(); !s) return s.error();
  if (auto s = validate_opinion(opinion); !s) return make_error("compute_risk: " + s.error().message);
  const size_t m = static_cast<size_t>(opinion.frame_size());
  std::vector<CandidateRisk> out(m);
  switch (method) {
    case RiskMethod::most_likely: {
      auto p = normalized_singletons(opinion);
      if (!p) return p.error();
      size_t best = 0;
      for (size_t i = 1; i < m; ++i) {
        if ((*p)[i] > (*p)[best]) best = i;  // ties keep the lowest index
      }
      for (size_t i = 0; i < m; ++i)
        out[i] =
            i == best ? CandidateRisk{params.beta_most_likely, 1.0, true} : CandidateRisk{0.0, 1.0, false};
      break;
    }
    case RiskMethod::all:
      for (auto& c : out) c = {params.beta_all, 1.0, true};
      break;
    case RiskMethod::probability:
    case RiskMethod::inverse_plausibility: {
      auto p =
          method == RiskMethod::probability ? normalized_singletons(opinion) : inverse_plausibility(opinion);
      if (!p) return p.error();
      for (size_t i = 0; i < m; ++i) out[i] = {std::clamp((*p)[i], 0.0, 1.0), 1.0, true};
      break;
    }
    case RiskMethod::tightening: {
      const auto b = opinion.singleton_masses();
      const auto pl = singleton_plausibilities(opinion);
      const double mu = std::clamp(opinion.uncertainty(), 0.0, 1.0);
      for (size_t i = 0; i < m; ++i) {
        // Rounding can push Pl a hair above 1 or below μ; both are in range for a valid opinion.
        const double pli = std::clamp(pl[i], mu, 1.0);
        auto t = tightening_factor(pli, mu, params.gamma, params.alpha);
        if (!t) return make_error("compute_risk: candidate " + std::to_string(i) + ": " + t.error().message);
        out[i] = t->ignore ? CandidateRisk{0.0, 1.0, false}
                           : CandidateRisk{std::clamp(b[i], 0.0, 1.0), t->factor, true};
      }
      break;
    }
  }
  return out;
}

Result<std::vector<CandidateRisk>> ignorance_risk(int frame_size, RiskMethod method, const RiskParams& params) {
  if (auto s = params.validate(); !s) return s.error();
  if (frame_size < 1 || frame_size > kMaxFrameSize)
    return make_error("ignorance_risk: frame_size=" + std::to_string(frame_size) + " must be in [1, " +
                      std::to_string(kMaxFrameSize) + "]");
  if (method == RiskMethod::tightening) return compute_risk(MassFunction::vacuous(frame_size), method, params);
  const double beta = std::max(params.beta_all, params.beta_most_likely);
  return std::vector<CandidateRisk>(static_cast<std::size_t>(frame_size), CandidateRisk{beta, 1.0, true});
}

}  // namespace bftsmpc::belief
