#include "bftsmpc/belief/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bftsmpc/belief/combination.hpp"
#include "bftsmpc/common/check.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

using detail::fmt;
using detail::MassAccumulator;

namespace {

constexpr double kOpinionTolerance = 1e-9;
constexpr double kBeliefSumTolerance = 1e-6;

Status check_pair(const MassFunction& a, const MassFunction& b, const char* what) {
  if (a.frame_size() != b.frame_size()) {
    return make_error(std::string(what) + ": frames of " + std::to_string(a.frame_size()) + " and " +
                      std::to_string(b.frame_size()) + " candidates differ");
  }
  if (auto s = validate_opinion(a, kOpinionTolerance); !s)
    return make_error(std::string(what) + ": input 0 " + s.error().message);
  if (auto s = validate_opinion(b, kOpinionTolerance); !s)
    return make_error(std::string(what) + ": input 1 " + s.error().message);
  return Ok{};
}

// Element-wise fusion over the non-Θ focal sets: out(S) = wa·a(S) + wb·b(S), out(Θ) = u.
MassFunction fuse_elementwise(const MassFunction& a, const MassFunction& b, double wa, double wb, double u) {
  const FocalSet full = a.frame();
  MassAccumulator acc(a.frame_size());
  for (const auto& e : a.focal()) {
    if (e.set != full) acc.add(e.set, wa * e.mass);
  }
  for (const auto& e : b.focal()) {
    if (e.set != full) acc.add(e.set, wb * e.mass);
  }
  acc.add(full, u);
  return acc.finish();
}

template <typename Pair>
Result<MassFunction> fold(std::span<const MassFunction> inputs, const char* what, Pair pair) {
  if (auto s = detail::check_same_frame(inputs, what); !s) return s.error();
  if (inputs.size() == 1) {
    if (auto s = validate_opinion(inputs[0], kOpinionTolerance); !s)
      return make_error(std::string(what) + ": input 0 " + s.error().message);
    return inputs[0];
  }
  MassFunction acc = inputs[0];
  for (size_t i = 1; i < inputs.size(); ++i) {
    auto r = pair(acc, inputs[i]);
    if (!r) return r.error();
    acc = std::move(r).value();
  }
  return acc;
}

Status check_beliefs(std::span<const double> beliefs, int frame_size) {
  if (static_cast<int>(beliefs.size()) != frame_size) {
    return make_error("belief vector has " + std::to_string(beliefs.size()) + " entries, the frame has " +
                      std::to_string(frame_size) + " candidates");
  }
  double sum = 0;
  for (size_t i = 0; i < beliefs.size(); ++i) {
    if (!std::isfinite(beliefs[i]) || beliefs[i] < 0 || beliefs[i] > 1) {
      return make_error("belief " + fmt(beliefs[i]) + " of candidate " + std::to_string(i) +
                        " must be in [0, 1]");
    }
    sum += beliefs[i];
  }
  if (std::abs(sum - 1.0) > kBeliefSumTolerance) return make_error("beliefs sum to " + fmt(sum) + ", not 1");
  return Ok{};
}

}  // namespace

Result<MassFunction> cumulative_fusion(const MassFunction& a, const MassFunction& b) {
  if (auto s = check_pair(a, b, "cumulative_fusion"); !s) return s.error();
  const double ua = a.uncertainty(), ub = b.uncertainty();
  if (ua == 0.0 && ub == 0.0) return fuse_elementwise(a, b, 0.5, 0.5, 0.0);
  const double k = ua + ub - ua * ub;
  return fuse_elementwise(a, b, ub / k, ua / k, ua * ub / k);
}

Result<MassFunction> cumulative_fusion(std::span<const MassFunction> inputs) {
  return fold(inputs, "cumulative_fusion",
              [](const MassFunction& x, const MassFunction& y) { return cumulative_fusion(x, y); });
}

Result<MassFunction> weighted_fusion(const MassFunction& a, const MassFunction& b) {
  if (auto s = check_pair(a, b, "weighted_fusion"); !s) return s.error();
  const double ua = a.uncertainty(), ub = b.uncertainty();
  if (ua == 0.0 && ub == 0.0) return fuse_elementwise(a, b, 0.5, 0.5, 0.0);
  if (ua == 1.0 && ub == 1.0) return MassFunction::vacuous(a.frame_size());
  const double k = ua + ub - 2.0 * ua * ub;
  return fuse_elementwise(a, b, (1.0 - ua) * ub / k, (1.0 - ub) * ua / k, (2.0 - ua - ub) * ua * ub / k);
}

