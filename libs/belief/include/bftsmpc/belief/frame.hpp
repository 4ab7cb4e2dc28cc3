#pragma once
// Frames of discernment and focal sets as bitmasks (docs/maths.md §1).
//
// A frame Θ = {θ1..θM} holds the M candidate trajectories of one traffic participant, M in
// [1, kMaxFrameSize]. A subset of Θ is a FocalSet: bit i set <=> θ_{i+1} is in the set, so
// candidate index i (0-based) is bit (1u << i). The empty set is 0, Θ is full_set(M).
//
// Thread-safety: plain value types and pure functions; safe to share const instances.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::belief {

/// Largest supported frame (number of candidates).
inline constexpr int kMaxFrameSize = 16;

/// A subset of the frame as a bitmask; bit i = candidate i (0-based).
using FocalSet = std::uint32_t;

inline constexpr FocalSet kEmptySet = 0;

/// Θ for a frame of `frame_size` candidates. Precondition: 1 <= frame_size <= kMaxFrameSize.
FocalSet full_set(int frame_size);

/// {θ_{index+1}}. Precondition: 0 <= index < kMaxFrameSize.
inline constexpr FocalSet singleton(int index) { return FocalSet{1} << index; }

/// |A|, the number of candidates in A.
int cardinality(FocalSet set);

/// True if every bit of `set` lies inside a frame of `frame_size` candidates.
bool is_within_frame(FocalSet set, int frame_size);

/// Checks a frame size: error "frame size N is outside [1, 16]" (names N).
Status validate_frame_size(int frame_size);

/// A frame with named candidates, used where sets are spelled by name (the CLI, conformance
/// vectors). Names are unique, non-empty; the order of `names()` is the bit order.
class Frame {
 public:
  /// Errors: empty name list ("frame is empty"), more than kMaxFrameSize names (names the count),
  /// an empty name (names its position), a duplicate name (names it).
  static Result<Frame> create(std::vector<std::string> names);

  int size() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  FocalSet full() const { return full_set(size()); }

  /// Index of `name`, or an error naming the unknown candidate and listing the frame.
  Result<int> index_of(std::string_view name) const;

  /// Bitmask of a set given by names. Duplicate names within one set are allowed (a set).
  /// Errors: a name not in the frame (names it and lists the frame).
  Result<FocalSet> set_of(const std::vector<std::string>& names) const;

  /// Names of the members of `set`, in frame order. Precondition: set within the frame.
  std::vector<std::string> names_of(FocalSet set) const;

 private:
  explicit Frame(std::vector<std::string> names) : names_(std::move(names)) {}
  std::vector<std::string> names_;
};

}  // namespace bftsmpc::belief
