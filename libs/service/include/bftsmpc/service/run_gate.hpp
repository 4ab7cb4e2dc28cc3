#pragma once
// Which run a stage service serves. A stage serves one run at a time, keyed by run_id:
//  - idle, a RunSpec arrives: the service starts that run, unless it was started with a list of
//    run ids (--run-id, as the launcher does) that does not contain it;
//  - serving run R: RunSpecs of other runs are counted (`foreign_run_specs`) and the newest is
//    kept as pending; every sample whose run_id is not R is counted (`foreign_samples`) and
//    ignored, never mixed into R's steps;
//  - idle, a sample of a run it may serve arrives before that run's RunSpec (a stage restarted
//    mid-run gets the current step's samples, transient-local history, and the run spec in any
//    order): the sample is held (`held_samples`, at most kMaxHeld, the oldest dropped) and handed
//    to the service when that run starts, as if the spec had come first;
//  - RunControl "stop" of R: the service becomes idle and starts the pending run, if any;
//    "shutdown" of R (or of an allowed run) ends the process; commands of other runs are counted.
// Two runs on one DDS domain therefore never corrupt each other (docs/services.md, "Isolated
// runs").
//
// Thread-safety: not thread-safe (used by one thread at a time: under the service's lock,
// stage_main.hpp).

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bftsmpc/msg/messages.hpp"
#include "bftsmpc/service/runtime.hpp"

namespace bftsmpc::service {

class RunGate {
 public:
  /// Samples held for runs that have not started yet, at most.
  static constexpr std::size_t kMaxHeld = 4096;

  /// `allowed`: the run ids this service may serve; empty = any.
  RunGate(HealthReporter& health, std::vector<uint32_t> allowed) : health_(health), allowed_(std::move(allowed)) {}

  /// A RunSpec arrived. Returns it when the service should configure that run now (the caller then
  /// calls started() or failed()); nullopt when it is the current run again (transient-local
  /// re-delivery), a run this service may not serve, or another run while one is served (kept as
  /// pending, counted).
  std::optional<msg::RunSpec> on_spec(const msg::RunSpec& m) {
    if (m.run_id == 0) {
      health_.add_counter("malformed_samples");
      health_.report_error("run_spec with run_id 0 ignored (0 means no run)");
      return std::nullopt;
    }
    if (current_ && m.run_id == *current_) return std::nullopt;
    if (!may_serve(m.run_id) || finished_.count(m.run_id)) {
      health_.add_counter("foreign_run_specs");
      return std::nullopt;
    }
    if (current_) {
      health_.add_counter("foreign_run_specs");
      if (!pending_ || pending_->run_id != m.run_id)
        health_.report_error("run_spec of run " + std::to_string(m.run_id) + " while serving run " +
                             std::to_string(*current_) + ": it waits until run " + std::to_string(*current_) +
                             " stops");
      pending_ = m;
      return std::nullopt;
    }
    return m;
  }

  /// The caller configured run `run_id` successfully.
  void started(uint32_t run_id) {
    current_ = run_id;
    if (pending_ && pending_->run_id == run_id) pending_.reset();
    health_.set_counter("run_id", run_id);
  }
  /// The caller could not configure run `run_id` (it reports why); the service stays idle.
  void failed(uint32_t run_id) {
    finished_.insert(run_id);
    if (pending_ && pending_->run_id == run_id) pending_.reset();
  }

  /// What a RunControl asks of this service.
  enum class Action { none, stop, shutdown };
  Action on_control(const msg::RunControl& rc) {
    const bool mine = (current_ && rc.run_id == *current_) || (!allowed_.empty() && may_serve(rc.run_id));
    if (rc.command == "shutdown") {
      if (mine || (!current_ && allowed_.empty())) return Action::shutdown;
      health_.add_counter("foreign_run_controls");
      return Action::none;
    }
    if (rc.command == "stop") {
      if (current_ && rc.run_id == *current_) {
        finished_.insert(*current_);
        current_.reset();
        health_.set_counter("run_id", 0);
        return Action::stop;
      }
      if (!mine) health_.add_counter("foreign_run_controls");
      finished_.insert(rc.run_id);  // a stopped run is never started later (late RunSpec)
      if (pending_ && pending_->run_id == rc.run_id) pending_.reset();
      return Action::none;
    }
    health_.report_error("run_control: unknown command '" + rc.command + "' (run " + std::to_string(rc.run_id) + ")",
                         rc.step);
    return Action::none;
  }

  /// After a stop: the RunSpec that waited, if any (handed out once).
  std::optional<msg::RunSpec> take_pending() { return std::exchange(pending_, std::nullopt); }

  /// Whether a sample of `run_id` would be held now (see hold_if_early).
  bool is_early(uint32_t run_id) const {
    return !current_ && run_id != 0 && may_serve(run_id) && !finished_.count(run_id);
  }
  /// A sample of `run_id` that arrives while no run is served, of a run this service may serve and
  /// that has not finished: keeps `handle` (which hands the sample to the service) and returns
  /// true; otherwise false (the caller handles the sample now).
  bool hold_if_early(uint32_t run_id, std::function<void()> handle) {
    if (!is_early(run_id)) return false;
    if (held_.size() >= kMaxHeld) {
      held_.pop_front();
      health_.add_counter("ignored_samples");
    }
    held_.push_back({run_id, std::move(handle)});
    health_.add_counter("held_samples");
    return true;
  }
  /// Once run `run_id` has started: the held samples of it, in arrival order (the others are
  /// dropped and counted as ignored).
  std::vector<std::function<void()>> take_held(uint32_t run_id) {
    std::vector<std::function<void()>> out;
    for (auto& h : held_)
      if (h.run_id == run_id)
        out.push_back(std::move(h.handle));
      else
        health_.add_counter("ignored_samples");
    held_.clear();
    return out;
  }

  /// True if a sample of `run_id` belongs to the served run; otherwise counts it and returns false.
  bool admits(uint32_t run_id) {
    if (current_ && run_id == *current_) return true;
    health_.add_counter(current_ ? "foreign_samples" : "ignored_samples");
    return false;
  }

  bool serving() const { return current_.has_value(); }
  uint32_t current() const { return current_.value_or(0); }

 private:
  bool may_serve(uint32_t run_id) const {
    return allowed_.empty() || std::find(allowed_.begin(), allowed_.end(), run_id) != allowed_.end();
  }

  HealthReporter& health_;
  std::vector<uint32_t> allowed_;
  std::optional<uint32_t> current_;
  std::optional<msg::RunSpec> pending_;
  std::set<uint32_t> finished_;  ///< stopped or failed runs: their latched specs never start
  struct Held {
    uint32_t run_id;
    std::function<void()> handle;
  };
  std::deque<Held> held_;  ///< samples that came before their run's spec (hold_if_early)
};

}  // namespace bftsmpc::service
