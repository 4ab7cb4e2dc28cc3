#include "dds_pipeline.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/planner/planner.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/reader_match.hpp"
#include "bftsmpc/service/shard.hpp"

namespace bftsmpc::scenario_service {

using namespace std::chrono;

namespace {
const char* const kStages[] = {"perception_fusion", "belief", "planner"};
double ms_between(int64_t a_ns, int64_t b_ns) { return static_cast<double>(b_ns - a_ns) * 1e-6; }
}  // namespace

Result<std::unique_ptr<DdsPipeline>> DdsPipeline::create(transport::Participant& part, const scenario::RunSpec& spec,
                                                         const Options& options, service::ShutdownWatcher& shutdown,
                                                         service::HealthReporter& health) {
  std::unique_ptr<DdsPipeline> p(new DdsPipeline());
  p->spec_ = &spec;
  if (spec.evs.empty()) p->ev_ids_ = {scenario::kDefaultEvId};
  for (const auto& ev : spec.evs) p->ev_ids_.push_back(ev.id);
  p->options_ = options;
  p->shutdown_ = &shutdown;
  p->health_ = &health;
  p->part_ = &part;
  p->created_ = steady_clock::now();
  auto fail = [](const std::string& what, const Error& e) { return make_error(what + ": " + e.message); };
  auto rp = part.create_publisher(topics::run_spec);
  if (!rp) return fail("run_spec publisher", rp.error());
  p->spec_pub_ = std::move(rp.value());
  auto sp = part.create_publisher(topics::scenario_step);
  if (!sp) return fail("scenario_step publisher", sp.error());
  p->step_pub_ = std::move(sp.value());
  auto ep = part.create_publisher(topics::ego_state);
  if (!ep) return fail("ego_state publisher", ep.error());
  p->ego_pub_ = std::move(ep.value());
  auto cp = part.create_publisher(topics::candidate_trajectories);
  if (!cp) return fail("candidate_trajectories publisher", cp.error());
  p->cand_pub_ = std::move(cp.value());
  auto vp = part.create_publisher(topics::evidence);
  if (!vp) return fail("evidence publisher", vp.error());
  p->ev_pub_ = std::move(vp.value());

  DdsPipeline* self = p.get();
  const uint32_t run_id = spec.run_id;
  // Samples of another run (another player on this domain) are counted and ignored.
  auto mine = [self, run_id](uint32_t id) {
    if (id == run_id) return true;
    ++self->foreign_;
    return false;
  };
  auto cs = part.create_subscriber(topics::control_command, [self, mine](const msg::ControlCommand& c, const transport::SampleInfo&) {
    const int64_t now = service::wall_now_ns();
    {
      std::lock_guard<std::mutex> lk(self->mutex_);
      if (!mine(c.run_id)) return;
    }
    if (auto d = service::decode_command(c); !d) {
      // A malformed command is reported and ignored; the step keeps waiting (and times out).
      self->health_->add_counter("malformed_samples");
      self->health_->report_error(d.error().message, c.step);
      return;
    }
    std::lock_guard<std::mutex> lk(self->mutex_);
    if (std::find(self->ev_ids_.begin(), self->ev_ids_.end(), c.ev_id) == self->ev_ids_.end()) {
      self->health_->add_counter("malformed_samples");
      self->health_->report_error("control_command step " + std::to_string(c.step) + ": unknown ev_id '" + c.ev_id +
                                      "' (the run's EVs: " + fmt::format("{}", fmt::join(self->ev_ids_, ", ")) + ")",
                                  c.step);
      return;
    }
    auto& r = self->rx_[c.step];
    r.commands[c.ev_id] = c;
    r.command_rx_ns[c.ev_id] = now;
    self->cv_.notify_all();
  });
  if (!cs) return fail("control_command subscriber", cs.error());
  p->cmd_sub_ = std::move(cs.value());
  auto os = part.create_subscriber(topics::opinion, [self, mine](const msg::Opinion& o, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    if (!mine(o.run_id)) return;
    auto& r = self->rx_[o.step];
    r.opinions[o.tp_id] = o;
    if (!r.commands.empty()) self->cv_.notify_all();  // decide() waits for these only after the command
  });
  if (!os) return fail("opinion subscriber", os.error());
  p->op_sub_ = std::move(os.value());
  auto rs = part.create_subscriber(topics::risk_assessment, [self, mine](const msg::RiskAssessment& r, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    if (!mine(r.run_id)) return;
    auto& x = self->rx_[r.step];
    x.risks[r.tp_id] = r;
    if (!x.commands.empty()) self->cv_.notify_all();
  });
  if (!rs) return fail("risk_assessment subscriber", rs.error());
  p->risk_sub_ = std::move(rs.value());
  auto hs = part.create_subscriber(topics::heartbeat, [self, run_id](const msg::Heartbeat& h, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    self->heartbeats_[{h.service_name, h.pid}] = h;
    const auto now = steady_clock::now();
    self->heartbeat_rx_[{h.service_name, h.pid}] = now;
    self->heartbeat_first_rx_.try_emplace({h.service_name, h.pid}, now);
    if (h.run_id != 0 && h.run_id != run_id && h.state != "stopped" && !self->other_runs_.count(h.run_id))
      self->other_runs_[h.run_id] = "";
    self->cv_.notify_all();
  });
  if (!hs) return fail("heartbeat subscriber", hs.error());
  p->hb_sub_ = std::move(hs.value());
  auto ss = part.create_subscriber(topics::run_spec, [self, run_id](const msg::RunSpec& m, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    if (m.run_id != run_id) self->other_runs_[m.run_id] = m.scenario + ", " + m.method;
  });
  if (!ss) return fail("run_spec subscriber", ss.error());
  p->spec_sub_ = std::move(ss.value());
  return p;
}

DdsPipeline::~DdsPipeline() {
  // Subscribers first: their callbacks use the members below.
  cmd_sub_.reset();
  op_sub_.reset();
  risk_sub_.reset();
  hb_sub_.reset();
  spec_sub_.reset();
}

Status DdsPipeline::publish_spec() {
  msg::RunSpec m = service::encode_run_spec(*spec_);
  m.source_timestamp_ns = service::wall_now_ns();
  if (auto st = spec_pub_->write(m); !st) return make_error("run_spec write: " + st.error().message);
  return Ok{};
}

std::string DdsPipeline::services_state() const {
  std::lock_guard<std::mutex> lk(mutex_);
  std::string s;
  auto describe = [](const msg::Heartbeat& h) {
    std::string d = h.state + " at step " + std::to_string(h.step);
    if (!h.last_error.empty()) d += " (last error: " + h.last_error + ")";
    return d;
  };
  for (const char* name : kStages) {
    // Every process of the stage (one per shard) that serves this run, else the idle ones.
    std::vector<const msg::Heartbeat*> mine;
    for (uint32_t run : {spec_->run_id, 0u}) {
      for (const auto& [key, h] : heartbeats_)
        if (key.first == name && h.run_id == run) mine.push_back(&h);
      if (!mine.empty()) break;
    }
    if (mine.empty()) {
      s += (s.empty() ? "" : "; ") + std::string(name) + ": no heartbeat for this run";
      continue;
    }
    service::ShardSet shards(name);
    for (const msg::Heartbeat* h : mine) {
      shards.add(service::shard_of_heartbeat(*h), h->pid);
      s += (s.empty() ? "" : "; ") + service::shard_name(name, service::shard_of_heartbeat(*h)) + ": " + describe(*h);
    }
    if (shards.conflicts().empty())
      for (const auto& m : shards.missing()) s += "; " + m + ": no heartbeat for this run";
  }
  return s;
}

std::string DdsPipeline::missing_tp_inputs_locked(int64_t k, int64_t t_pub, const std::vector<int>& tps) const {
  // The shard count of a stage: what its processes serving this run announce (1 if unsharded).
  auto shard_count = [&](const char* name) {
    int n = 1;
    for (const auto& [key, h] : heartbeats_)
      if (key.first == name && h.run_id == spec_->run_id) n = std::max(n, service::shard_of_heartbeat(h).count);
    return n;
  };
  auto it = rx_.find(k);
  std::string s;
  auto check = [&](const char* topic, const char* stage, const auto* samples) {
    const int n = shard_count(stage);
    for (int tp : tps) {
      bool fresh = false;
      if (samples)
        if (auto m = samples->find(tp); m != samples->end()) fresh = m->second.source_timestamp_ns >= t_pub;
      if (!fresh)
        s += (s.empty() ? "" : "; ") + std::string("no ") + topic + " for TP " + std::to_string(tp) + " (" +
             service::shard_name(stage, {service::shard_of_tp(tp, n), n}) + ")";
    }
  };
  check("opinion", "perception_fusion", it == rx_.end() ? nullptr : &it->second.opinions);
  check("risk_assessment", "belief", it == rx_.end() ? nullptr : &it->second.risks);
  return s;
}

service::ShardSet DdsPipeline::live_shards_locked(const char* name, bool recent_only) const {
  service::ShardSet shards(name);
  const auto now = steady_clock::now();
  std::vector<const msg::Heartbeat*> serving;
  for (const auto& [key, h] : heartbeats_) {
    if (key.first != name || h.run_id != spec_->run_id || !(h.state == "ready" || h.state == "running")) continue;
    if (recent_only && now - heartbeat_rx_.at(key) > kLiveHeartbeat) continue;
    serving.push_back(&h);
  }
  // With recent_only: a process whose last heartbeat came before another process of the same
  // shard was first heard is presumed dead and replaced (a killed service restarted within
  // kLiveHeartbeat), not a duplicate; two live processes both keep heartbeating, so each is heard
  // after the other appeared.
  auto superseded = [&](const msg::Heartbeat& h) {
    if (!recent_only) return false;
    const auto last = heartbeat_rx_.at({h.service_name, h.pid});
    for (const msg::Heartbeat* o : serving)
      if (o->pid != h.pid && service::shard_of_heartbeat(*o) == service::shard_of_heartbeat(h) &&
          heartbeat_first_rx_.at({o->service_name, o->pid}) > last)
        return true;
    return false;
  };
  for (const msg::Heartbeat* h : serving)
    if (!superseded(*h)) shards.add(service::shard_of_heartbeat(*h), h->pid);
  return shards;
}

std::string DdsPipeline::shard_conflicts_locked() const {
  std::string s;
  for (const char* name : kStages)
    for (const auto& c : live_shards_locked(name, true).conflicts()) s += (s.empty() ? "" : "; ") + c;
  return s;
}

std::string DdsPipeline::other_runs() const {
  std::lock_guard<std::mutex> lk(mutex_);
  std::string s;
  for (const auto& [id, what] : other_runs_)
    s += (s.empty() ? "" : ", ") + std::string("run ") + std::to_string(id) + (what.empty() ? "" : " (" + what + ")");
  return s;
}

int64_t DdsPipeline::foreign_samples() const {
  std::lock_guard<std::mutex> lk(mutex_);
  return foreign_;
}

std::optional<DdsPipeline::NotReady> DdsPipeline::wait_ready(milliseconds timeout, steady_clock::time_point waiting_since) {
  const auto deadline = steady_clock::now() + timeout;
  const uint32_t run_id = spec_->run_id;
  // With several EVs each planner announces its EV as shard K/N (K: the EV's place): named by EV.
  auto planner_of = [&](const std::string& shard) {
    for (std::size_t i = 0; i < ev_ids_.size() && ev_ids_.size() > 1; ++i)
      if (shard == service::shard_name("planner", {static_cast<int>(i) + 1, static_cast<int>(ev_ids_.size())}))
        return "planner --ev " + ev_ids_[i];
    return shard;
  };
  bool refused = false;  // set by missing(): a stage failed to configure the run, or a shard is served twice
  auto missing = [&]() -> std::string {
    std::string m;
    refused = false;
    {
      std::lock_guard<std::mutex> lk(mutex_);
      for (const char* name : kStages) {
        // Every shard of the stage (an unsharded stage is shard 1/1), each served exactly once.
        const service::ShardSet shards = live_shards_locked(name, false);
        std::string failed;
        for (const auto& c : live_shards_locked(name, true).conflicts()) {
          m += (m.empty() ? "" : ", ") + std::string("DUPLICATED: ") + c;
          refused = true;
        }
        std::vector<std::string> missing_shards;
        if (shards.conflicts().empty()) missing_shards = shards.missing();
        for (const auto& missing_shard : missing_shards) m += (m.empty() ? "" : ", ") + planner_of(missing_shard);
        // A stage that could not configure this run reports "failed" with run_id 0 and names the run.
        // Only where no other process serves that shard.
        for (const auto& [key, h] : heartbeats_) {
          if (key.first != name || h.state != "failed" || h.last_error.rfind("run " + std::to_string(run_id) + ":", 0) != 0)
            continue;
          const std::string who = service::shard_name(name, service::shard_of_heartbeat(h));
          // With several EVs a planner that failed has not announced an EV yet: named while any EV's
          // planner is missing (a planner started with an EV the run does not have).
          const bool missing_ev = std::string(name) == "planner" && ev_ids_.size() > 1 && !missing_shards.empty();
          if (shards.empty() || missing_ev ||
              std::find(missing_shards.begin(), missing_shards.end(), who) != missing_shards.end())
            failed += (failed.empty() ? "" : ", ") + who + " FAILED: " + h.last_error;
        }
        if (shards.empty() && std::string(name) == "planner" && ev_ids_.size() > 1)
          for (std::size_t i = 0; i < ev_ids_.size(); ++i) m += (m.empty() ? "" : ", ") + std::string("planner --ev ") + ev_ids_[i];
        if (!failed.empty()) {
          m += (m.empty() ? "" : ", ") + failed;
          refused = true;
        } else if (shards.empty() && !(std::string(name) == "planner" && ev_ids_.size() > 1))
          m += (m.empty() ? "" : ", ") + std::string(name);
      }
    }
    if (step_pub_->matched_count() < 2) m += (m.empty() ? "" : ", ") + std::string("scenario_step readers < 2");
    if (ego_pub_->matched_count() < 1) m += (m.empty() ? "" : ", ") + std::string("ego_state reader");
    if (ev_pub_->matched_count() < 1) m += (m.empty() ? "" : ", ") + std::string("evidence reader");
    if (cand_pub_->matched_count() < 1) m += (m.empty() ? "" : ", ") + std::string("candidate_trajectories reader");
    if (cmd_sub_->matched_count() < 1) m += (m.empty() ? "" : ", ") + std::string("control_command writer");
    return m;
  };
  std::string m;
  std::optional<steady_clock::time_point> stages_ready_at;
  for (;;) {
    m = missing();
    if (m.empty()) {
      // Every stage is ready: the run starts once every reader on the domain is matched (a
      // recorder or monitor that came first gets the run from its first sample), or after
      // kReaderMatchWait with a warning; and not before this participant has listened long
      // enough to have heard every observer's announcement (every kObserverAnnouncePeriod): a
      // reader it does not know of is not waited for.
      const auto now = steady_clock::now();
      const auto unmatched = unmatched_readers_now();
      if (unmatched.empty() && now >= created_ + 3 * transport::kObserverAnnouncePeriod) return std::nullopt;
      if (!stages_ready_at) stages_ready_at = now;
      if (!unmatched.empty() && (now - *stages_ready_at >= service::kReaderMatchWait || now >= deadline)) {
        std::string list;
        for (const auto& u : unmatched) list += (list.empty() ? "" : "; ") + u;
        spdlog::warn("run {}: starting although not every reader on the DDS domain is matched after {} ms ({}); "
                     "such a reader (a recorder or monitor) may miss the first samples of the run",
                     run_id, std::chrono::duration_cast<milliseconds>(now - *stages_ready_at).count(), list);
        return std::nullopt;
      }
    }
    if (refused) break;
    if (shutdown_->requested())
      return NotReady{NotReady::Kind::interrupted, "interrupted while waiting for the services"};
    if (!m.empty() && steady_clock::now() >= deadline) break;
    std::unique_lock<std::mutex> lk(mutex_);
    cv_.wait_for(lk, milliseconds(20));
  }
  const auto waited = std::chrono::duration_cast<milliseconds>(steady_clock::now() - waiting_since);
  std::string msg = "services not ready for run " + std::to_string(run_id) + " after " +
                    std::to_string(waited.count()) + " ms; missing: " + m;
  if (auto others = other_runs(); !others.empty())
    msg += "; other runs on this DDS domain: " + others + " (a stage serves one run at a time: use another --domain)";
  return NotReady{refused ? NotReady::Kind::refused : NotReady::Kind::silent, msg};
}

std::vector<std::string> DdsPipeline::unmatched_readers_now() const {
  std::vector<service::WriterMatches> stages;
  {
    std::lock_guard<std::mutex> lk(mutex_);
    const auto now = steady_clock::now();
    for (const auto& [key, h] : heartbeats_) {
      if (h.run_id != spec_->run_id || !(h.state == "ready" || h.state == "running")) continue;
      if (now - heartbeat_rx_.at(key) > kLiveHeartbeat) continue;
      const std::string who = service::shard_name(key.first, service::shard_of_heartbeat(h)) + " (pid " +
                              std::to_string(key.second) + ")";
      if (auto w = service::writer_matches_of(h, who)) stages.push_back(std::move(*w));
    }
  }
  return service::unmatched_readers_on_domain(*part_, "scenario", std::move(stages));
}

void DdsPipeline::clear() {
  std::lock_guard<std::mutex> lk(mutex_);
  rx_.clear();
}

scenario::Decision DdsPipeline::emergency(const scenario::Observation& obs, double silent_s) {
  ++emergency_;
  health_->add_counter("emergency_commands");
  if (emergency_ == 1)
    spdlog::warn("step {}: no control_command for {:.2f} s (emergency_after_s={}): emergency braking until one arrives",
                 obs.step, silent_s, options_.emergency_after_s);
  const planner::EgoState ego{obs.ego.x_m, obs.ego.vx_mps, obs.ego.y_m, obs.ego.vy_mps};
  const Eigen::Vector2d u = planner::emergency_brake_input(spec_->planner, ego);
  scenario::Decision d;
  d.command = {u(0), u(1)};
  d.status = planner::PlanStatus::fallback_brake;
  char why[160];
  std::snprintf(why, sizeof why, "no control_command for %.2f s (emergency_after_s=%g): emergency braking", silent_s,
                options_.emergency_after_s);
  d.reason = why;
  last_command_ = d.command;
  return d;
}

Result<scenario::Decision> DdsPipeline::decide(const scenario::Observation& obs) {
  BFTSMPC_CHECK(ev_ids_.size() == 1, "decide() of a run with " << ev_ids_.size() << " EVs (decide_all)");
  auto d = decide_evs(obs, {&obs});
  if (!d) return make_error(d.error().message);
  return std::move(d->front());
}

Result<std::vector<scenario::Decision>> DdsPipeline::decide_all(const std::vector<scenario::Observation>& views,
                                                                const scenario::Observation& run) {
  BFTSMPC_CHECK(views.size() == ev_ids_.size(), views.size() << " views for " << ev_ids_.size() << " EVs");
  BFTSMPC_CHECK(!options_.realtime, "several EVs run in lockstep only");
  std::vector<const scenario::Observation*> v;
  for (const auto& o : views) v.push_back(&o);
  return decide_evs(run, v);
}

Result<std::vector<scenario::Decision>> DdsPipeline::decide_evs(const scenario::Observation& obs,
                                                                const std::vector<const scenario::Observation*>& views) {
  const scenario::RunSpec& spec = *spec_;
  const int64_t k = obs.step;
  const auto period = duration<double>(spec.step_s);
  if (k == 0) t0_ = last_command_at_ = steady_clock::now();
  steady_clock::time_point deadline;
  if (options_.realtime) {
    const auto start = t0_ + duration_cast<steady_clock::duration>(period * static_cast<double>(k));
    {
      // Pace the steps on the wall clock (5 Hz for T = 0.2 s); a signal interrupts the wait.
      std::unique_lock<std::mutex> lk(mutex_);
      cv_.wait_until(lk, start, [&] { return shutdown_->requested(); });
    }
    deadline = start + duration_cast<steady_clock::duration>(period);
  } else {
    deadline = steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(options_.step_timeout_s));
  }
  {
    std::lock_guard<std::mutex> lk(mutex_);
    rx_.erase(rx_.begin(), rx_.lower_bound(k));
    // A second process serving a shard (or a whole stage) this run: every output of it twice.
    if (auto dup = shard_conflicts_locked(); !dup.empty())
      return make_error("DUPLICATED: " + dup);
  }

