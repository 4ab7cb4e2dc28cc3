#pragma once
// Mass functions (basic belief assignments) and Bel / Pl / commonality (docs/maths.md §1).
//
// A MassFunction over a frame of M candidates maps focal sets (bitmasks, see frame.hpp) to masses.
// It stores only sets with a strictly positive mass, sorted by bitmask value (so ∅ first and Θ
// last). An *opinion* in the paper's sense (ω = [b_θ1..b_θM, b_{θ1,θ2}, ..., μ]) is a MassFunction
// with m(∅) = 0 and Σ m = 1; μ = m(Θ) is its uncertainty (`uncertainty()`).
//
// Duplicate focal sets in the input of `create` are MERGED BY SUMMING their masses (the input is
// read as a list of pieces of evidence, like the conformance vectors' reference implementation);
// the merged mass is then validated like any other.
//
// Thread-safety: immutable value type; const member functions are safe to call concurrently.

#include <span>
#include <vector>

#include "bftsmpc/belief/frame.hpp"
#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// One focal set and its mass.
struct FocalEntry {
  FocalSet set = 0;
  double mass = 0.0;
};

/// What `MassFunction::create` accepts.
struct MassOptions {
  /// |Σ m − 1| above this is rejected (when require_unit_sum). Must be finite and >= 0.
  double sum_tolerance = 1e-9;
  /// Accept mass on ∅ (open world / TBM, e.g. the output of the conjunctive rule).
  bool allow_empty_set = false;
  /// Require Σ m = 1 within sum_tolerance. Off only for unnormalised inputs (normalize_sum).
  bool require_unit_sum = true;
};

class MassFunction {
 public:
  /// Validated construction. Entries with mass exactly 0 are dropped; duplicates are summed.
  /// Errors (each message names the offending value):
  ///  - frame size outside [1, kMaxFrameSize];
  ///  - a negative or non-finite mass ("mass -0.1 of focal set {0,1} is negative");
  ///  - a focal set outside the frame (names the bitmask and the frame size);
  ///  - mass on ∅ when !options.allow_empty_set;
  ///  - Σ m differing from 1 by more than options.sum_tolerance (names the sum);
  ///  - an invalid options.sum_tolerance.
  static Result<MassFunction> create(int frame_size, std::vector<FocalEntry> entries,
                                     const MassOptions& options = {});

  /// The vacuous mass function m(Θ) = 1 (total ignorance). Precondition: valid frame size.
  static MassFunction vacuous(int frame_size);

  /// The opinion ω = [b_θ1..b_θM, μ] with only singletons and Θ as focal sets.
  /// Errors: empty or too long `singleton_beliefs`, a negative / non-finite value, or
  /// Σ b + μ ≠ 1 beyond `sum_tolerance` (names the sum).
  static Result<MassFunction> from_singletons(std::span<const double> singleton_beliefs, double uncertainty,
                                              double sum_tolerance = 1e-9);

  /// Construction without validation for results computed by this library (combination rules).
  /// Merges duplicates, then drops masses <= 0 (rounding residue down to −1e-12 is tolerated).
  /// Preconditions (BFTSMPC_CHECK, a bug otherwise): valid frame size, finite masses >= −1e-12,
  /// sets inside the frame. The sum is not checked.
  static MassFunction from_trusted(int frame_size, std::vector<FocalEntry> entries);

  int frame_size() const { return frame_size_; }
  FocalSet frame() const { return full_set(frame_size_); }

  /// Focal sets with positive mass, sorted by bitmask value, no duplicates.
  const std::vector<FocalEntry>& focal() const { return focal_; }

  /// m(A); 0 if A is not focal.
  double mass(FocalSet set) const;
  /// m(∅) (the conflict carried by an unnormalised result).
  double empty_mass() const { return mass(kEmptySet); }
  /// μ = m(Θ).
  double uncertainty() const { return mass(frame()); }
  /// Σ m over all focal sets, ∅ included.
  double total() const;
  /// [m({θ1}), ..., m({θM})].
  std::vector<double> singleton_masses() const;

 private:
  MassFunction(int frame_size, std::vector<FocalEntry> focal)
      : frame_size_(frame_size), focal_(std::move(focal)) {}
  int frame_size_ = 1;
  std::vector<FocalEntry> focal_;
};

/// Opinions are closed-world, normalised mass functions; the alias documents intent.
using Opinion = MassFunction;

/// Checks that `m` is an opinion: m(∅) <= tolerance and |Σ m − 1| <= tolerance.
/// Errors name the empty-set mass or the sum.
Status validate_opinion(const MassFunction& m, double tolerance = 1e-9);

/// Bel(A) = Σ_{∅≠B⊆A} m(B). Precondition: A inside the frame.
double belief(const MassFunction& m, FocalSet a);
/// Pl(A) = Σ_{B∩A≠∅} m(B). Precondition: A inside the frame.
double plausibility(const MassFunction& m, FocalSet a);
/// q(A) = Σ_{B⊇A} m(B) (q(∅) = Σ m). Precondition: A inside the frame.
double commonality(const MassFunction& m, FocalSet a);
/// [Pl({θ1}), ..., Pl({θM})].
std::vector<double> singleton_plausibilities(const MassFunction& m);

}  // namespace bftsmpc::belief
