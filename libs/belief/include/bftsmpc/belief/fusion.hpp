#pragma once
// Subjective-logic fusion and evidence from measurements (docs/maths.md §2, Jøsang 2016; the authors'
// group's opinion pipeline, benciolini2023a).
//
// Opinions here are mass functions; "b" means every focal set other than Θ and "u" (μ) means m(Θ).
// With union focal sets, CBF / WBF / averaging apply element-wise over all non-Θ focal sets.
// All fusion inputs must be opinions (validate_opinion), over the same frame.
//
// Typical use by the fusion service, per TP and time step:
//   1. per source: b = likelihood_beliefs(z, y_hat, sigma); mu = estimator.update(b);
//      opinion = opinion_from_beliefs(b, mu)
//   2. fused = cumulative_fusion(sources), then conflict_to_uncertainty(fused, sources)
//   3. estimate = time_update(previous_estimate, fused)   (start from initial_opinion(M))

#include <cstddef>
#include <deque>
#include <span>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"
#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// Cumulative belief fusion (CBF) of two opinions:
///   b = (bA uB + bB uA)/(uA + uB − uA uB),  u = uA uB/(uA + uB − uA uB);
/// both dogmatic (uA = uB = 0): the average. Errors: inputs not opinions, mismatched frames.
Result<MassFunction> cumulative_fusion(const MassFunction& a, const MassFunction& b);
/// Left fold of the pairwise CBF (CBF is associative). Errors: empty list, as above.
Result<MassFunction> cumulative_fusion(std::span<const MassFunction> inputs);

/// Weighted belief fusion (WBF):
///   b = [bA(1−uA)uB + bB(1−uB)uA]/(uA + uB − 2 uA uB),  u = (2 − uA − uB) uA uB/(uA + uB − 2 uA uB);
/// both dogmatic: the average; both vacuous: vacuous. Errors: as cumulative_fusion.
Result<MassFunction> weighted_fusion(const MassFunction& a, const MassFunction& b);
/// Left fold of the pairwise WBF (documented choice; WBF is not associative for n > 2).
Result<MassFunction> weighted_fusion(std::span<const MassFunction> inputs);

/// Averaging belief fusion: b = (bA uB + bB uA)/(uA + uB), u = 2 uA uB/(uA + uB); both dogmatic:
/// the average. Errors: as cumulative_fusion.
Result<MassFunction> averaging_fusion(const MassFunction& a, const MassFunction& b);

/// Degree of conflict doc = ½ ||bA/|bA|₁ − bB/|bB|₁||₁ · sqrt((1−uA)(1−uB)) in [0, 1]; a vacuous
/// input gives 0. Errors: as cumulative_fusion.
Result<double> degree_of_conflict(const MassFunction& a, const MassFunction& b);

/// The conflict-to-uncertainty step: α = (Π_{i<j} (1 − doc_ij))^(1/n_pairs) over the sources;
/// b ← α b, μ ← 1 − |b|₁. With fewer than two sources α = 1 (fused returned unchanged).
/// Test vector: CBF([.5,.1|.4], [.1,.5|.4]) = [.375,.375|.25] → [.225,.225|.55] (doc .4, α .6).
/// Errors: any input not an opinion, mismatched frames.
Result<MassFunction> conflict_to_uncertainty(const MassFunction& fused,
                                             std::span<const MassFunction> sources);

/// ω0 = [0.1/M, ..., 0.1/M, 0.9]: the start of the time update. Errors: invalid frame size.
Result<MassFunction> initial_opinion(int frame_size);

/// Time update: WBF(previous, current); if current's u <= dogmatic_tolerance, current itself.
/// Errors: as weighted_fusion; dogmatic_tolerance negative / non-finite.
Result<MassFunction> time_update(const MassFunction& previous, const MassFunction& current,
                                 double dogmatic_tolerance = 1e-9);

/// Likelihood beliefs b_j ∝ N(z; ŷ_j, σ_j²), normalised to Σ b = 1 (computed in log space, so a
/// measurement far from every candidate still gives a defined answer, not 0/0).
/// `measured_m`: z; `predicted_m`: ŷ_j per candidate; `sigma_m`: one σ for all candidates or one
/// per candidate (> 0). Units: metres (any common unit works).
/// Errors: empty / too long predicted_m (> kMaxFrameSize), sigma_m of another length than 1 or
/// predicted_m.size(), non-finite z / ŷ, σ <= 0 or non-finite (each names the value and index).
Result<std::vector<double>> likelihood_beliefs(double measured_m, std::span<const double> predicted_m,
                                               std::span<const double> sigma_m);
