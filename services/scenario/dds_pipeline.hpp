#pragma once
// The scenario player's DecisionPipeline over DDS: for step k it publishes the candidates, the
// evidence, the EV state and the tick of step k, then waits for the ControlCommand that answers
// that EV state (matched by step and input_source_timestamp_ns), and collects the opinions and
// risk assessments of step k for the recording.
//
//  - lockstep (default): waits up to step_timeout_s; a missing command fails the run with an
//    error naming the step and the last heartbeat state of each stage service.
//  - realtime: step k is published at t0 + k T (wall clock, T = the scenario's step); the command
//    must arrive before t0 + (k+1) T, else the previous command is reused and counted; once no
//    command has arrived for emergency_after_s, the EV gets the emergency braking input
//    (planner::emergency_brake_input) instead, recorded as fallback_brake and counted.
//
// Several EVs (docs/services.md "Several ego vehicles"; lockstep only): decide_all publishes the
// run's observation once (every EV a TP), one ego_state per EV (key ev_id), and waits for the
// command of every EV; each EV's planner process (bftsmpc-planner --ev ID) answers its own.
//
// Thread-safety: decide()/decide_all() run on one thread; the subscriber callbacks run on DDS threads and only
// store samples under the mutex.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>

#include "bftsmpc/scenario/multi_ev.hpp"
#include "bftsmpc/scenario/pipeline.hpp"
#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/shard.hpp"

namespace bftsmpc::scenario_service {

struct StepTiming {
  double latency_ms = 0;        ///< first publish of step k -> receipt of its command
  double fusion_hop_ms = 0;     ///< publish -> last opinion made (DDS hop + fusion)
  double belief_hop_ms = 0;     ///< last opinion made -> last risk made (DDS hop + risk mapping)
  double planner_in_ms = 0;     ///< last risk made -> solve start (DDS hop + planner bookkeeping)
  double solve_ms = 0;          ///< the planner's solve (all initial guesses)
  double command_hop_ms = 0;    ///< command made -> received here
  bool complete = false;        ///< all timestamps known
};

class DdsPipeline final : public scenario::DecisionPipeline, public scenario::MultiEvPipeline {
 public:
  struct Options {
    bool realtime = false;
    double step_timeout_s = 10.0;
    bool progress = false;
    std::string method;  ///< for ScenarioStep.method
    double emergency_after_s = 0.5;  ///< realtime: no command this long -> emergency braking
  };
  /// Creates the endpoints. `spec` (the run's specification, published by publish_spec) must
  /// outlive the pipeline. Errors: a publisher/subscriber could not be created.
  static Result<std::unique_ptr<DdsPipeline>> create(transport::Participant& participant,
                                                     const scenario::RunSpec& spec, const Options& options,
                                                     service::ShutdownWatcher& shutdown,
                                                     service::HealthReporter& health);
  ~DdsPipeline() override;

  /// Publishes the run spec (latched: stages that start later receive it too).
  Status publish_spec();
  /// Why wait_ready gave up.
  struct NotReady {
    enum class Kind {
      silent,       ///< some stage (or a reader/writer of the run) was never heard from; none refused
      refused,      ///< a stage could not configure the run, or a shard is served twice
      interrupted,  ///< a shutdown was requested
    };
    Kind kind = Kind::silent;
    std::string message;  ///< names what is missing, and any other run seen on the domain
  };
  /// Waits until the stage services report "ready" for this run (heartbeats), the volatile
  /// topics are matched, and (for at most service::kReaderMatchWait more, then with a warning)
  /// every reader on the domain is matched by the run's writers (reader_match.hpp), for at most
  /// `timeout`. nullopt when ready; otherwise why not (timeout: silent or refused; shutdown:
  /// interrupted). The message gives the time since `waiting_since` (the start of the player's
  /// wait, which may have begun on an earlier pipeline).
  std::optional<NotReady> wait_ready(std::chrono::milliseconds timeout,
                                     std::chrono::steady_clock::time_point waiting_since);
  /// Forgets everything received so far (stale transient-local samples of earlier runs).
  void clear();
  /// Wakes a waiting decide()/wait_ready() (call from the signal handler thread).
  void wake() {
    std::lock_guard<std::mutex> lk(mutex_);
    cv_.notify_all();
  }

  /// A single-EV run's step (the EV kDefaultEvId).
  Result<scenario::Decision> decide(const scenario::Observation& observation) override;
  /// A step of a run with several EVs (the spec's evs, lockstep): `run` on the wire, one ego_state
  /// per EV from views[i], one command per EV back.
  Result<std::vector<scenario::Decision>> decide_all(const std::vector<scenario::Observation>& views,
                                                     const scenario::Observation& run) override;