  // Publish order = the order the stages need the data: the fusion's evidence and the tick first
  // (the fusion starts on them), then what only the planner needs (it waits for the risk anyway).
  const int64_t t_pub = service::wall_now_ns();
  for (const auto& e : obs.evidence) {
    msg::Evidence m = service::encode_evidence(e, spec.run_id, k);
    m.source_timestamp_ns = service::wall_now_ns();
    if (auto st = ev_pub_->write(m); !st) return make_error("evidence write: " + st.error().message);
  }
  msg::ScenarioStep tick;
  tick.source_timestamp_ns = service::wall_now_ns();
  tick.step = k;
  tick.time_s = obs.time_s;
  tick.dt_s = spec.step_s;
  tick.total_steps = spec.total_steps;
  tick.run_id = spec.run_id;
  tick.scenario = spec.scenario;
  tick.method = std::string(belief::to_string(spec.method));
  for (const auto& tp : obs.tps) tick.tp_ids.push_back(static_cast<int32_t>(tp.tp));
  for (std::size_t s = 0; s < spec.sources.size(); ++s) tick.source_ids.push_back(static_cast<int32_t>(s));
  tick.final_step = k + 1 == spec.total_steps;
  if (auto st = step_pub_->write(tick); !st) return make_error("scenario_step write: " + st.error().message);
  for (const auto& tp : obs.tps) {
    msg::CandidateTrajectories c = service::encode_candidates(tp, spec, k);
    c.source_timestamp_ns = service::wall_now_ns();
    if (auto st = cand_pub_->write(c); !st) return make_error("candidate_trajectories write: " + st.error().message);
  }
  // u_{-1}: what the world applied (in real time a reused command when the planner was late).
  std::vector<int64_t> ego_ts;  // per EV: the ego_state its command must answer
  for (std::size_t i = 0; i < views.size(); ++i) {
    msg::EgoState ego = service::encode_ego(views[i]->ego, views[i]->last_applied, spec, k, obs.time_s, i);
    ego.source_timestamp_ns = service::wall_now_ns();
    if (auto st = ego_pub_->write(ego); !st) return make_error("ego_state write: " + st.error().message);
    ego_ts.push_back(ego.source_timestamp_ns);
  }

