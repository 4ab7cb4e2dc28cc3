// `bftsmpc replay`: a recording back onto a domain with its original timing, or a run's planner
// inputs into a planner under test in lockstep (docs/record.md).

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <iostream>
#include <map>
#include <mutex>
#include <type_traits>

#include "bag.hpp"
#include "bftsmpc/monitor/canonical_topics.hpp"
#include "bftsmpc/monitor/msg_json.hpp"
#include "monitor_core.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "commands.hpp"
#include "common.hpp"

namespace bftsmpc::record {

bool CommonSetup::selected(const std::string& name) const {
  return topics.empty() || std::find(topics.begin(), topics.end(), name) != topics.end();
}

Result<CommonSetup> resolve_common(int domain, const std::string& transport, const std::vector<std::string>& topics) {
  if (domain < 0) return make_error("--domain D is required (" + std::to_string(transport::kMinDomainId) + ".." +
                                    std::to_string(transport::kMaxDomainId) + ")");
  if (domain < transport::kMinDomainId || domain > transport::kMaxDomainId)
    return make_error("bad --domain " + std::to_string(domain) + ": DDS domain ids are " +
                      std::to_string(transport::kMinDomainId) + ".." + std::to_string(transport::kMaxDomainId));
  CommonSetup c;
  auto b = transport::resolve_backend(transport.empty() ? std::nullopt : std::optional<std::string>(transport));
  if (!b) return b.error();
  c.backend = *b;
  std::vector<std::string> canonical;
  monitor::for_each_canonical_topic([&](const auto& t) { canonical.emplace_back(t.name); });
  for (const auto& t : topics) {
    auto n = monitor::resolve_topic_name(t, canonical);
    if (!n) return make_error("--topics: " + n.error().message);
    c.topics.push_back(*n);
  }
  return c;
}

namespace {

template <typename T>
Result<T> decode(const BagMessage& m, const std::string& topic) {
  try {
    return nlohmann::json::from_cbor(m.data).get<T>();
  } catch (const std::exception& e) {
    return make_error("topic " + topic + ": undecodable message at " + std::to_string(m.reception_ns) + ": " + e.what());
  }
}

/// One topic's publisher that writes a recorded message.
struct Player {
  std::string name;
  std::function<Status(const BagMessage&)> play;
  std::function<int32_t()> matched;
  std::function<bool(std::chrono::milliseconds)> wait_acks;
  std::shared_ptr<void> publisher;
  uint64_t written = 0;
};

Result<std::map<int64_t, Player>> make_players(transport::Participant& part, const std::vector<BagTopic>& topics,
                                               const CommonSetup& setup) {
  std::map<int64_t, Player> out;
  std::optional<Error> error;
  for (const auto& bt : topics) {
    if (!setup.selected(bt.name)) continue;
    if (bt.serialization_format != kSerializationFormat) {
      error = make_error("topic " + bt.name + ": serialization format '" + bt.serialization_format + "' (expected " +
                         kSerializationFormat + ")");
      break;
    }
    bool known = false;
    monitor::for_each_canonical_topic([&](const auto& topic) {
      using T = typename std::decay_t<decltype(topic)>::value_type;
      if (error || topic.name != bt.name) return;
      known = true;
      auto pub = part.create_publisher(topic);
      if (!pub) {
        error = pub.error();
        return;
      }
      std::shared_ptr<transport::Publisher<T>> p(std::move(*pub));
      Player pl;
      pl.name = bt.name;
      pl.play = [p, name = bt.name](const BagMessage& m) -> Status {
        auto s = decode<T>(m, name);
        if (!s) return s.error();
        return p->write(*s);
      };
      pl.matched = [p] { return p->matched_count(); };
      pl.wait_acks = [p](std::chrono::milliseconds t) { return p->wait_for_acknowledgments(t); };
      pl.publisher = p;
      out.emplace(bt.id, std::move(pl));
    });
    if (error) break;
    if (!known) std::cerr << "bftsmpc replay: topic " << bt.name << " is not a bftsmpc topic: skipped\n";
  }
  if (error) return *error;
  return out;
}

constexpr std::chrono::seconds kReaderWait{30};
constexpr std::chrono::seconds kAckWait{10};

int replay_timed(const ReplayOptions& o, const CommonSetup& setup, Bag& bag, service::ShutdownWatcher& shutdown) {
  auto topics = bag.topics();
  if (!topics) return failure("replay", topics.error().message);
  auto part = transport::make_participant(setup.backend, o.domain, {.name = "bftsmpc-replay"});
  if (!part) return failure("replay", part.error().message);
  auto players = make_players(**part, *topics, setup);
  if (!players) return failure("replay", players.error().message);
  if (o.wait_readers > 0) {
    const auto deadline = std::chrono::steady_clock::now() + kReaderWait;
    for (auto& [id, p] : *players)
      if (!transport::wait_until([&] { return p.matched() >= o.wait_readers; }, deadline))
        return failure("replay", fmt::format("--wait-readers {}: topic {} has {} matched reader(s) after {} s",
                                             o.wait_readers, p.name, p.matched(), kReaderWait.count()));
  }
  std::vector<int64_t> ids;
  for (const auto& [id, p] : *players) ids.push_back(id);
  if (ids.empty()) return failure("replay", o.file + ": no topic to replay");
  std::cerr << "bftsmpc replay: " << o.file << " onto DDS domain " << o.domain << " at rate " << o.rate << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<int64_t> first_ns;
  std::optional<Error> error;
  bool interrupted = false;
  uint64_t total = 0;
  auto st = bag.for_each_message(ids, [&](const BagMessage& m) {
    if (!first_ns) first_ns = m.reception_ns;
    const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(static_cast<double>(m.reception_ns - *first_ns) * 1e-9 / o.rate));
    while (std::chrono::steady_clock::now() < due)
      if (shutdown.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(due - std::chrono::steady_clock::now()) +
                            std::chrono::milliseconds(1))) {
        interrupted = true;
        return false;
      }
    auto& p = players->at(m.topic_id);
    if (auto s = p.play(m); !s) {
      error = s.error();
      return false;
    }
    ++p.written;
    ++total;
    return true;
  });
  if (!st) return failure("replay", st.error().message);
  if (error) return failure("replay", error->message);
  for (auto& [id, p] : *players)
    if (!p.wait_acks(kAckWait)) std::cerr << "bftsmpc replay: " << p.name << ": not every sample acknowledged\n";
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << fmt::format("bftsmpc replay: {} messages on {} topics in {:.1f} s{}\n", total, players->size(), secs,
                           interrupted ? " (interrupted)" : "");
  for (const auto& [id, p] : *players) std::cout << fmt::format("  {:<32} {:>8}\n", p.name, p.written);
  return interrupted ? kExitSignalled : kExitOk;
}

