#pragma once
// Private helpers shared by the belief sources.

#include <cmath>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "bftsmpc/belief/mass_function.hpp"

namespace bftsmpc::belief::detail {

/// "{0,2}" (0-based candidate indices) for messages.
std::string format_set(FocalSet set);

/// Shortest round-trip-ish formatting of a double for messages.
std::string fmt(double x);

/// Accumulates masses on focal sets: dense for small frames, sort-merge otherwise.
class MassAccumulator {
 public:
  explicit MassAccumulator(int frame_size);
  void add(FocalSet set, double mass);
  /// The accumulated mass function (zeros dropped).
  MassFunction finish();

 private:
  int frame_size_;
  bool dense_;
  std::vector<double> dense_mass_;
  std::vector<FocalSet> touched_;
  std::vector<FocalEntry> sparse_;
};

/// Error unless all inputs share one frame size; error for an empty list.
Status check_same_frame(std::span<const MassFunction> inputs, const char* what);

}  // namespace bftsmpc::belief::detail