  health_->set_state("running", k);  // also for the steps that end without a command (real time)
  const std::size_t n_tps = obs.tps.size();
  auto command_of = [&](std::size_t i) {
    auto it = rx_.find(k);
    if (it == rx_.end()) return false;
    auto c = it->second.commands.find(ev_ids_[i]);
    return c != it->second.commands.end() && c->second.input_source_timestamp_ns == ego_ts[i];
  };
  auto have_command = [&] {
    for (std::size_t i = 0; i < views.size(); ++i)
      if (!command_of(i)) return false;
    return true;
  };
  // Opinions and risks made before this step was published are stale (e.g. the newest samples of an
  // earlier run, delivered by transient-local durability to this process's late-joining readers).
  auto fresh = [t_pub](const auto& samples) {
    std::size_t n = 0;
    for (const auto& [id, m] : samples) n += m.source_timestamp_ns >= t_pub ? 1 : 0;
    return n;
  };
  auto have_all = [&] {
    if (!have_command()) return false;
    const auto& r = rx_.at(k);
    return fresh(r.opinions) >= n_tps && fresh(r.risks) >= n_tps;
  };
  std::unique_lock<std::mutex> lk(mutex_);
  cv_.wait_until(lk, deadline, [&] { return have_command() || shutdown_->requested(); });
  if (have_command() && !have_all()) {
    // The opinions and risks of step k are causally before its command and normally already here;
    // they only feed the recording, so wait a short grace for them, never the full timeout.
    const auto grace = std::min(deadline, steady_clock::now() + milliseconds(options_.realtime ? 0 : 500));
    cv_.wait_until(lk, grace, [&] { return have_all() || shutdown_->requested(); });
  }
  if (shutdown_->requested()) return make_error("interrupted by a signal");
  if (!have_command()) {
    if (!options_.realtime) {
      std::vector<int> tp_ids;
      for (const auto& tp : obs.tps) tp_ids.push_back(static_cast<int>(tp.tp));
      std::string inputs = missing_tp_inputs_locked(k, t_pub, tp_ids);
      std::string evs;  // with several EVs: whose command is missing
      for (std::size_t i = 0; i < views.size() && ev_ids_.size() > 1; ++i)
        if (!command_of(i)) evs += (evs.empty() ? " of EV " : ", ") + ev_ids_[i];
      lk.unlock();
      return make_error("no control_command" + evs + " for step " + std::to_string(k) + " within step_timeout_s=" +
                        std::to_string(options_.step_timeout_s) + (inputs.empty() ? "" : " (" + inputs + ")") + " (" +
                        services_state() + ")");
    }
    const double silent_s = duration<double>(steady_clock::now() - last_command_at_).count();
    if (silent_s >= options_.emergency_after_s) return std::vector<scenario::Decision>{emergency(obs, silent_s)};
    // Real time: the planner is late; the last command is applied again.
    ++reused_;
    health_->add_counter("reused_commands");
    scenario::Decision d = last_decision_ ? *last_decision_ : scenario::Decision{};
    d.command = last_command_;
    d.reason = "late planner: previous command reused";
    d.solve_ms = 0.0;
    d.tps.clear();
    return std::vector<scenario::Decision>{d};
  }
  const Received r = rx_.at(k);
  lk.unlock();