// ---------------------------------------------------------------------------------------------
// --into planner

/// A run's planner inputs of one step and the command the recorded planner answered.
struct RecordedStep {
  std::optional<msg::ScenarioStep> tick;
  std::optional<msg::EgoState> ego;
  std::map<int32_t, msg::CandidateTrajectories> candidates;
  std::map<int32_t, msg::RiskAssessment> risk;
  std::optional<msg::ControlCommand> command;
};

struct RecordedRun {
  msg::RunSpec spec;
  std::map<int64_t, RecordedStep> steps;
};

/// Reads the first run spec of the recording and that run's planner inputs and commands.
Result<RecordedRun> load_run(const Bag& bag) {
  auto topics = bag.topics();
  if (!topics) return topics.error();
  std::map<int64_t, std::string> names;
  for (const auto& t : *topics) names[t.id] = t.name;
  RecordedRun run;
  bool have_spec = false;
  std::optional<Error> error;
  // Decodes message m of topic n into `into`; false (and `error` set) when it does not decode.
  auto decode_into = [&](const BagMessage& m, const std::string& n, auto& into) {
    using T = std::decay_t<decltype(into)>;
    auto s = decode<T>(m, n);
    if (!s) {
      error = s.error();
      return false;
    }
    into = std::move(*s);
    return true;
  };
  auto st = bag.for_each_message({}, [&](const BagMessage& m) {
    const std::string& n = names[m.topic_id];
    auto take = [&](auto& into, auto) { return decode_into(m, n, into); };
    if (n == topics::run_spec.name && !have_spec) {
      if (!take(run.spec, std::type_identity<msg::RunSpec>{})) return false;
      have_spec = true;
    }
    return true;
  });
  if (!st) return st.error();
  if (error) return *error;
  if (!have_spec) return make_error("no bftsmpc/run_spec in the recording: nothing to feed a planner");
  // A second pass for the run's samples: the run spec (transient-local) can reach the recorder
  // after the first step's samples when its writer matched the recorder later.
  st = bag.for_each_message({}, [&](const BagMessage& m) {
    const std::string& n = names[m.topic_id];
    auto take = [&](auto& into, auto) { return decode_into(m, n, into); };
    const uint32_t rid = run.spec.run_id;
    if (n == topics::scenario_step.name) {
      msg::ScenarioStep s;
      if (!take(s, std::type_identity<msg::ScenarioStep>{})) return false;
      if (s.run_id == rid) run.steps[s.step].tick = s;
    } else if (n == topics::ego_state.name) {
      msg::EgoState s;
      if (!take(s, std::type_identity<msg::EgoState>{})) return false;
      if (s.run_id == rid) run.steps[s.step].ego = s;
    } else if (n == topics::candidate_trajectories.name) {
      msg::CandidateTrajectories s;
      if (!take(s, std::type_identity<msg::CandidateTrajectories>{})) return false;
      if (s.run_id == rid) run.steps[s.step].candidates[s.tp_id] = s;
    } else if (n == topics::risk_assessment.name) {
      msg::RiskAssessment s;
      if (!take(s, std::type_identity<msg::RiskAssessment>{})) return false;
      if (s.run_id == rid) run.steps[s.step].risk[s.tp_id] = s;
    } else if (n == topics::control_command.name) {
      msg::ControlCommand s;
      if (!take(s, std::type_identity<msg::ControlCommand>{})) return false;
      if (s.run_id == rid) run.steps[s.step].command = s;
    }
    return true;
  });
  if (!st) return st.error();
  if (error) return *error;
  for (auto it = run.steps.begin(); it != run.steps.end();)  // a step without tick/ego/command cannot be compared
    it = it->second.tick && it->second.ego && it->second.command ? std::next(it) : run.steps.erase(it);
  if (run.steps.empty()) return make_error("run " + std::to_string(run.spec.run_id) + ": no complete recorded step");
  return run;
}