/// The same with one σ for every candidate.
Result<std::vector<double>> likelihood_beliefs(double measured_m, std::span<const double> predicted_m,
                                               double sigma_m);

/// ω = [(1−μ) b, μ] from singleton beliefs b (Σ b = 1) and uncertainty μ ∈ [0, 1].
/// Errors: as MassFunction::from_singletons, b not summing to 1, μ outside [0, 1].
Result<MassFunction> opinion_from_beliefs(std::span<const double> beliefs, double uncertainty);

/// Config of PerturbationEstimator. Defaults from the group's code (c = 0.02, W = 100 at 0.01 s).
struct PerturbationConfig {
  /// c in μ = tanh(c Σ ||b_k − b_{k−1}||₁); finite, > 0.
  double gain = 0.02;
  /// W: number of belief vectors kept (W − 1 differences summed); >= 2.
  int window = 100;
  /// Errors name the key and value: "gain=-1 must be finite and > 0", "window=1 must be >= 2".
  Status validate() const;
};

/// Perturbation uncertainty μ = tanh(c · Σ_{k in window} ||b_k − b_{k−1}||₁) over the last W
/// belief vectors of one source about one TP. A jumpy, ambiguous TP gets a large μ; a steady one
/// decays to 0 once the jumps leave the window.
/// Thread-safety: not thread-safe (one instance per source and TP; guard externally if shared).
class PerturbationEstimator {
 public:
  /// Errors: config.validate() errors, invalid frame size.
  static Result<PerturbationEstimator> create(int frame_size, const PerturbationConfig& config);

  /// Pushes b (Σ b = 1 within 1e-6, each in [0, 1]) and returns the new μ (0 after the first).
  /// Errors (the state is then unchanged): wrong length, negative / non-finite value, bad sum.
  Result<double> update(std::span<const double> beliefs);

  /// μ for the current window (0 with fewer than two vectors).
  double uncertainty() const;
  /// update(b) then opinion_from_beliefs(b, μ). Errors: those of update.
  Result<MassFunction> update_opinion(std::span<const double> beliefs);
  /// Forget the window.
  void reset();

  int frame_size() const { return frame_size_; }
  const PerturbationConfig& config() const { return config_; }
  /// Number of belief vectors in the window (<= config().window).
  std::size_t size() const { return window_.size(); }

 private:
  PerturbationEstimator(int frame_size, PerturbationConfig config)
      : frame_size_(frame_size), config_(config) {}
  int frame_size_;
  PerturbationConfig config_;
  std::deque<std::vector<double>> window_;
  std::deque<double> jumps_;  // ||b_k − b_{k−1}||₁ for consecutive vectors in window_
  double jump_sum_ = 0.0;
};

/// A binomial subjective-logic opinion on {x, ¬x}: belief, disbelief, uncertainty, base rate.
struct BinomialOpinion {
  double belief = 0.0;
  double disbelief = 0.0;
  double uncertainty = 1.0;
  double base_rate = 0.5;
};

/// Errors: a non-finite or negative component, base rate outside [0, 1], b + d + u ≠ 1 beyond
/// tolerance (names the values).
Status validate(const BinomialOpinion& o, double tolerance = 1e-9);
/// P(x) = b + a u. Errors: invalid opinion.
Result<double> projected_probability(const BinomialOpinion& o);
/// CBF on the binary frame (via cumulative_fusion on mass functions), base rate
/// (a1 u2 + a2 u1 − (a1 + a2) u1 u2)/(u1 + u2 − 2 u1 u2), or the mean when that is undefined.
Result<BinomialOpinion> cumulative_fusion(const BinomialOpinion& a, const BinomialOpinion& b);
/// Averaging fusion on the binary frame, base rate the mean.
Result<BinomialOpinion> averaging_fusion(const BinomialOpinion& a, const BinomialOpinion& b);
/// Belief constraint fusion = Dempster on the binary frame; base rate
/// (a1(1−u1) + a2(1−u2))/(2 − u1 − u2) (mean if u1 = u2 = 1). Errors: total conflict (Con = 1).
Result<BinomialOpinion> constraint_fusion(const BinomialOpinion& a, const BinomialOpinion& b);
/// Trust discounting: P = P(trust); b = P b_o, d = P d_o, u = 1 − b − d, a = a_o.
Result<BinomialOpinion> trust_discounting(const BinomialOpinion& trust, const BinomialOpinion& opinion);

}  // namespace bftsmpc::belief