  std::vector<scenario::Decision> out;
  int64_t last_rx_ns = 0;
  double solve_ms = 0.0;
  for (const std::string& id : ev_ids_) {
    auto d = service::decode_command(r.commands.at(id));
    if (!d) return make_error(d.error().message);
    out.push_back(std::move(d.value()));
    last_rx_ns = std::max(last_rx_ns, r.command_rx_ns.at(id));
    solve_ms = std::max(solve_ms, r.commands.at(id).solve_time_s * 1e3);
  }
  // The recording's opinions and risks per TP: the TPs of the run's observation, which are a
  // single EV's (several EVs record plans and commands only, multi_ev.hpp).
  for (std::size_t i = 0; i < n_tps && out.size() == 1; ++i) {
    scenario::Decision* d = &out.front();
    const int tp = static_cast<int>(obs.tps[i].tp);
    scenario::TpDecision td;
    if (auto it = r.opinions.find(tp); it != r.opinions.end() && it->second.source_timestamp_ns >= t_pub) {
      auto op = service::decode_opinion(it->second, &spec);
      if (op) {
        td.masses = op->singleton_masses();
        td.uncertainty = op->uncertainty();
      }
    }
    if (auto it = r.risks.find(tp); it != r.risks.end() && it->second.source_timestamp_ns >= t_pub) {
      auto rk = service::decode_risk(it->second, &spec);
      if (rk) td.risk = rk.value();
    }
    d->tps.push_back(std::move(td));
  }