Result<MassFunction> weighted_fusion(std::span<const MassFunction> inputs) {
  return fold(inputs, "weighted_fusion",
              [](const MassFunction& x, const MassFunction& y) { return weighted_fusion(x, y); });
}

Result<MassFunction> averaging_fusion(const MassFunction& a, const MassFunction& b) {
  if (auto s = check_pair(a, b, "averaging_fusion"); !s) return s.error();
  const double ua = a.uncertainty(), ub = b.uncertainty();
  if (ua == 0.0 && ub == 0.0) return fuse_elementwise(a, b, 0.5, 0.5, 0.0);
  const double k = ua + ub;
  return fuse_elementwise(a, b, ub / k, ua / k, 2.0 * ua * ub / k);
}

Result<double> degree_of_conflict(const MassFunction& a, const MassFunction& b) {
  if (auto s = check_pair(a, b, "degree_of_conflict"); !s) return s.error();
  const FocalSet full = a.frame();
  const double na = 1.0 - a.uncertainty(), nb = 1.0 - b.uncertainty();
  if (na <= 0.0 || nb <= 0.0) return 0.0;
  // ½ || a/na − b/nb ||₁ over the union of the non-Θ focal sets (both lists are sorted).
  double l1 = 0;
  auto ia = a.focal().begin(), ib = b.focal().begin();
  auto ea = a.focal().end(), eb = b.focal().end();
  while (ia != ea || ib != eb) {
    if (ib == eb || (ia != ea && ia->set < ib->set)) {
      if (ia->set != full) l1 += ia->mass / na;
      ++ia;
    } else if (ia == ea || ib->set < ia->set) {
      if (ib->set != full) l1 += ib->mass / nb;
      ++ib;
    } else {
      if (ia->set != full) l1 += std::abs(ia->mass / na - ib->mass / nb);
      ++ia;
      ++ib;
    }
  }
  return std::clamp(0.5 * l1 * std::sqrt(na * nb), 0.0, 1.0);
}

Result<MassFunction> conflict_to_uncertainty(const MassFunction& fused,
                                             std::span<const MassFunction> sources) {
  if (auto s = validate_opinion(fused, kOpinionTolerance); !s)
    return make_error("conflict_to_uncertainty: fused " + s.error().message);
  for (size_t i = 0; i < sources.size(); ++i) {
    if (sources[i].frame_size() != fused.frame_size()) {
      return make_error("conflict_to_uncertainty: source " + std::to_string(i) + " has a frame of " +
                        std::to_string(sources[i].frame_size()) + " candidates, the fused opinion " +
                        std::to_string(fused.frame_size()));
    }
  }
  if (sources.size() < 2) return fused;
  double log_prod = 0;
  size_t pairs = 0;
  for (size_t i = 0; i < sources.size(); ++i) {
    for (size_t j = i + 1; j < sources.size(); ++j) {
      auto doc = degree_of_conflict(sources[i], sources[j]);
      if (!doc)
        return make_error("conflict_to_uncertainty: sources " + std::to_string(i) + "," + std::to_string(j) +
                          ": " + doc.error().message);
      if (*doc >= 1.0) return MassFunction::vacuous(fused.frame_size());  // α = 0
      log_prod += std::log1p(-*doc);
      ++pairs;
    }
  }
  const double alpha = std::exp(log_prod / static_cast<double>(pairs));
  const FocalSet full = fused.frame();
  std::vector<FocalEntry> out;
  double b_sum = 0;
  for (const auto& e : fused.focal()) {
    if (e.set == full) continue;
    out.push_back({e.set, alpha * e.mass});
    b_sum += alpha * e.mass;
  }
  out.push_back({full, std::max(0.0, 1.0 - b_sum)});
  return MassFunction::from_trusted(fused.frame_size(), std::move(out));
}

Result<MassFunction> initial_opinion(int frame_size) {
  if (auto s = validate_frame_size(frame_size); !s) return s.error();
  std::vector<double> b(static_cast<size_t>(frame_size), 0.1 / frame_size);
  return MassFunction::from_singletons(b, 0.9);
}

Result<MassFunction> time_update(const MassFunction& previous, const MassFunction& current,
                                 double dogmatic_tolerance) {
  if (!std::isfinite(dogmatic_tolerance) || dogmatic_tolerance < 0) {
    return make_error("time_update: dogmatic_tolerance=" + fmt(dogmatic_tolerance) +
                      " must be finite and >= 0");
  }
  if (auto s = check_pair(previous, current, "time_update"); !s) return s.error();
  if (current.uncertainty() <= dogmatic_tolerance) return current;
  return weighted_fusion(previous, current);
}

