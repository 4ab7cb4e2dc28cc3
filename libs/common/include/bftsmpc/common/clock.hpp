#pragma once
// Injectable clocks: cores never read the wall clock directly, so runs can be replayed.

#include <atomic>
#include <chrono>
#include <cstdint>

namespace bftsmpc {

/// A source of time in nanoseconds. Thread-safe implementations only.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Nanoseconds since an arbitrary, fixed epoch; monotonic for SteadyClock.
  virtual int64_t now_ns() const = 0;
};

/// The process's steady clock.
class SteadyClock final : public Clock {
 public:
  int64_t now_ns() const override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

/// Wall clock (UNIX epoch), used for source timestamps on the wire.
class SystemClock final : public Clock {
 public:
  int64_t now_ns() const override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
  }
};

/// A clock that only moves when told to; for tests and deterministic replays.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(int64_t start_ns = 0) : t_(start_ns) {}
  int64_t now_ns() const override { return t_.load(); }
  void advance_ns(int64_t dt) { t_ += dt; }
  void set_ns(int64_t t) { t_ = t; }

 private:
  std::atomic<int64_t> t_;
};

}  // namespace bftsmpc
