#include "dds_pipeline.hpp"

#include <unistd.h>

#include <cstdio>
#include <spdlog/spdlog.h>

#include "bftsmpc/service/codec.hpp"

namespace bftsmpc::scenario_service {

using namespace std::chrono;

namespace {
const char* const kStages[] = {"perception_fusion", "belief", "planner"};
double ms_between(int64_t a_ns, int64_t b_ns) { return static_cast<double>(b_ns - a_ns) * 1e-6; }
}  // namespace

Result<std::unique_ptr<DdsPipeline>> DdsPipeline::create(transport::Participant& part, const scenario::Scenario& sc,
                                                         uint32_t run_id, const Options& options,
                                                         service::ShutdownWatcher& shutdown,
                                                         service::HealthReporter& health) {
  std::unique_ptr<DdsPipeline> p(new DdsPipeline());
  p->scenario_ = &sc;
  p->options_ = options;
  p->run_id_ = run_id;
  p->shutdown_ = &shutdown;
  p->health_ = &health;
  auto fail = [](const std::string& what, const Error& e) { return make_error(what + ": " + e.message); };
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
  auto cs = part.create_subscriber(topics::control_command, [self](const msg::ControlCommand& c, const transport::SampleInfo&) {
    const int64_t now = service::wall_now_ns();
    if (auto d = service::decode_command(c); !d) {
      // A malformed command is reported and ignored; the step keeps waiting (and times out).
      self->health_->add_counter("malformed_samples");
      self->health_->report_error(d.error().message, c.step);
      return;
    }
    std::lock_guard<std::mutex> lk(self->mutex_);
    auto& r = self->rx_[c.step];
    r.command = c;
    r.command_rx_ns = now;
    self->cv_.notify_all();
  });
  if (!cs) return fail("control_command subscriber", cs.error());
  p->cmd_sub_ = std::move(cs.value());
  auto os = part.create_subscriber(topics::opinion, [self](const msg::Opinion& o, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    self->rx_[o.step].opinions[o.tp_id] = o;
    self->cv_.notify_all();
  });
  if (!os) return fail("opinion subscriber", os.error());
  p->op_sub_ = std::move(os.value());
  auto rs = part.create_subscriber(topics::risk_assessment, [self](const msg::RiskAssessment& r, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    self->rx_[r.step].risks[r.tp_id] = r;
    self->cv_.notify_all();
  });
  if (!rs) return fail("risk_assessment subscriber", rs.error());
  p->risk_sub_ = std::move(rs.value());
  auto hs = part.create_subscriber(topics::heartbeat, [self](const msg::Heartbeat& h, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(self->mutex_);
    self->heartbeats_[h.service_name] = h;
    self->cv_.notify_all();
  });
  if (!hs) return fail("heartbeat subscriber", hs.error());
  p->hb_sub_ = std::move(hs.value());
  return p;
}

DdsPipeline::~DdsPipeline() {
  // Subscribers first: their callbacks use the members below.
  cmd_sub_.reset();
  op_sub_.reset();
  risk_sub_.reset();
  hb_sub_.reset();
}

std::string DdsPipeline::services_state() const {
  std::lock_guard<std::mutex> lk(mutex_);
  std::string s;
  for (const char* name : kStages) {
    s += (s.empty() ? "" : "; ") + std::string(name) + ": ";
    auto it = heartbeats_.find(name);
    if (it == heartbeats_.end()) {
      s += "no heartbeat";
      continue;
    }
    s += it->second.state + " at step " + std::to_string(it->second.step);
    if (!it->second.last_error.empty()) s += " (last error: " + it->second.last_error + ")";
  }
  return s;
}

Status DdsPipeline::wait_ready(uint32_t run_id, milliseconds timeout) {
  const auto deadline = steady_clock::now() + timeout;
  auto missing = [&]() -> std::string {
    std::string m;
    {
      std::lock_guard<std::mutex> lk(mutex_);
      for (const char* name : kStages) {
        auto it = heartbeats_.find(name);
        bool ok = false;
        if (it != heartbeats_.end() && (it->second.state == "ready" || it->second.state == "running"))
          for (const auto& c : it->second.counters)
            if (c.name == "run_id" && c.value == static_cast<int64_t>(run_id)) ok = true;
        if (!ok) {
          m += (m.empty() ? "" : ", ") + std::string(name);
          if (it != heartbeats_.end() && it->second.state == "failed") m += " FAILED: " + it->second.last_error;
        }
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
  for (;;) {
    m = missing();
    if (m.empty()) return Ok{};
    if (shutdown_->requested()) return make_error("interrupted while waiting for the services");
    if (steady_clock::now() >= deadline) break;
    std::unique_lock<std::mutex> lk(mutex_);
    cv_.wait_for(lk, milliseconds(20));
  }
  return make_error("services not ready after " + std::to_string(timeout.count()) + " ms; missing: " + m);
}

void DdsPipeline::clear() {
  std::lock_guard<std::mutex> lk(mutex_);
  rx_.clear();
}

Result<scenario::Decision> DdsPipeline::decide(const scenario::Observation& obs) {
  const scenario::Scenario& sc = *scenario_;
  const int64_t k = obs.step;
  const auto period = duration<double>(sc.simulation.step_s);
  if (k == 0) t0_ = steady_clock::now();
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
  }

  // Publish order = the order the stages need the data: the fusion's evidence and the tick first
  // (the fusion starts on them), then what only the planner needs (it waits for the risk anyway).
  const int64_t t_pub = service::wall_now_ns();
  for (const auto& e : obs.evidence) {
    auto m = service::encode_evidence(e, sc, k);
    if (!m) return make_error(m.error().message);
    m->source_timestamp_ns = service::wall_now_ns();
    if (auto st = ev_pub_->write(m.value()); !st) return make_error("evidence write: " + st.error().message);
  }
  msg::ScenarioStep tick;
  tick.source_timestamp_ns = service::wall_now_ns();
  tick.step = k;
  tick.time_s = obs.time_s;
  tick.dt_s = sc.simulation.step_s;
  tick.total_steps = sc.simulation.steps;
  tick.run_id = run_id_;
  tick.scenario = sc.name;
  tick.method = options_.method;
  for (const auto& tp : obs.tps) tick.tp_ids.push_back(static_cast<int32_t>(tp.tp));
  for (std::size_t s = 0; s < sc.evidence.size(); ++s) tick.source_ids.push_back(static_cast<int32_t>(s));
  tick.final_step = k + 1 == sc.simulation.steps;
  if (auto st = step_pub_->write(tick); !st) return make_error("scenario_step write: " + st.error().message);
  for (const auto& tp : obs.tps) {
    msg::CandidateTrajectories c = service::encode_candidates(tp, sc, k);
    c.source_timestamp_ns = service::wall_now_ns();
    if (auto st = cand_pub_->write(c); !st) return make_error("candidate_trajectories write: " + st.error().message);
  }
  msg::EgoState ego = service::encode_ego(obs.ego, last_command_, k, obs.time_s, sc);
  ego.source_timestamp_ns = service::wall_now_ns();
  if (auto st = ego_pub_->write(ego); !st) return make_error("ego_state write: " + st.error().message);

  const std::size_t n_tps = obs.tps.size();
  auto have_command = [&] {
    auto it = rx_.find(k);
    return it != rx_.end() && it->second.command && it->second.command->input_source_timestamp_ns == ego.source_timestamp_ns;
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
      lk.unlock();
      return make_error("no control_command for step " + std::to_string(k) + " within step_timeout_s=" +
                        std::to_string(options_.step_timeout_s) + " (" + services_state() + ")");
    }
    // Real time: the planner is late; the last command is applied again.
    ++reused_;
    health_->add_counter("reused_commands");
    scenario::Decision d = last_decision_ ? *last_decision_ : scenario::Decision{};
    d.command = last_command_;
    d.reason = "late planner: previous command reused";
    d.solve_ms = 0.0;
    d.tps.clear();
    return d;
  }
  const Received r = rx_.at(k);
  lk.unlock();

  auto d = service::decode_command(*r.command);
  if (!d) return make_error(d.error().message);
  for (std::size_t i = 0; i < n_tps; ++i) {
    const int tp = static_cast<int>(obs.tps[i].tp);
    scenario::TpDecision td;
    if (auto it = r.opinions.find(tp); it != r.opinions.end() && it->second.source_timestamp_ns >= t_pub) {
      auto op = service::decode_opinion(it->second);
      if (op) {
        td.masses = op->singleton_masses();
        td.uncertainty = op->uncertainty();
      }
    }
    if (auto it = r.risks.find(tp); it != r.risks.end() && it->second.source_timestamp_ns >= t_pub) {
      auto rk = service::decode_risk(it->second);
      if (rk) td.risk = rk.value();
    }
    d->tps.push_back(std::move(td));
  }

  StepTiming t;
  t.latency_ms = ms_between(t_pub, r.command_rx_ns);
  t.solve_ms = r.command->solve_time_s * 1e3;
  t.command_hop_ms = ms_between(r.command->source_timestamp_ns, r.command_rx_ns);
  if (fresh(r.opinions) >= n_tps && fresh(r.risks) >= n_tps) {
    int64_t op_ts = 0, risk_ts = 0;
    for (const auto& [id, o] : r.opinions) op_ts = std::max(op_ts, o.source_timestamp_ns);
    for (const auto& [id, x] : r.risks) risk_ts = std::max(risk_ts, x.source_timestamp_ns);
    t.fusion_hop_ms = ms_between(t_pub, op_ts);
    t.belief_hop_ms = ms_between(op_ts, risk_ts);
    t.planner_in_ms = ms_between(risk_ts, r.command->source_timestamp_ns) - t.solve_ms;
    t.complete = true;
  }
  timings_.push_back(t);

  last_command_ = d->command;
  last_decision_ = d.value();
  if (options_.progress) {
    const int n = sc.simulation.steps;
    if (isatty(STDOUT_FILENO)) {
      std::printf("\r  step %4lld/%d  t = %5.1f s  latency %6.2f ms  solve %6.2f ms", static_cast<long long>(k + 1), n,
                  obs.time_s + sc.simulation.step_s, t.latency_ms, t.solve_ms);
      if (k + 1 == n) std::printf("\n");
      std::fflush(stdout);
    } else if ((k + 1) % std::max(1, n / 10) == 0 || k + 1 == n) {
      std::printf("  step %lld/%d  (t = %.1f s)\n", static_cast<long long>(k + 1), n, obs.time_s + sc.simulation.step_s);
      std::fflush(stdout);
    }
  }
  health_->set_state("running", k);
  return d;
}

}  // namespace bftsmpc::scenario_service