Result<std::vector<double>> likelihood_beliefs(double measured_m, std::span<const double> predicted_m,
                                               std::span<const double> sigma_m) {
  const size_t m = predicted_m.size();
  if (m == 0 || m > static_cast<size_t>(kMaxFrameSize)) {
    return make_error("likelihood_beliefs: " + std::to_string(m) + " candidates, need 1.." +
                      std::to_string(kMaxFrameSize));
  }
  if (sigma_m.size() != 1 && sigma_m.size() != m) {
    return make_error("likelihood_beliefs: " + std::to_string(sigma_m.size()) + " sigmas for " +
                      std::to_string(m) + " candidates (give 1 or one per candidate)");
  }
  if (!std::isfinite(measured_m))
    return make_error("likelihood_beliefs: measurement z=" + fmt(measured_m) + " is not finite");
  std::vector<double> logl(m);
  for (size_t j = 0; j < m; ++j) {
    const double y = predicted_m[j];
    const double s = sigma_m.size() == 1 ? sigma_m[0] : sigma_m[j];
    if (!std::isfinite(y))
      return make_error("likelihood_beliefs: prediction " + fmt(y) + " of candidate " + std::to_string(j) +
                        " is not finite");
    if (!std::isfinite(s) || s <= 0)
      return make_error("likelihood_beliefs: sigma " + fmt(s) + " of candidate " + std::to_string(j) +
                        " must be finite and > 0");
    const double r = (measured_m - y) / s;
    logl[j] = -0.5 * r * r - std::log(s);  // the common −½ ln 2π cancels in the normalisation
  }
  const double mx = *std::max_element(logl.begin(), logl.end());
  double sum = 0;
  for (auto& v : logl) {
    v = std::exp(v - mx);
    sum += v;
  }
  for (auto& v : logl) v /= sum;
  return logl;
}

Result<std::vector<double>> likelihood_beliefs(double measured_m, std::span<const double> predicted_m,
                                               double sigma_m) {
  return likelihood_beliefs(measured_m, predicted_m, std::span<const double>(&sigma_m, 1));
}

Result<MassFunction> opinion_from_beliefs(std::span<const double> beliefs, double uncertainty) {
  if (auto s = validate_frame_size(static_cast<int>(beliefs.size())); !s) return s.error();
  if (auto s = check_beliefs(beliefs, static_cast<int>(beliefs.size())); !s) return s.error();
  if (!std::isfinite(uncertainty) || uncertainty < 0 || uncertainty > 1) {
    return make_error("uncertainty " + fmt(uncertainty) + " must be in [0, 1]");
  }
  double sum = 0;
  for (double b : beliefs) sum += b;
  std::vector<double> scaled(beliefs.begin(), beliefs.end());
  for (auto& b : scaled) b = (1.0 - uncertainty) * b / sum;
  return MassFunction::from_singletons(scaled, uncertainty);
}

Status PerturbationConfig::validate() const {
  std::string err;
  if (!std::isfinite(gain) || gain <= 0) err += "gain=" + fmt(gain) + " must be finite and > 0";
  if (window < 2) {
    if (!err.empty()) err += "; ";
    err += "window=" + std::to_string(window) + " must be >= 2";
  }
  if (!err.empty()) return make_error("PerturbationConfig: " + err);
  return Ok{};
}

Result<PerturbationEstimator> PerturbationEstimator::create(int frame_size,
                                                            const PerturbationConfig& config) {
  if (auto s = config.validate(); !s) return s.error();
  if (auto s = validate_frame_size(frame_size); !s) return s.error();
  return PerturbationEstimator(frame_size, config);
}

Result<double> PerturbationEstimator::update(std::span<const double> beliefs) {
  if (auto s = check_beliefs(beliefs, frame_size_); !s) return s.error();
  if (!window_.empty()) {
    const auto& last = window_.back();
    double jump = 0;
    for (size_t i = 0; i < beliefs.size(); ++i) jump += std::abs(beliefs[i] - last[i]);
    jumps_.push_back(jump);
  }
  window_.emplace_back(beliefs.begin(), beliefs.end());
  if (window_.size() > static_cast<size_t>(config_.window)) {
    window_.pop_front();
    jumps_.pop_front();
  }
  // Re-summed each time (W is small) so no drift accumulates over long runs.
  jump_sum_ = 0;
  for (double j : jumps_) jump_sum_ += j;
  return uncertainty();
}

