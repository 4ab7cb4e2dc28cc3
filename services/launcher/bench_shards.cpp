// bench_shards: throughput of sharded perception_fusion and belief (a benchmark, not a test;
// docs/BENCHMARKS.md "Sharded fusion and belief").
//
//   build/bin/bench_shards --scenario FILE [--shards 1,2,4] [--rounds R] [--repeats K]
//                          [--transport fastdds|cyclonedds] [--domain N] [--bin DIR]
//
// For each shard count N and each repeat: starts N bftsmpc-fusion and N bftsmpc-belief processes
// (--shard K/N), publishes the scene's run spec, waits until every shard is ready, then replays the
// scene's evidence R times over, one step in flight (the evidence, opinion and risk topics keep the
// newest sample per key, as in the pipeline): step k's evidence and tick, then wait for the T
// opinions and the T risk assessments of step k. No planner: what is measured is the two stages.
// Reported per N: fused opinions and risk assessments per second (T × steps / replay wall time;
// median and min/max over the repeats), the step time (tick published -> last risk of the step
// received) p50 / p99 over every step of every repeat, and the CPU seconds of each process during
// the replay (utime + stime from /proc/PID/stat; this process: getrusage).
//
// The evidence comes from the scene itself: its world is run once in this process with the EV
// holding its speed (no planner), and each step's observation is kept.

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/paths.hpp"
#include "bftsmpc/service/reader_match.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/service/shard.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

using namespace bftsmpc;
using namespace std::chrono;
namespace fs = std::filesystem;

