// bench_transport: round-trip (ping-pong) latency of typical samples through the transport API,
// for each backend and across backends. A benchmark program, not a test.
//
//   bench_transport [--samples N] [--warmup N] [--domain D] [--in-process] [--json FILE]
//                   [--pairs fastdds:fastdds,cyclonedds:cyclonedds,fastdds:cyclonedds,cyclonedds:fastdds]
//
// The ping side (this process) publishes a sample on bench/ping_<payload>; the pong side echoes
// it on bench/pong_<payload> from its subscriber callback; the ping side's callback wakes the
// measuring thread. Round trip = write() until the echo's callback has run. By default the pong
// side is a child process (this binary with --pong, spawned per pair); --in-process runs it on
// a thread of this process instead. QoS: `reliable` (RELIABLE, VOLATILE, KEEP_LAST 32), default
// transports (Fast DDS <-> Fast DDS uses shared memory between processes; every route involving
// Cyclone uses UDP on the host's interface).

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bftsmpc/common/stats.hpp"
#include "bftsmpc/transport/transport.hpp"

extern char** environ;

namespace {

using namespace bftsmpc;
using namespace bftsmpc::transport;
using Clock = std::chrono::steady_clock;

constexpr int64_t kStopStep = -1;
constexpr int64_t kHandshakeStep = -2;

msg::EgoState ego_sample() {
  msg::EgoState s;
  s.time_s = 1.2;
  s.x_m = 120.5;
  s.vx_mps = 27.0;
  s.y_m = 1.75;
  s.vy_mps = 0.1;
  s.ax_mps2 = 0.3;
  s.ay_mps2 = -0.05;
  s.length_m = 5.0;
  s.width_m = 2.0;
  return s;
}

msg::ControlCommand command_sample() {
  msg::ControlCommand c;
  c.ax_mps2 = 0.4;
  c.ay_mps2 = 0.02;
  for (int k = 0; k <= 8; ++k)  // N = 8: states k = 0..8
    c.planned.push_back({0.2 * k, 100.0 + 5.4 * k, 27.0, 1.75, 0.0, 0.4, 0.02});
  c.solver_status = "optimal";
  c.reason = "";
  c.iterations = 12;
  c.solve_time_s = 0.0013;
  c.cost = 617.0;
  return c;
}

/// Echo side: returns after the stop sample or the timeout.
template <typename T>
int run_pong(Backend backend, int domain, const std::string& payload, std::chrono::seconds timeout) {
  auto part = make_participant(backend, domain, {"bench_pong", FastddsTransport::builtin});
  if (!part.ok()) {
    std::cerr << "pong: " << part.error().message << "\n";
    return 2;
  }
  const Qos qos = qos_of(QosProfile::reliable);
  auto pub = (*part)->create_publisher<T>("bench/pong_" + payload, qos);
  if (!pub.ok()) {
    std::cerr << "pong: " << pub.error().message << "\n";
    return 2;
  }
  Publisher<T>* out = pub.value().get();
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  auto sub = (*part)->create_subscriber<T>("bench/ping_" + payload, qos, [&](const T& s, const SampleInfo&) {
    (void)out->write(s);
    if (s.step == kStopStep) {
      std::lock_guard<std::mutex> lk(m);
      stop = true;
      cv.notify_all();
    }
  });
  if (!sub.ok()) {
    std::cerr << "pong: " << sub.error().message << "\n";
    return 2;
  }
  std::unique_lock<std::mutex> lk(m);
  return cv.wait_for(lk, timeout, [&] { return stop; }) ? 0 : 3;
}

struct Result_ {
  std::string ping, pong, payload;
  bftsmpc::Summary rtt_us;
  size_t lost = 0;
  double match_ms = 0;
  std::string error;
};

pid_t spawn_pong(Backend backend, int domain, const std::string& payload) {
  std::vector<std::string> args{"/proc/self/exe", "--pong", std::string(to_string(backend)), "--domain",
                                std::to_string(domain), "--payload", payload};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

template <typename T>
Result_ run_ping(Backend ping, Backend pong, int domain, const std::string& payload, const T& sample, int samples,
                 int warmup, bool in_process) {
  Result_ r{std::string(to_string(ping)), std::string(to_string(pong)), payload, {}, 0, 0, {}};
  pid_t child = -1;
  std::thread pong_thread;
  if (in_process) {
    pong_thread = std::thread([=] { run_pong<T>(pong, domain, payload, std::chrono::seconds(300)); });
  } else {
    child = spawn_pong(pong, domain, payload);
    if (child < 0) {
      r.error = "posix_spawn failed";
      return r;
    }
  }
  auto finish = [&] {
    if (pong_thread.joinable()) pong_thread.join();
    if (child > 0) {
      int status = 0;
      waitpid(child, &status, 0);
    }
  };
  {
    auto part = make_participant(ping, domain, {"bench_ping", FastddsTransport::builtin});
    if (!part.ok()) {
      r.error = part.error().message;
      if (child > 0) kill(child, SIGTERM);
      finish();
      return r;
    }
    const Qos qos = qos_of(QosProfile::reliable);
    std::mutex m;
    std::condition_variable cv;
    // Late duplicates of the handshake (retransmitted once the pong side matched) must not
    // hide an echo: keep the highest measured step and the handshake/stop flags separately.
    int64_t last = -1;
    bool handshake_echo = false, stop_echo = false;
    auto sub = (*part)->create_subscriber<T>("bench/pong_" + payload, qos, [&](const T& s, const SampleInfo&) {
      {
        std::lock_guard<std::mutex> lk(m);
        if (s.step == kHandshakeStep)
          handshake_echo = true;
        else if (s.step == kStopStep)
          stop_echo = true;
        else
          last = std::max(last, s.step);
      }
      cv.notify_all();
    });
    auto pub = (*part)->create_publisher<T>("bench/ping_" + payload, qos);
    if (!sub.ok() || !pub.ok()) {
      r.error = !sub.ok() ? sub.error().message : pub.error().message;
      if (child > 0) kill(child, SIGTERM);
      finish();
      return r;
    }
    const auto t_match = Clock::now();
    if (!(*pub)->wait_for_matched(1, std::chrono::seconds(30)) || !(*sub)->wait_for_matched(1, std::chrono::seconds(30))) {
      r.error = "no match within 30 s";
      if (child > 0) kill(child, SIGTERM);
      finish();
      return r;
    }
    // Matching is seen from this side only; the pong side's writer may not have matched our reader
    // yet. Handshake until one echo came back, so start-up is never counted as a loss.
    T s = sample;
    s.step = kHandshakeStep;
    bool echoed = false;
    // Never hold `m` while writing: with in-process delivery the echo's callback can run inside
    // write() on this thread and takes `m`.
    for (int attempt = 0; attempt < 300 && !echoed; ++attempt) {
      (void)(*pub)->write(s);
      std::unique_lock<std::mutex> lk(m);
      echoed = cv.wait_for(lk, std::chrono::milliseconds(100), [&] { return handshake_echo; });
    }
    if (!echoed) {
      r.error = "no echo within 30 s";
      if (child > 0) kill(child, SIGTERM);
      finish();
      return r;
    }
    r.match_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_match).count();
    std::vector<double> rtt;
    rtt.reserve(static_cast<size_t>(samples));
    for (int i = 0; i < warmup + samples; ++i) {
      s.step = i;
      const auto t0 = Clock::now();
      s.source_timestamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t0.time_since_epoch()).count();
      if (!(*pub)->write(s).ok()) {
        ++r.lost;
        continue;
      }
      std::unique_lock<std::mutex> lk(m);
      const bool got = cv.wait_for(lk, std::chrono::seconds(1), [&] { return last >= i; });
      const auto t1 = Clock::now();
      if (!got) {
        ++r.lost;
        continue;
      }
      if (i >= warmup) rtt.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    r.rtt_us = bftsmpc::summarize(rtt);
    s.step = kStopStep;
    (void)(*pub)->write(s);
    std::unique_lock<std::mutex> lk(m);
    cv.wait_for(lk, std::chrono::seconds(2), [&] { return stop_echo; });
  }
  finish();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_transport: DDS round-trip latency per backend pair (ping-pong)"};
  int samples = 2000, warmup = 200, domain = 38;
  bool in_process = false;
  std::string pairs = "fastdds:fastdds,cyclonedds:cyclonedds,fastdds:cyclonedds,cyclonedds:fastdds";
  std::string json_path, pong_backend, payload_only;
  app.add_option("--samples", samples, "measured round trips per pair and payload")->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup, "round trips discarded first")->check(CLI::NonNegativeNumber);
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 101));
  app.add_option("--pairs", pairs, "comma-separated ping:pong backend pairs");
  app.add_flag("--in-process", in_process, "run the pong side on a thread instead of a child process");
  app.add_option("--json", json_path, "also write the results as JSON to this file");
  app.add_option("--pong", pong_backend, "internal: run as the echo side with this backend");
  app.add_option("--payload", payload_only, "ego or command (pong: required; ping: only this payload)");
  CLI11_PARSE(app, argc, argv);

  if (!pong_backend.empty()) {
    auto b = parse_backend(pong_backend);
    if (!b.ok()) {
      std::cerr << b.error().message << "\n";
      return 2;
    }
    if (payload_only == "ego") return run_pong<msg::EgoState>(*b, domain, "ego", std::chrono::seconds(300));
    if (payload_only == "command") return run_pong<msg::ControlCommand>(*b, domain, "command", std::chrono::seconds(300));
    std::cerr << "--payload must be ego or command\n";
    return 2;
  }

  std::vector<std::pair<Backend, Backend>> routes;
  std::stringstream ss(pairs);
  for (std::string item; std::getline(ss, item, ',');) {
    const auto colon = item.find(':');
    auto a = parse_backend(item.substr(0, colon));
    auto b = parse_backend(colon == std::string::npos ? "" : item.substr(colon + 1));
    if (!a.ok() || !b.ok()) {
      std::cerr << "--pairs '" << item << "': " << (!a.ok() ? a.error().message : b.error().message) << "\n";
      return 2;
    }
    routes.emplace_back(*a, *b);
  }

  std::vector<Result_> results;
  for (auto [ping, pong] : routes) {
    if (payload_only.empty() || payload_only == "ego")
      results.push_back(run_ping(ping, pong, domain, "ego", ego_sample(), samples, warmup, in_process));
    if (payload_only.empty() || payload_only == "command")
      results.push_back(run_ping(ping, pong, domain, "command", command_sample(), samples, warmup, in_process));
  }

  std::printf("round trip, %s, %d samples after %d warm-up, QoS reliable\n",
              in_process ? "pong on a thread (one process)" : "pong in a child process (two processes)", samples,
              warmup);
  std::printf("%-11s %-11s %-8s %10s %10s %10s %10s %5s %10s\n", "ping", "pong", "payload", "median_us",
              "p99_us", "max_us", "mean_us", "lost", "ready_ms");
  int rc = 0;
  for (const auto& r : results) {
    if (!r.error.empty()) {
      std::printf("%-11s %-11s %-8s ERROR %s\n", r.ping.c_str(), r.pong.c_str(), r.payload.c_str(), r.error.c_str());
      rc = 1;
      continue;
    }
    std::printf("%-11s %-11s %-8s %10.1f %10.1f %10.1f %10.1f %5zu %10.1f\n", r.ping.c_str(), r.pong.c_str(),
                r.payload.c_str(), r.rtt_us.median, r.rtt_us.p99, r.rtt_us.max, r.rtt_us.mean, r.lost,
                r.match_ms);
  }
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << "{\"mode\": \"" << (in_process ? "in_process" : "two_processes") << "\", \"samples\": " << samples
      << ", \"warmup\": " << warmup << ", \"results\": [";
    for (size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      f << (i ? ", " : "") << "{\"ping\": \"" << r.ping << "\", \"pong\": \"" << r.pong << "\", \"payload\": \""
        << r.payload << "\", \"ok\": " << (r.error.empty() ? "true" : "false") << ", \"rtt_us\": {\"median\": "
        << r.rtt_us.median << ", \"p99\": " << r.rtt_us.p99 << ", \"max\": " << r.rtt_us.max
        << ", \"mean\": " << r.rtt_us.mean << "}, \"count\": " << r.rtt_us.count << ", \"lost\": " << r.lost << "}";
    }
    f << "]}\n";
  }
  return rc;
}