double PerturbationEstimator::uncertainty() const { return std::tanh(config_.gain * jump_sum_); }

Result<MassFunction> PerturbationEstimator::update_opinion(std::span<const double> beliefs) {
  auto mu = update(beliefs);
  if (!mu) return mu.error();
  return opinion_from_beliefs(beliefs, *mu);
}

void PerturbationEstimator::reset() {
  window_.clear();
  jumps_.clear();
  jump_sum_ = 0;
}

// ---------------------------------------------------------------- binomial subjective logic

namespace {
constexpr FocalSet kX = 1, kNotX = 2, kBoth = 3;

MassFunction to_mass(const BinomialOpinion& o) {
  return MassFunction::from_trusted(2, {{kX, o.belief}, {kNotX, o.disbelief}, {kBoth, o.uncertainty}});
}
BinomialOpinion from_mass(const MassFunction& m, double base_rate) {
  return {m.mass(kX), m.mass(kNotX), m.mass(kBoth), base_rate};
}
Status validate_two(const BinomialOpinion& a, const BinomialOpinion& b) {
  if (auto s = validate(a); !s) return make_error("opinion 0: " + s.error().message);
  if (auto s = validate(b); !s) return make_error("opinion 1: " + s.error().message);
  return Ok{};
}
}  // namespace

Status validate(const BinomialOpinion& o, double tolerance) {
  const std::pair<const char*, double> parts[] = {{"belief", o.belief},
                                                  {"disbelief", o.disbelief},
                                                  {"uncertainty", o.uncertainty},
                                                  {"base_rate", o.base_rate}};
  for (const auto& [n, v] : parts) {
    if (!std::isfinite(v) || v < 0 || v > 1)
      return make_error(std::string(n) + "=" + fmt(v) + " must be in [0, 1]");
  }
  const double s = o.belief + o.disbelief + o.uncertainty;
  if (std::abs(s - 1.0) > tolerance)
    return make_error("belief + disbelief + uncertainty = " + fmt(s) + ", not 1");
  return Ok{};
}

Result<double> projected_probability(const BinomialOpinion& o) {
  if (auto s = validate(o); !s) return s.error();
  return o.belief + o.base_rate * o.uncertainty;
}

Result<BinomialOpinion> cumulative_fusion(const BinomialOpinion& a, const BinomialOpinion& b) {
  if (auto s = validate_two(a, b); !s) return s.error();
  auto m = cumulative_fusion(to_mass(a), to_mass(b));
  if (!m) return m.error();
  const double u1 = a.uncertainty, u2 = b.uncertainty;
  double rate = 0.5 * (a.base_rate + b.base_rate);
  if ((u1 != 0.0 || u2 != 0.0) && !(u1 == 1.0 && u2 == 1.0)) {
    rate = (a.base_rate * u2 + b.base_rate * u1 - (a.base_rate + b.base_rate) * u1 * u2) /
           (u1 + u2 - 2.0 * u1 * u2);
  }
  return from_mass(*m, rate);
}

Result<BinomialOpinion> averaging_fusion(const BinomialOpinion& a, const BinomialOpinion& b) {
  if (auto s = validate_two(a, b); !s) return s.error();
  auto m = averaging_fusion(to_mass(a), to_mass(b));
  if (!m) return m.error();
  return from_mass(*m, 0.5 * (a.base_rate + b.base_rate));
}

Result<BinomialOpinion> constraint_fusion(const BinomialOpinion& a, const BinomialOpinion& b) {
  if (auto s = validate_two(a, b); !s) return s.error();
  const MassFunction in[] = {to_mass(a), to_mass(b)};
  auto d = dempster(in);
  if (!d) return make_error("constraint_fusion: " + d.error().message);
  const double u1 = a.uncertainty, u2 = b.uncertainty;
  const double rate = u1 + u2 < 2.0 ? (a.base_rate * (1 - u1) + b.base_rate * (1 - u2)) / (2 - u1 - u2)
                                    : 0.5 * (a.base_rate + b.base_rate);
  return from_mass(d->masses, rate);
}

Result<BinomialOpinion> trust_discounting(const BinomialOpinion& trust, const BinomialOpinion& opinion) {
  if (auto s = validate_two(trust, opinion); !s) return s.error();
  const double p = trust.belief + trust.base_rate * trust.uncertainty;
  const double b = p * opinion.belief, d = p * opinion.disbelief;
  return BinomialOpinion{b, d, 1.0 - b - d, opinion.base_rate};
}

}  // namespace bftsmpc::belief
