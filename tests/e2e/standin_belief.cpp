// A stand-in for bftsmpc-belief written only against the wire contract: the generated message
// types (bftsmpc/msg/messages.hpp, from idl/bftsmpc_wire.idl) and the topics of docs/topics.md,
// over the transport. No libs/scenario, libs/belief, libs/service, no scenario file: everything
// it knows of a run comes from bftsmpc/run_spec. It implements two of the methods by their
// definitions in docs/maths.md §5.5, from the opinion's singleton beliefs:
//   all:         beta_i = run_spec.beta_all, scale 1, active, for every candidate;
//   most_likely: the candidate with the largest m({theta_i}) (ties: the lowest index) gets
//                beta_most_likely, the others are inactive (beta 0).
// Any other method is refused on the heartbeat (state "failed", last_error names the method).
//
//   standin_belief DOMAIN BACKEND
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

using namespace bftsmpc;

namespace {

std::atomic<bool> g_stop{false};

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Run {
  uint32_t run_id = 0;
  std::string method;
  double beta_all = 0, beta_most_likely = 0;
  std::map<int32_t, std::size_t> candidates;  // tp_id -> M
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: standin_belief DOMAIN BACKEND\n");
    return 2;
  }
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGINT, [](int) { g_stop = true; });
  auto backend = transport::parse_backend(argv[2]);
  if (!backend) return 2;
  auto part = transport::make_participant(*backend, std::stoi(argv[1]), {.name = "standin_belief"});
  if (!part) {
    std::fprintf(stderr, "%s\n", part.error().message.c_str());
    return 5;
  }
  auto risk_pub = (*part)->create_publisher(topics::risk_assessment);
  auto hb_pub = (*part)->create_publisher(topics::heartbeat);
  if (!risk_pub || !hb_pub) return 5;

  std::mutex m;
  std::condition_variable cv;
  std::optional<Run> run;
  std::string state = "idle", last_error;
  bool publish = true;

  auto heartbeat = [&] {  // under m
    msg::Heartbeat h;
    h.source_timestamp_ns = now_ns();
    h.step = -1;
    h.run_id = run ? run->run_id : 0;
    h.service_name = "belief";
    h.state = state;
    h.transport = argv[2];
    h.pid = static_cast<uint32_t>(::getpid());
    h.last_error = last_error;
    h.last_error_step = -1;
    (void)(*hb_pub)->write(h);
  };

  auto spec_sub = (*part)->create_subscriber(topics::run_spec, [&](const msg::RunSpec& s, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(m);
    if (run) return;  // one run at a time
    if (s.method != "all" && s.method != "most_likely") {
      state = "failed";
      last_error = "run " + std::to_string(s.run_id) + ": method '" + s.method + "' not implemented by the stand-in";
      publish = true;
      cv.notify_all();
      return;
    }
    Run r;
    r.run_id = s.run_id;
    r.method = s.method;
    r.beta_all = s.beta_all;
    r.beta_most_likely = s.beta_most_likely;
    for (std::size_t t = 0; t < s.tps.size(); ++t) r.candidates[static_cast<int32_t>(t)] = s.tps[t].candidate_labels.size();
    run = r;
    state = "ready";
    publish = true;
    cv.notify_all();
  });
  auto control_sub = (*part)->create_subscriber(topics::run_control, [&](const msg::RunControl& c, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(m);
    if (!run || c.run_id != run->run_id) return;
    if (c.command == "stop" || c.command == "shutdown") {
      run.reset();
      state = "idle";
      publish = true;
      cv.notify_all();
    }
  });
  auto op_sub = (*part)->create_subscriber(topics::opinion, [&](const msg::Opinion& o, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(m);
    if (!run || o.run_id != run->run_id) return;  // another run's sample
    auto it = run->candidates.find(o.tp_id);
    if (it == run->candidates.end() || o.belief.size() != it->second) return;
    msg::RiskAssessment r;
    r.step = o.step;
    r.run_id = o.run_id;
    r.tp_id = o.tp_id;
    r.method = run->method;
    std::size_t best = 0;
    for (std::size_t i = 1; i < o.belief.size(); ++i)
      if (o.belief[i] > o.belief[best]) best = i;
    for (std::size_t i = 0; i < o.belief.size(); ++i) {
      msg::CandidateRisk c;
      c.candidate_index = static_cast<int32_t>(i);
      c.ellipse_scale = 1.0;
      if (run->method == "all") {
        c.beta = run->beta_all;
        c.active = true;
      } else {
        c.beta = i == best ? run->beta_most_likely : 0.0;
        c.active = i == best;
      }
      r.candidates.push_back(c);
    }
    r.source_timestamp_ns = now_ns();
    (void)(*risk_pub)->write(r);
    if (state != "running") {
      state = "running";
      publish = true;
      cv.notify_all();
    }
  });
  if (!spec_sub || !control_sub || !op_sub) return 5;

  std::unique_lock<std::mutex> lk(m);
  while (!g_stop) {
    if (publish) {
      heartbeat();
      publish = false;
    }
    cv.wait_for(lk, std::chrono::milliseconds(200), [&] { return publish || g_stop.load(); });
    if (!publish) publish = true;  // periodic heartbeat
  }
  state = "stopped";
  heartbeat();
  lk.unlock();
  op_sub->reset();
  spec_sub->reset();
  control_sub->reset();
  return 0;
}