/// Largest absolute difference of the planned trajectories (every state field), inf if the sizes differ.
double planned_difference(const msg::ControlCommand& a, const msg::ControlCommand& b) {
  if (a.planned.size() != b.planned.size()) return std::numeric_limits<double>::infinity();
  double d = 0;
  for (size_t i = 0; i < a.planned.size(); ++i) {
    const auto &x = a.planned[i], &y = b.planned[i];
    for (double v : {x.t_s - y.t_s, x.x_m - y.x_m, x.vx_mps - y.vx_mps, x.y_m - y.y_m, x.vy_mps - y.vy_mps,
                     x.ax_mps2 - y.ax_mps2, x.ay_mps2 - y.ay_mps2})
      d = std::max(d, std::abs(v));
  }
  return d;
}

/// Equal in everything the planner decides (not in the timing fields).
bool same_command(const msg::ControlCommand& a, const msg::ControlCommand& b) {
  return a.ax_mps2 == b.ax_mps2 && a.ay_mps2 == b.ay_mps2 && planned_difference(a, b) == 0 &&
         a.solver_status == b.solver_status && a.reason == b.reason && a.iterations == b.iterations &&
         a.cost == b.cost && a.input_step == b.input_step;
}

int replay_into_planner(const ReplayOptions& o, const CommonSetup& setup, Bag& bag,
                        service::ShutdownWatcher& shutdown) {
  auto run = load_run(bag);
  if (!run) return failure("replay", o.file + ": " + run.error().message);
  auto part = transport::make_participant(setup.backend, o.domain, {.name = "bftsmpc-replay"});
  if (!part) return failure("replay", part.error().message);
  std::mutex mutex;
  std::condition_variable cv;
  std::map<int64_t, msg::ControlCommand> answers;
  bool planner_configured = false;
  const uint32_t rid = run->spec.run_id;
  auto cmd_sub = (*part)->create_subscriber(topics::control_command, [&](const msg::ControlCommand& c,
                                                                          const transport::SampleInfo&) {
    if (c.run_id != rid) return;
    {
      std::lock_guard<std::mutex> lk(mutex);
      answers[c.step] = c;
    }
    cv.notify_all();
  });
  auto hb_sub = (*part)->create_subscriber(topics::heartbeat, [&](const msg::Heartbeat& h, const transport::SampleInfo&) {
    if (h.service_name != "planner" || (h.state != "ready" && h.state != "running")) return;
    for (const auto& c : h.counters)
      if (c.name == "run_id" && static_cast<uint32_t>(c.value) == rid) {
        {
          std::lock_guard<std::mutex> lk(mutex);
          planner_configured = true;
        }
        cv.notify_all();
      }
  });
  auto spec_pub = (*part)->create_publisher(topics::run_spec);
  auto ctl_pub = (*part)->create_publisher(topics::run_control);
  auto tick_pub = (*part)->create_publisher(topics::scenario_step);
  auto ego_pub = (*part)->create_publisher(topics::ego_state);
  auto cand_pub = (*part)->create_publisher(topics::candidate_trajectories);
  auto risk_pub = (*part)->create_publisher(topics::risk_assessment);
  for (const Status& s : {cmd_sub ? Status(Ok{}) : Status(cmd_sub.error()), hb_sub ? Status(Ok{}) : Status(hb_sub.error()),
                          spec_pub ? Status(Ok{}) : Status(spec_pub.error()), ctl_pub ? Status(Ok{}) : Status(ctl_pub.error()),
                          tick_pub ? Status(Ok{}) : Status(tick_pub.error()), ego_pub ? Status(Ok{}) : Status(ego_pub.error()),
                          cand_pub ? Status(Ok{}) : Status(cand_pub.error()), risk_pub ? Status(Ok{}) : Status(risk_pub.error())})
    if (!s) return failure("replay", s.error().message);

  // The planner under test: its readers of every input and its command writer.
  const auto deadline = std::chrono::steady_clock::now() + kReaderWait;
  const bool found = transport::wait_until(
      [&] {
        return (*spec_pub)->matched_count() >= 1 && (*tick_pub)->matched_count() >= 1 &&
               (*ego_pub)->matched_count() >= 1 && (*cand_pub)->matched_count() >= 1 &&
               (*risk_pub)->matched_count() >= 1 && (*cmd_sub)->matched_count() >= 1;
      },
      deadline);
  if (!found)
    return failure("replay", fmt::format("--into planner: no planner on DDS domain {} after {} s (start "
                                         "bftsmpc-planner with domain_id {} first)",
                                         o.domain, kReaderWait.count(), o.domain));
  if (auto s = (*spec_pub)->write(run->spec); !s) return failure("replay", s.error().message);
  {
    std::unique_lock<std::mutex> lk(mutex);
    if (!cv.wait_until(lk, deadline, [&] { return planner_configured || shutdown.requested(); }))
      return failure("replay", fmt::format("--into planner: the planner did not take run {} within {} s", rid,
                                           kReaderWait.count()));
  }
  std::cerr << "bftsmpc replay: run " << rid << " (" << run->steps.size() << " steps) into the planner on DDS domain "
            << o.domain << "\n";
  std::cout << fmt::format("{:>5} {:>11} {:>11} {:>11} {:>11} {:>10} {:>12}  {}\n", "step", "rec_ax", "rec_ay",
                           "new_ax", "new_ay", "max|du|", "max|dplan|", "status rec/new");
  int identical = 0, compared = 0;
  double worst_du = 0, worst_plan = 0;
  const auto timeout = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(o.step_timeout_s));
  for (const auto& [k, st] : run->steps) {
    if (shutdown.requested()) break;
    for (const auto& [tp, c] : st.candidates)
      if (auto s = (*cand_pub)->write(c); !s) return failure("replay", s.error().message);
    for (const auto& [tp, r] : st.risk)
      if (auto s = (*risk_pub)->write(r); !s) return failure("replay", s.error().message);
    if (auto s = (*ego_pub)->write(*st.ego); !s) return failure("replay", s.error().message);
    if (auto s = (*tick_pub)->write(*st.tick); !s) return failure("replay", s.error().message);
    msg::ControlCommand got;
    {
      std::unique_lock<std::mutex> lk(mutex);
      const int64_t step = k;
      if (!cv.wait_for(lk, timeout, [&] { return answers.count(step) > 0 || shutdown.requested(); }))
        return failure("replay", fmt::format("step {}: no command from the planner within --step-timeout {} s", k,
                                             o.step_timeout_s));
      if (shutdown.requested()) break;
      got = answers.at(step);
    }
    const auto& rec = *st.command;
    const double du = std::max(std::abs(rec.ax_mps2 - got.ax_mps2), std::abs(rec.ay_mps2 - got.ay_mps2));
    const double dplan = planned_difference(rec, got);
    const bool same = same_command(rec, got);
    ++compared;
    identical += same ? 1 : 0;
    worst_du = std::max(worst_du, du);
    worst_plan = std::max(worst_plan, dplan);
    std::cout << fmt::format("{:>5} {:>11.6f} {:>11.6f} {:>11.6f} {:>11.6f} {:>10.3g} {:>12.3g}  {}/{}{}\n", k,
                             rec.ax_mps2, rec.ay_mps2, got.ax_mps2, got.ay_mps2, du, dplan, rec.solver_status,
                             got.solver_status, same ? "  identical" : "");
  }
  msg::RunControl stop;
  stop.run_id = rid;
  stop.command = "stop";
  stop.mode = "lockstep";
  (void)(*ctl_pub)->write(stop);
  (void)(*ctl_pub)->wait_for_acknowledgments(kAckWait);
  std::cout << fmt::format("bftsmpc replay --into planner: run {}: {} of {} steps identical; max |du| {:.3g} m/s^2, "
                           "max |dplan| {:.3g}{}\n",
                           rid, identical, compared, worst_du, worst_plan, shutdown.requested() ? " (interrupted)" : "");
  return shutdown.requested() ? kExitSignalled : kExitOk;
}

}  // namespace

