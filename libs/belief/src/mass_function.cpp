#include "bftsmpc/belief/mass_function.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include "bftsmpc/common/check.hpp"
#include "internal.hpp"

namespace bftsmpc::belief {

namespace detail {

std::string format_set(FocalSet set) {
  std::string s = "{";
  bool first = true;
  for (int i = 0; i < 32; ++i) {
    if (set & (FocalSet{1} << i)) {
      if (!first) s += ",";
      s += std::to_string(i);
      first = false;
    }
  }
  s += "}";
  return s;
}

std::string fmt(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  // Prefer the short form when it round-trips.
  char shortbuf[64];
  std::snprintf(shortbuf, sizeof shortbuf, "%.6g", x);
  if (std::strtod(shortbuf, nullptr) == x) return shortbuf;
  return buf;
}

MassAccumulator::MassAccumulator(int frame_size) : frame_size_(frame_size), dense_(frame_size <= 12) {
  if (dense_) dense_mass_.assign(size_t{1} << frame_size, 0.0);
}

void MassAccumulator::add(FocalSet set, double mass) {
  if (dense_) {
    double& slot = dense_mass_[set];
    if (slot == 0.0) touched_.push_back(set);  // may repeat a set whose sum returned to 0; finish() dedups
    slot += mass;
  } else {
    sparse_.push_back({set, mass});
  }
}

MassFunction MassAccumulator::finish() {
  std::vector<FocalEntry> out;
  if (dense_) {
    std::sort(touched_.begin(), touched_.end());
    touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
    out.reserve(touched_.size());
    for (FocalSet s : touched_) {
      if (dense_mass_[s] != 0.0) out.push_back({s, dense_mass_[s]});
    }
    return MassFunction::from_trusted(frame_size_, std::move(out));
  }
  return MassFunction::from_trusted(frame_size_, std::move(sparse_));
}

Status check_same_frame(std::span<const MassFunction> inputs, const char* what) {
  if (inputs.empty()) return make_error(std::string(what) + ": no input mass functions");
  for (size_t i = 1; i < inputs.size(); ++i) {
    if (inputs[i].frame_size() != inputs[0].frame_size()) {
      return make_error(std::string(what) + ": input " + std::to_string(i) + " has a frame of " +
                        std::to_string(inputs[i].frame_size()) + " candidates, input 0 has " +
                        std::to_string(inputs[0].frame_size()));
    }
  }
  return Ok{};
}

}  // namespace detail

using detail::fmt;
using detail::format_set;

namespace {
// Sorts by set and sums duplicates, dropping exact zeros.
std::vector<FocalEntry> canonical(std::vector<FocalEntry> entries) {
  std::sort(entries.begin(), entries.end(),
            [](const FocalEntry& a, const FocalEntry& b) { return a.set < b.set; });
  std::vector<FocalEntry> out;
  out.reserve(entries.size());
  for (const auto& e : entries) {
    if (!out.empty() && out.back().set == e.set) {
      out.back().mass += e.mass;
    } else {
      out.push_back(e);
    }
  }
  std::erase_if(out, [](const FocalEntry& e) { return e.mass == 0.0; });
  return out;
}
}  // namespace

Result<MassFunction> MassFunction::create(int frame_size, std::vector<FocalEntry> entries,
                                          const MassOptions& options) {
  if (auto s = validate_frame_size(frame_size); !s) return s.error();
  if (!std::isfinite(options.sum_tolerance) || options.sum_tolerance < 0) {
    return make_error("sum_tolerance=" + fmt(options.sum_tolerance) + " must be finite and >= 0");
  }
  for (const auto& e : entries) {
    if (!std::isfinite(e.mass)) {
      return make_error("mass " + fmt(e.mass) + " of focal set " + format_set(e.set) + " is not finite");
    }
    if (e.mass < 0)
      return make_error("mass " + fmt(e.mass) + " of focal set " + format_set(e.set) + " is negative");
    if (!is_within_frame(e.set, frame_size)) {
      return make_error("focal set " + format_set(e.set) + " is outside the frame of " +
                        std::to_string(frame_size) + " candidates {0.." + std::to_string(frame_size - 1) +
                        "}");
    }
  }
  auto focal = canonical(std::move(entries));
  if (!options.allow_empty_set && !focal.empty() && focal.front().set == kEmptySet) {
    return make_error("mass " + fmt(focal.front().mass) +
                      " on the empty set (closed world: m(empty) must be 0)");
  }
  if (options.require_unit_sum) {
    double sum = 0;
    for (const auto& e : focal) sum += e.mass;
    if (std::abs(sum - 1.0) > options.sum_tolerance) {
      return make_error("masses sum to " + fmt(sum) + ", not 1 (tolerance " + fmt(options.sum_tolerance) +
                        ")");
    }
  }
  return MassFunction(frame_size, std::move(focal));
}

MassFunction MassFunction::vacuous(int frame_size) {
  return MassFunction(frame_size, {{full_set(frame_size), 1.0}});
}

Result<MassFunction> MassFunction::from_singletons(std::span<const double> singleton_beliefs,
                                                   double uncertainty, double sum_tolerance) {
  const int m = static_cast<int>(singleton_beliefs.size());
  if (auto s = validate_frame_size(m); !s) return s.error();
  std::vector<FocalEntry> entries;
  for (int i = 0; i < m; ++i) {
    double b = singleton_beliefs[static_cast<size_t>(i)];
    if (!std::isfinite(b) || b < 0) {
      return make_error("belief " + fmt(b) + " of candidate " + std::to_string(i) +
                        " must be finite and >= 0");
    }
    entries.push_back({singleton(i), b});
  }
  if (!std::isfinite(uncertainty) || uncertainty < 0) {
    return make_error("uncertainty " + fmt(uncertainty) + " must be finite and >= 0");
  }
  entries.push_back({full_set(m), uncertainty});
  MassOptions o;
  o.sum_tolerance = sum_tolerance;
  return create(m, std::move(entries), o);
}

MassFunction MassFunction::from_trusted(int frame_size, std::vector<FocalEntry> entries) {
  BFTSMPC_CHECK(frame_size >= 1 && frame_size <= kMaxFrameSize, "frame_size=" << frame_size);
  for (const auto& e : entries) {
    BFTSMPC_CHECK(std::isfinite(e.mass) && e.mass >= -1e-12, "mass=" << e.mass << " set=" << e.set);
    BFTSMPC_CHECK(is_within_frame(e.set, frame_size), "set=" << e.set << " frame_size=" << frame_size);
  }
  auto focal = canonical(std::move(entries));
  // Rounding can leave a tiny negative (e.g. 1 - sum); clamp it away.
  std::erase_if(focal, [](const FocalEntry& e) { return e.mass <= 0.0; });
  return MassFunction(frame_size, std::move(focal));
}

double MassFunction::mass(FocalSet set) const {
  auto it = std::lower_bound(focal_.begin(), focal_.end(), set,
                             [](const FocalEntry& e, FocalSet s) { return e.set < s; });
  return (it != focal_.end() && it->set == set) ? it->mass : 0.0;
}

double MassFunction::total() const {
  double s = 0;
  for (const auto& e : focal_) s += e.mass;
  return s;
}

std::vector<double> MassFunction::singleton_masses() const {
  std::vector<double> b(static_cast<size_t>(frame_size_), 0.0);
  for (const auto& e : focal_) {
    if (cardinality(e.set) == 1) b[static_cast<size_t>(std::countr_zero(e.set))] = e.mass;
  }
  return b;
}

Status validate_opinion(const MassFunction& m, double tolerance) {
  double e = m.empty_mass();
  if (e > tolerance)
    return make_error("not an opinion: mass " + fmt(e) + " on the empty set (conflict) must be 0");
  double s = m.total();
  if (std::abs(s - 1.0) > tolerance) return make_error("not an opinion: masses sum to " + fmt(s) + ", not 1");
  return Ok{};
}

double belief(const MassFunction& m, FocalSet a) {
  BFTSMPC_CHECK(is_within_frame(a, m.frame_size()), "set=" << a << " frame_size=" << m.frame_size());
  double s = 0;
  for (const auto& e : m.focal()) {
    if (e.set != kEmptySet && (e.set & ~a) == 0) s += e.mass;
  }
  return s;
}

double plausibility(const MassFunction& m, FocalSet a) {
  BFTSMPC_CHECK(is_within_frame(a, m.frame_size()), "set=" << a << " frame_size=" << m.frame_size());
  double s = 0;
  for (const auto& e : m.focal()) {
    if (e.set & a) s += e.mass;
  }
  return s;
}

double commonality(const MassFunction& m, FocalSet a) {
  BFTSMPC_CHECK(is_within_frame(a, m.frame_size()), "set=" << a << " frame_size=" << m.frame_size());
  double s = 0;
  for (const auto& e : m.focal()) {
    if ((a & ~e.set) == 0) s += e.mass;
  }
  return s;
}

std::vector<double> singleton_plausibilities(const MassFunction& m) {
  std::vector<double> pl(static_cast<size_t>(m.frame_size()), 0.0);
  for (const auto& e : m.focal()) {
    for (FocalSet s = e.set; s; s &= s - 1) pl[static_cast<size_t>(std::countr_zero(s))] += e.mass;
  }
  return pl;
}

}  // namespace bftsmpc::belief
