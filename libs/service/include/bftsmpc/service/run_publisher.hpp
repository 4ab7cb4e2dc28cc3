#pragma once
// The output writer of a stage service that serves run after run (docs/services.md, "Runs on
// long-lived services"). Every keyed topic has run_id in its key, so each run adds its own
// instances (an opinion and a risk per TP, a command per EV) to the writer. A transient-local
// writer keeps every instance it has not unregistered: a long-lived service handed every earlier
// run's last samples to each new late joiner (a player, a recorder, a monitor), and a Fast DDS
// writer refuses new keys once it holds 4 096 of them (fastdds_backend.cpp) — after ~1 300 runs
// of the highway. RunPublisher remembers the instances written since the last retire() and
// unregisters them when the run ends (StageRuns: stop, or a run that failed to start).
//
// Thread-safety: write() and retire() may be called from different threads (the stage's DDS
// callbacks and its run control); one mutex.

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/msg/messages.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

/// The key of a sample's instance, as text ("run/tp", "run/ev").
inline std::string instance_key(const msg::Opinion& m) { return std::to_string(m.run_id) + "/" + std::to_string(m.tp_id); }
inline std::string instance_key(const msg::RiskAssessment& m) {
  return std::to_string(m.run_id) + "/" + std::to_string(m.tp_id);
}
inline std::string instance_key(const msg::ControlCommand& m) { return std::to_string(m.run_id) + "/" + m.ev_id; }

/// How long retire() waits for matched readers to acknowledge the run's last samples before it
/// unregisters them (an unregistration replaces an instance's last sample in the writer's
/// history, so a reader still repairing it would lose it).
inline constexpr std::chrono::milliseconds kRetireAckWait{500};

template <typename T>
class RunPublisher {
 public:
  explicit RunPublisher(std::unique_ptr<transport::Publisher<T>> pub) : pub_(std::move(pub)) {}

  /// Publishes the sample and remembers its instance.
  Status write(const T& sample) {
    auto st = pub_->write(sample);
    if (st) {
      std::lock_guard<std::mutex> lk(mutex_);
      written_.try_emplace(instance_key(sample), sample);
    }
    return st;
  }

  /// Unregisters every instance written since the last retire(), after waiting up to
  /// kRetireAckWait for the readers' acknowledgements. Returns how many were unregistered, or the
  /// first refusal (the others are still tried; none is kept for another attempt).
  Result<std::size_t> retire() {
    std::map<std::string, T> done;
    {
      std::lock_guard<std::mutex> lk(mutex_);
      done.swap(written_);
    }
    if (done.empty()) return std::size_t{0};
    (void)pub_->wait_for_acknowledgments(kRetireAckWait);
    std::size_t n = 0;
    std::optional<Error> first;
    for (const auto& [key, sample] : done) {
      if (auto st = pub_->unregister_instance(sample); st) {
        ++n;
      } else if (!first) {
        first = Error{"instance " + key + ": " + st.error().message};
      }
    }
    if (first) return *first;
    return n;
  }

 private:
  std::unique_ptr<transport::Publisher<T>> pub_;
  std::mutex mutex_;
  std::map<std::string, T> written_;
};

}  // namespace bftsmpc::service