int run_replay(const ReplayOptions& o, service::ShutdownWatcher& shutdown) {
  auto setup = resolve_common(o.domain, o.transport, o.topics);
  if (!setup) return usage("replay", setup.error().message);
  if (!(o.rate > 0) || !std::isfinite(o.rate)) return usage("replay", fmt::format("bad --rate {}: must be > 0", o.rate));
  if (o.wait_readers < 0) return usage("replay", fmt::format("bad --wait-readers {}: must be >= 0", o.wait_readers));
  if (!o.into.empty() && o.into != "planner")
    return usage("replay", "unknown --into '" + o.into + "' (available: planner)");
  if (!o.into.empty() && !o.topics.empty()) return usage("replay", "--topics and --into exclude each other");
  if (!(o.step_timeout_s > 0)) return usage("replay", fmt::format("bad --step-timeout {}: must be > 0 s", o.step_timeout_s));
  auto bag = Bag::open(o.file);
  if (!bag) return usage("replay", bag.error().message);
  return o.into.empty() ? replay_timed(o, *setup, **bag, shutdown) : replay_into_planner(o, *setup, **bag, shutdown);
}

Commands::Commands(CLI::App& app) {
  record_cmd_ = app.add_subcommand("record", "record every bftsmpc topic of a DDS domain into an SQLite file");
  record_cmd_->add_option("--domain", record_.domain, "DDS domain id 0..101")->required();
  record_cmd_->add_option("--out", record_.out, "the recording, FILE.db (must not exist)")->required();
  record_cmd_->add_option("--transport", record_.transport, "fastdds | cyclonedds (default: $BFTSMPC_TRANSPORT, then fastdds)");
  record_cmd_->add_option("--duration", record_.duration_s, "stop after S seconds (default: at SIGINT/SIGTERM)");
  record_cmd_->add_option("--topics", record_.topics, "only these topics (comma-separated)")->delimiter(',');
  replay_cmd_ = app.add_subcommand("replay", "publish a recording again, or feed its planner inputs to a planner");
  replay_cmd_->add_option("file", replay_.file, "the recording (FILE.db)")->required();
  replay_cmd_->add_option("--domain", replay_.domain, "DDS domain id 0..101")->required();
  replay_cmd_->add_option("--transport", replay_.transport, "fastdds | cyclonedds (default: $BFTSMPC_TRANSPORT, then fastdds)");
  replay_cmd_->add_option("--rate", replay_.rate, "speed factor of the original timing (2 = twice as fast)")
      ->capture_default_str();
  replay_cmd_->add_option("--topics", replay_.topics, "only these topics (comma-separated)")->delimiter(',');
  replay_cmd_->add_option("--wait-readers", replay_.wait_readers,
                          "before the first sample, wait until every topic has N matched readers (30 s at most)");
  replay_cmd_->add_option("--into", replay_.into,
                          "planner: feed the recorded run's planner inputs to the planner running on --domain, in "
                          "lockstep, and compare its commands with the recorded ones");
  replay_cmd_->add_option("--step-timeout", replay_.step_timeout_s, "--into planner: seconds to wait for each command")
      ->capture_default_str();
}

std::optional<int> Commands::dispatch(service::ShutdownWatcher& shutdown) const {
  if (*record_cmd_) return run_record(record_, shutdown);
  if (*replay_cmd_) return run_replay(replay_, shutdown);
  return std::nullopt;
}

}  // namespace bftsmpc::record