  const std::vector<StepTiming>& timings() const { return timings_; }
  int reused_commands() const { return reused_; }
  int emergency_commands() const { return emergency_; }
  /// Snapshot of the last heartbeat of every stage service of this run, "name: state (last error)".
  std::string services_state() const;
  /// Other runs seen on the domain (their run specs or heartbeats), "run N (scenario S)"; empty if none.
  std::string other_runs() const;
  /// Samples of other runs received (and ignored).
  int64_t foreign_samples() const;

 private:
  DdsPipeline() = default;
  /// The TPs of step k without a fresh opinion or risk assessment (made at or after t_pub), each
  /// with the stage shard that serves it: "no risk_assessment for TP 1 (belief shard 2/2)";
  /// empty if none. mutex_ held.
  std::string missing_tp_inputs_locked(int64_t k, int64_t t_pub, const std::vector<int>& tps) const;
  /// The processes of stage `name` that serve this run (state ready or running), by shard; with
  /// `recent_only` only those with a heartbeat in the last kLiveHeartbeat (so that the last
  /// heartbeat of a killed process is no duplicate of its restarted successor). mutex_ held.
  service::ShardSet live_shards_locked(const char* name, bool recent_only) const;
  /// Every shard served twice among the recently heard processes of the stages, "; "-joined;
  /// empty if none. mutex_ held.
  std::string shard_conflicts_locked() const;
  static constexpr std::chrono::milliseconds kLiveHeartbeat{3000};
  /// "who: topic m of n readers" for each writer of this run (the player's own, and every ready
  /// stage's heartbeat) that matches fewer readers than the domain has; empty when none.
  std::vector<std::string> unmatched_readers_now() const;
  /// Real time, no command for `silent_s` >= emergency_after_s: the emergency braking decision.
  scenario::Decision emergency(const scenario::Observation& obs, double silent_s);
  /// The step: `run` (TPs, evidence, tick) and the state of each EV (views[i].ego, last_applied).
  Result<std::vector<scenario::Decision>> decide_evs(const scenario::Observation& run,
                                                     const std::vector<const scenario::Observation*>& views);
  struct Received {
    std::map<std::string, msg::ControlCommand> commands;  ///< by ev_id
    std::map<std::string, int64_t> command_rx_ns;
    std::map<int, msg::Opinion> opinions;
    std::map<int, msg::RiskAssessment> risks;
  };

  const scenario::RunSpec* spec_ = nullptr;
  std::vector<std::string> ev_ids_;  ///< the run's EVs, in order (kDefaultEvId alone for one EV)
  Options options_;
  service::ShutdownWatcher* shutdown_ = nullptr;
  service::HealthReporter* health_ = nullptr;
  transport::Participant* part_ = nullptr;
  std::chrono::steady_clock::time_point created_;
  std::unique_ptr<transport::Publisher<msg::RunSpec>> spec_pub_;
  std::unique_ptr<transport::Publisher<msg::ScenarioStep>> step_pub_;
  std::unique_ptr<transport::Publisher<msg::EgoState>> ego_pub_;
  std::unique_ptr<transport::Publisher<msg::CandidateTrajectories>> cand_pub_;
  std::unique_ptr<transport::Publisher<msg::Evidence>> ev_pub_;
  std::unique_ptr<transport::Subscriber<msg::ControlCommand>> cmd_sub_;
  std::unique_ptr<transport::Subscriber<msg::Opinion>> op_sub_;
  std::unique_ptr<transport::Subscriber<msg::RiskAssessment>> risk_sub_;
  std::unique_ptr<transport::Subscriber<msg::Heartbeat>> hb_sub_;
  std::unique_ptr<transport::Subscriber<msg::RunSpec>> spec_sub_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<int64_t, Received> rx_;
  std::map<std::pair<std::string, uint32_t>, msg::Heartbeat> heartbeats_;  // (service, pid)
  std::map<std::pair<std::string, uint32_t>, std::chrono::steady_clock::time_point> heartbeat_rx_;
  /// When each (service, pid) was first heard: a successor's first heartbeat after a process's
  /// last one marks that process as replaced (live_shards_locked).
  std::map<std::pair<std::string, uint32_t>, std::chrono::steady_clock::time_point> heartbeat_first_rx_;
  std::map<uint32_t, std::string> other_runs_;                             // run id -> scenario
  int64_t foreign_ = 0;

  scenario::Command last_command_{};

  std::optional<scenario::Decision> last_decision_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<StepTiming> timings_;
  int reused_ = 0;
  int emergency_ = 0;
  std::chrono::steady_clock::time_point last_command_at_;  ///< realtime: receipt of the last applied command
};

}  // namespace bftsmpc::scenario_service
