// Experiment program (not a test): does a Fast DDS reader process that was killed and started
// again receive a latched (transient-local) sample? docs/services.md, "Shared memory after a
// kill"; shm_restart_probe.sh runs the trials.
//   shm_restart_probe writer DOMAIN       run_spec of run 7 (latched), a scenario_step every 2 ms
//   shm_restart_probe reader DOMAIN MODE  prints "GOT run_spec after N ms"; MODE `block`: once the
//                                         run spec is in, the next scenario_step callback never
//                                         returns (the receive thread stays busy), `idle`: no wait
// $PROBE_UDP set: UDPv4 only. SIGTERM ends either cleanly.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

using namespace bftsmpc;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_term(int) { g_stop = 1; }

int run_writer(transport::Participant& part) {
  auto spec = part.create_publisher(topics::run_spec);
  auto step = part.create_publisher(topics::scenario_step);
  if (!spec || !step) return 1;
  msg::RunSpec s;
  s.run_id = 7;
  s.scenario = "probe";
  if (!spec.value()->write(s)) return 1;
  msg::ScenarioStep st;
  st.run_id = 7;
  for (st.step = 0; !g_stop; ++st.step) {
    (void)step.value()->write(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return 0;
}

int run_reader(transport::Participant& part, bool block) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto ms = [&] {
    return static_cast<long long>(
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count());
  };
  std::atomic<bool> have_spec{false};
  auto spec = part.create_subscriber(topics::run_spec, [&](const msg::RunSpec& r, const transport::SampleInfo&) {
    have_spec = true;
    std::printf("GOT run_spec %u after %lld ms\n", r.run_id, ms());
    std::fflush(stdout);
  });
  std::mutex m;
  std::condition_variable never;
  bool first = true, blocked = false;
  auto steps = part.create_subscriber(topics::scenario_step, [&](const msg::ScenarioStep&, const transport::SampleInfo&) {
    if (first) std::printf("FIRST scenario_step after %lld ms\n", ms());
    first = false;
    if (!block || !have_spec || blocked) return;
    blocked = true;
    std::printf("BLOCKING in a scenario_step callback after %lld ms\n", ms());
    std::fflush(stdout);
    std::unique_lock<std::mutex> lk(m);
    never.wait(lk, [] { return false; });
  });
  if (!spec || !steps) return 1;
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: shm_restart_probe writer|reader DOMAIN [block|idle]\n");
    return 2;
  }
  std::signal(SIGTERM, on_term);
  const std::string role = argv[1];
  transport::ParticipantOptions o;
  o.name = "shm-probe-" + role;
  if (std::getenv("PROBE_UDP")) o.fastdds_transport = transport::FastddsTransport::udp_only;
  auto part = transport::make_participant(transport::Backend::fastdds, std::stoi(argv[2]), o);
  if (!part) {
    std::fprintf(stderr, "%s\n", part.error().message.c_str());
    return 1;
  }
  if (role == "writer") return run_writer(*part.value());
  return run_reader(*part.value(), argc > 3 && std::string(argv[3]) == "block");
}