namespace {

/// Keeps every observation; the EV holds its speed (zero command), no planner.
class CapturePipeline final : public scenario::DecisionPipeline {
 public:
  Result<scenario::Decision> decide(const scenario::Observation& obs) override {
    observations.push_back(obs);
    scenario::Decision d;
    d.status = planner::PlanStatus::optimal;
    d.tps.resize(obs.tps.size());
    return d;
  }
  std::vector<scenario::Observation> observations;
};

double cpu_s_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(in, line);
  const auto close = line.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::istringstream rest(line.substr(close + 2));
  std::string f;
  double ticks = 0.0;
  for (int i = 3; i <= 15 && rest >> f; ++i)
    if (i == 14 || i == 15) ticks += std::stod(f);  // utime, stime
  return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

double self_cpu_s() {
  rusage ru{};
  ::getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

pid_t spawn(const std::vector<std::string>& argv, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
    }
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    _exit(127);
  }
  return pid;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

/// What the replay receives: per step, the TPs with an opinion and with a risk assessment.
struct Inbox {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<int64_t, std::set<int>> opinions, risks;
  std::map<uint32_t, msg::Heartbeat> heartbeats;  // by pid
};

struct Trial {
  double replay_s = 0.0;
  int64_t opinions = 0, risks = 0;
  std::vector<double> step_ms;
  std::map<std::string, double> cpu_s;  // process name -> CPU seconds during the replay
};

struct Args {
  std::string scenario;
  std::vector<int> shards = {1, 2, 4};
  int rounds = 4;
  int repeats = 3;
  std::string transport = "fastdds";
  int domain = 28;
  std::string bin;
};

Result<Trial> run_trial(const Args& a, const scenario::RunSpec& spec, const std::vector<scenario::Observation>& obs,
                        int n, uint32_t run_id, const std::string& dir) {
  auto part_r = transport::make_participant(a.transport, a.domain, {"bench_shards"});
  if (!part_r) return make_error(part_r.error().message);
  auto& part = *part_r.value();
  Inbox in;
  auto op_sub = part.create_subscriber(topics::opinion, [&](const msg::Opinion& o, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(in.mutex);
    if (o.run_id == run_id) in.opinions[o.step].insert(o.tp_id);
    in.cv.notify_all();
  });
  auto risk_sub = part.create_subscriber(topics::risk_assessment, [&](const msg::RiskAssessment& r, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(in.mutex);
    if (r.run_id == run_id) in.risks[r.step].insert(r.tp_id);
    in.cv.notify_all();
  });
  auto hb_sub = part.create_subscriber(topics::heartbeat, [&](const msg::Heartbeat& h, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(in.mutex);
    in.heartbeats[h.pid] = h;
    in.cv.notify_all();
  });
  auto spec_pub = part.create_publisher(topics::run_spec);
  auto step_pub = part.create_publisher(topics::scenario_step);
  auto ev_pub = part.create_publisher(topics::evidence);
  if (!op_sub || !risk_sub || !hb_sub || !spec_pub || !step_pub || !ev_pub) return make_error("DDS endpoints");

  std::vector<std::pair<std::string, pid_t>> procs;
  for (const char* stage : {"fusion", "belief"})
    for (int k = 1; k <= n; ++k) {
      const std::string name = std::string(stage) + "-" + std::to_string(k) + "of" + std::to_string(n);
      procs.push_back({name, spawn({a.bin + "/bftsmpc-" + stage, "--config", dir + "/" + stage + ".yaml", "--shard",
                                    std::to_string(k) + "/" + std::to_string(n), "--run-id", std::to_string(run_id)},
                                   dir + "/" + name + ".log")});
    }
  auto stop_all = [&] {
    for (auto& [name, pid] : procs) ::kill(pid, SIGTERM);
    for (auto& [name, pid] : procs) {
      int st = 0;
      ::waitpid(pid, &st, 0);
    }
  };
  msg::RunSpec m = service::encode_run_spec(spec);
  m.source_timestamp_ns = service::wall_now_ns();
  if (auto st = spec_pub.value()->write(m); !st) {
    stop_all();
    return make_error(st.error().message);
  }
  {
    std::unique_lock<std::mutex> lk(in.mutex);
    const bool ready = in.cv.wait_for(lk, seconds(60), [&] {
      for (auto& [name, pid] : procs) {
        auto it = in.heartbeats.find(static_cast<uint32_t>(pid));
        if (it == in.heartbeats.end() || it->second.run_id != run_id ||
            !(it->second.state == "ready" || it->second.state == "running"))
          return false;
      }
      return true;
    });
    if (!ready) {
      lk.unlock();
      stop_all();
      return make_error("the shards were not ready within 60 s (logs in " + dir + ")");
    }
    // The player's start condition (reader_match.hpp): "ready" comes before a stage's run
    // endpoints are matched, and a step played earlier can lose its opinions.
    std::vector<std::string> left;
    in.cv.wait_for(lk, seconds(20), [&] {
      std::vector<service::WriterMatches> stages;
      for (const auto& [pid, h] : in.heartbeats)
        if (h.run_id == run_id)
          if (auto w = service::writer_matches_of(h, h.service_name + " (pid " + std::to_string(pid) + ")"))
            stages.push_back(std::move(*w));
      return (left = service::unmatched_readers_on_domain(part, "bench_shards", std::move(stages))).empty();
    });
    if (!left.empty()) {
      lk.unlock();
      stop_all();
      return make_error("readers still unmatched after 20 s: " + left.front() + " (logs in " + dir + ")");
    }
  }
  const std::size_t n_tps = spec.tps.size();
  Trial t;
  std::map<std::string, double> cpu0;
  for (auto& [name, pid] : procs) cpu0[name] = cpu_s_of(pid);
  const double self0 = self_cpu_s();
  const auto t0 = steady_clock::now();
  int64_t step = 0;
  for (int r = 0; r < a.rounds; ++r)
    for (const auto& o : obs) {
      const auto ts = steady_clock::now();
      for (const auto& e : o.evidence) {
        msg::Evidence ev = service::encode_evidence(e, run_id, step);
        ev.source_timestamp_ns = service::wall_now_ns();
        (void)ev_pub.value()->write(ev);
      }
      msg::ScenarioStep tick;
      tick.source_timestamp_ns = service::wall_now_ns();
      tick.step = step;
      tick.run_id = run_id;
      tick.total_steps = a.rounds * static_cast<int64_t>(obs.size());
      for (const auto& tp : o.tps) tick.tp_ids.push_back(static_cast<int32_t>(tp.tp));
      (void)step_pub.value()->write(tick);
      std::unique_lock<std::mutex> lk(in.mutex);
      const bool done = in.cv.wait_for(lk, seconds(20), [&] {
        return in.opinions[step].size() >= n_tps && in.risks[step].size() >= n_tps;
      });
      if (!done) {
        const std::string what = "step " + std::to_string(step) + ": " + std::to_string(in.opinions[step].size()) +
                                 " opinions, " + std::to_string(in.risks[step].size()) + " risks of " +
                                 std::to_string(n_tps) + " within 20 s (logs in " + dir + ")";
        lk.unlock();
        stop_all();
        return make_error(what);
      }
      t.opinions += static_cast<int64_t>(in.opinions[step].size());
      t.risks += static_cast<int64_t>(in.risks[step].size());
      in.opinions.erase(step);
      in.risks.erase(step);
      t.step_ms.push_back(duration<double, std::milli>(steady_clock::now() - ts).count());
      ++step;
    }
  t.replay_s = duration<double>(steady_clock::now() - t0).count();
  for (auto& [name, pid] : procs) t.cpu_s[name] = cpu_s_of(pid) - cpu0[name];
  t.cpu_s["bench (player side)"] = self_cpu_s() - self0;
  stop_all();
  return t;
}

std::string load_text() {
  double l[3] = {0, 0, 0};
  if (::getloadavg(l, 3) < 0) return "?";
  char b[64];
  std::snprintf(b, sizeof b, "%.2f, %.2f, %.2f", l[0], l[1], l[2]);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"bench_shards: fused opinions and risk assessments per second with N fusion and N belief shards"};
  app.add_option("--scenario", a.scenario, "scenario file (e.g. from scripts/gen_dense_highway.py)")->required();
  app.add_option("--shards", a.shards, "shard counts to measure")->delimiter(',')->capture_default_str();
  app.add_option("--rounds", a.rounds, "replays of the scene per trial")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--repeats", a.repeats, "trials per shard count")->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--transport", a.transport, "fastdds | cyclonedds")->capture_default_str();
  app.add_option("--domain", a.domain, "DDS domain id")->check(CLI::Range(0, 101))->capture_default_str();
  app.add_option("--bin", a.bin, "directory of bftsmpc-fusion and bftsmpc-belief (default: beside this program)");
  CLI11_PARSE(app, argc, argv);
  if (a.bin.empty()) a.bin = service::executable_dir();
  for (int n : a.shards)
    if (n < 1 || n > service::kMaxShards) {
      std::cerr << "bench_shards: --shards " << n << ": expected 1.." << service::kMaxShards << "\n";
      return 2;
    }
  auto sc = scenario::load_scenario(a.scenario);
  if (!sc) {
    std::cerr << "bench_shards: " << sc.error().message << "\n";
    return 2;
  }
  CapturePipeline capture;
  scenario::RunOptions opt{belief::RiskMethod::inverse_plausibility, sc->seed, sc->planner.size_law};
  if (auto r = scenario::run_scenario(sc.value(), opt, capture, nullptr); !r) {
    std::cerr << "bench_shards: " << r.error().message << "\n";
    return 1;
  }
  const std::string dir = (fs::temp_directory_path() / ("bench_shards-" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  const std::string block = "service:\n  domain_id: " + std::to_string(a.domain) + "\n  transport: " + a.transport +
                            "\n  log_level: warn\n  heartbeat_period_s: 0.5\n";
  std::ofstream(dir + "/fusion.yaml") << block << "fusion:\n  max_pending_steps: 16\n";
  std::ofstream(dir + "/belief.yaml") << block << "belief:\n  method: from_run\n";
  std::size_t evidence_per_step = capture.observations.empty() ? 0 : capture.observations.front().evidence.size();
  std::printf("scene %s: %zu TPs, %zu evidence samples per step, %zu steps x %d rounds; %s, domain %d; load before: %s\n",
              sc->name.c_str(), sc->tps.size(), evidence_per_step, capture.observations.size(), a.rounds,
              a.transport.c_str(), a.domain, load_text().c_str());
  std::printf("| shards (fusion + belief) | opinions/s median | min | max | risks/s median | step p50 ms | step p99 ms | "
              "CPU s per fusion shard | CPU s per belief shard | CPU s bench side | load (1 min) |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  uint32_t run_id = 1000;
  for (int n : a.shards) {
    std::vector<double> ops, risks, steps, cpu_f, cpu_b, cpu_self;
    for (int rep = 0; rep < a.repeats; ++rep) {
      auto spec = scenario::make_run_spec(sc.value(), opt.method, opt.size_law, opt.seed, scenario::RunMode::lockstep,
                                          ++run_id);
      auto t = run_trial(a, spec, capture.observations, n, run_id, dir);
      if (!t) {
        std::cerr << "bench_shards: " << n << " shards: " << t.error().message << "\n";
        return 1;
      }
      ops.push_back(static_cast<double>(t->opinions) / t->replay_s);
      risks.push_back(static_cast<double>(t->risks) / t->replay_s);
      steps.insert(steps.end(), t->step_ms.begin(), t->step_ms.end());
      for (const auto& [name, c] : t->cpu_s) {
        if (name.rfind("fusion", 0) == 0) cpu_f.push_back(c);
        else if (name.rfind("belief", 0) == 0) cpu_b.push_back(c);
        else cpu_self.push_back(c);
      }
    }
    std::printf("| %d + %d | %.0f | %.0f | %.0f | %.0f | %.2f | %.2f | %.2f | %.2f | %.2f | %s |\n", n, n,
                percentile(ops, 0.5), percentile(ops, 0.0), percentile(ops, 1.0), percentile(risks, 0.5),
                percentile(steps, 0.5), percentile(steps, 0.99), percentile(cpu_f, 0.5), percentile(cpu_b, 0.5),
                percentile(cpu_self, 0.5), load_text().c_str());
    std::fflush(stdout);
  }
  fs::remove_all(dir);
  return 0;
}
