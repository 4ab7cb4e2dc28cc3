#pragma once
// Assembles the steps of one run from samples that arrive on several topics, in any order, and
// hands out complete steps by one of two rules (docs/services.md, "Step assembly"):
//  - oldest_first (perception_fusion): steps are served strictly in order; a complete step waits
//    for every older pending step to be complete (fusion state — time update, perturbation
//    windows — must see every step, in order).
//  - newest_only (planner): the newest complete step is served; every older pending step is
//    dropped (complete ones counted as `skipped`, incomplete ones as `dropped_incomplete`). In
//    lockstep there is never more than one pending step; in real time a slow planner catches up
//    instead of working through a backlog.
// At most `max_pending` steps are held; a sample of a further step drops the oldest pending step
// (counted as `overflow_dropped`, its number handed out by take_overflowed() for a diagnostic).
// A sample of a step at or before the last served one is `stale` (counted, slot() returns null).
//
// Thread-safety: not thread-safe (one per service, used by one thread at a time: under the
// service's lock, stage_main.hpp).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::service {

enum class ServeRule { oldest_first, newest_only };

struct StepAssemblerCounts {
  int64_t stale = 0;               ///< samples of a step already served or dropped
  int64_t overflow_dropped = 0;    ///< pending steps dropped because max_pending was exceeded
  int64_t skipped = 0;             ///< newest_only: complete steps passed over for a newer one
  int64_t dropped_incomplete = 0;  ///< newest_only: incomplete steps older than the served one
  int64_t dropped_on_rejoin = 0;   ///< drop_pending_before: steps that could never complete
};

template <typename Parts>
class StepAssembler {
 public:
  /// `complete(parts)` says whether a step has every part. Precondition: max_pending >= 1.
  StepAssembler(ServeRule rule, std::size_t max_pending, std::function<bool(const Parts&)> complete)
      : rule_(rule), max_pending_(max_pending), complete_(std::move(complete)) {
    BFTSMPC_CHECK(max_pending_ >= 1, "max_pending=" << max_pending_);
  }

  /// The parts of step `step`, for the caller to fill in; null (and counted stale) if the step
  /// was already served or dropped. May drop the oldest pending step (see the header comment).
  Parts* slot(int64_t step) {
    if (step <= last_served_) {
      ++counts_.stale;
      return nullptr;
    }
    auto [it, inserted] = pending_.try_emplace(step);
    if (inserted) {
      while (pending_.size() > max_pending_) {
        const int64_t oldest = pending_.begin()->first;
        pending_.erase(pending_.begin());
        last_served_ = std::max(last_served_, oldest);
        overflowed_.push_back(oldest);
        ++counts_.overflow_dropped;
      }
      it = pending_.find(step);
      if (it == pending_.end()) return nullptr;  // the new step itself was the oldest
    }
    return &it->second;
  }

  /// The next step to serve by the rule, moved out (with its step number), or nullopt.
  std::optional<std::pair<int64_t, Parts>> next() {
    if (pending_.empty()) return std::nullopt;
    auto chosen = pending_.end();
    if (rule_ == ServeRule::oldest_first) {
      if (complete_(pending_.begin()->second)) chosen = pending_.begin();
    } else {
      for (auto it = pending_.begin(); it != pending_.end(); ++it)
        if (complete_(it->second)) chosen = it;
      if (chosen != pending_.end())
        for (auto it = pending_.begin(); it != chosen; ++it) ++(complete_(it->second) ? counts_.skipped : counts_.dropped_incomplete);
    }
    if (chosen == pending_.end()) return std::nullopt;
    std::pair<int64_t, Parts> out{chosen->first, std::move(chosen->second)};
    pending_.erase(pending_.begin(), std::next(chosen));
    last_served_ = out.first;
    return out;
  }

  /// Drops every pending step older than `step` whose parts satisfy `never_complete` (a service
  /// that joined mid-run holds ticks whose other samples were replaced before it joined); the
  /// dropped steps count as served. Returns their numbers, oldest first.
  std::vector<int64_t> drop_pending_before(int64_t step, const std::function<bool(const Parts&)>& never_complete) {
    std::vector<int64_t> dropped;
    for (auto it = pending_.begin(); it != pending_.end() && it->first < step;) {
      if (!never_complete(it->second)) {
        ++it;
        continue;
      }
      dropped.push_back(it->first);
      it = pending_.erase(it);
    }
    // Served up to the newest dropped step older than every step still pending (a pending step
    // must not become stale).
    for (int64_t d : dropped)
      if (pending_.empty() || d < pending_.begin()->first) last_served_ = std::max(last_served_, d);
    counts_.dropped_on_rejoin += static_cast<int64_t>(dropped.size());
    return dropped;
  }
  /// Steps dropped by overflow since the last call (oldest first).
  std::vector<int64_t> take_overflowed() { return std::exchange(overflowed_, {}); }
  /// Forgets every pending step and the served position (a new run).
  void reset() {
    pending_.clear();
    overflowed_.clear();
    last_served_ = -1;
    counts_ = {};
  }
  const StepAssemblerCounts& counts() const { return counts_; }
  std::size_t pending() const { return pending_.size(); }
  /// The last step served or dropped, -1 before the first.
  int64_t last_served() const { return last_served_; }

 private:
  ServeRule rule_;
  std::size_t max_pending_;
  std::function<bool(const Parts&)> complete_;
  std::map<int64_t, Parts> pending_;
  std::vector<int64_t> overflowed_;
  int64_t last_served_ = -1;
  StepAssemblerCounts counts_;
};

}  // namespace bftsmpc::service