  // Timings: latency to the last command of the step, the longest solve; the hops of EV 0's.
  const msg::ControlCommand& last = r.commands.at(ev_ids_.front());
  StepTiming t;
  t.latency_ms = ms_between(t_pub, last_rx_ns);
  t.solve_ms = solve_ms;
  t.command_hop_ms = ms_between(last.source_timestamp_ns, r.command_rx_ns.at(ev_ids_.front()));
  if (fresh(r.opinions) >= n_tps && fresh(r.risks) >= n_tps) {
    int64_t op_ts = 0, risk_ts = 0;
    for (const auto& [id, o] : r.opinions) op_ts = std::max(op_ts, o.source_timestamp_ns);
    for (const auto& [id, x] : r.risks) risk_ts = std::max(risk_ts, x.source_timestamp_ns);
    t.fusion_hop_ms = ms_between(t_pub, op_ts);
    t.belief_hop_ms = ms_between(op_ts, risk_ts);
    t.planner_in_ms = ms_between(risk_ts, last.source_timestamp_ns) - last.solve_time_s * 1e3;
    t.complete = true;
  }
  timings_.push_back(t);
  spdlog::debug("step {}: latency {:.2f} ms (fusion hop {:.2f}, belief hop {:.2f}, planner in {:.2f}, solve {:.2f}, "
                "command hop {:.2f}{})",
                k, t.latency_ms, t.fusion_hop_ms, t.belief_hop_ms, t.planner_in_ms, t.solve_ms, t.command_hop_ms,
                t.complete ? "" : "; hops unknown: opinion or risk not fresh");

  last_command_ = out.front().command;
  last_decision_ = out.front();
  last_command_at_ = steady_clock::now();
  if (options_.progress) {
    const int n = spec.total_steps;
    if (isatty(STDOUT_FILENO)) {
      std::printf("\r  step %4lld/%d  t = %5.1f s  latency %6.2f ms  solve %6.2f ms", static_cast<long long>(k + 1), n,
                  obs.time_s + spec.step_s, t.latency_ms, t.solve_ms);
      if (k + 1 == n) std::printf("\n");
      std::fflush(stdout);
    } else if ((k + 1) % std::max(1, n / 10) == 0 || k + 1 == n) {
      std::printf("  step %lld/%d  (t = %.1f s)\n", static_cast<long long>(k + 1), n, obs.time_s + spec.step_s);
      std::fflush(stdout);
    }
  }
  return out;
}

}  // namespace bftsmpc::scenario_service
