#include "bftsmpc/belief/frame.hpp"

#include <bit>
#include <sstream>

#include "bftsmpc/common/check.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

FocalSet full_set(int frame_size) {
  BFTSMPC_CHECK(frame_size >= 1 && frame_size <= kMaxFrameSize, "frame_size=" << frame_size);
  return (FocalSet{1} << frame_size) - 1;
}

int cardinality(FocalSet set) { return std::popcount(set); }

bool is_within_frame(FocalSet set, int frame_size) {
  if (frame_size < 1 || frame_size > kMaxFrameSize) return false;
  return (set & ~full_set(frame_size)) == 0;
}

Status validate_frame_size(int frame_size) {
  if (frame_size < 1 || frame_size > kMaxFrameSize) {
    return make_error("frame size " + std::to_string(frame_size) + " is outside [1, " +
                      std::to_string(kMaxFrameSize) + "]" + (frame_size == 0 ? " (frame is empty)" : ""));
  }
  return Ok{};
}

namespace {
std::string list_names(const std::vector<std::string>& names) {
  std::string s = "[";
  for (size_t i = 0; i < names.size(); ++i) {
    if (i) s += ", ";
    s += names[i];
  }
  s += "]";
  return s;
}
}  // namespace

Result<Frame> Frame::create(std::vector<std::string> names) {
  if (names.empty()) return make_error("frame is empty: it needs at least one candidate");
  if (names.size() > static_cast<size_t>(kMaxFrameSize)) {
    return make_error("frame has " + std::to_string(names.size()) + " candidates, more than the maximum " +
                      std::to_string(kMaxFrameSize));
  }
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty()) return make_error("frame candidate " + std::to_string(i) + " has an empty name");
    for (size_t j = 0; j < i; ++j) {
      if (names[i] == names[j]) return make_error("frame candidate '" + names[i] + "' appears twice");
    }
  }
  return Frame(std::move(names));
}

Result<int> Frame::index_of(std::string_view name) const {
  for (size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<int>(i);
  }
  std::string msg = "candidate '";
  msg += name;
  msg += "' is not in the frame ";
  msg += list_names(names_);
  return make_error(msg);
}

Result<FocalSet> Frame::set_of(const std::vector<std::string>& names) const {
  FocalSet s = 0;
  for (const auto& n : names) {
    auto i = index_of(n);
    if (!i) return i.error();
    s |= singleton(*i);
  }
  return s;
}

std::vector<std::string> Frame::names_of(FocalSet set) const {
  BFTSMPC_CHECK(is_within_frame(set, size()), "set=" << set << " frame size=" << size());
  std::vector<std::string> out;
  for (int i = 0; i < size(); ++i) {
    if (set & singleton(i)) out.push_back(names_[static_cast<size_t>(i)]);
  }
  return out;
}

}  // namespace bftsmpc::belief
