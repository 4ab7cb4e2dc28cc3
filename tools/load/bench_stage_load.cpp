// bench_stage_load: load benchmark of perception_fusion + belief (issue 14, item 5;
// docs/BENCHMARKS.md, "Load: fusion + belief"). Starts the REAL bftsmpc-fusion and bftsmpc-belief
// processes, each pinned to one core (sched_setaffinity), publishes a run spec of --tps TPs with
// --candidates candidates and --sources sources (one scripted, the others measurement sources,
// each on every TP), and then plays --hz steps a second for --seconds: per step one evidence sample
// per (source, TP) and the scenario step tick, as the scenario player does. It measures
//  - throughput: evidence samples written and risk assessments received per second;
//  - latency: from just before a step's first evidence sample is written to the reception of
//    each TP's risk assessment here (median, p99, max over every (step, TP)), and to the last of
//    the step's risk assessments (the step latency);
//  - CPU (utime + stime from /proc/PID/stat over the measured window, % of one core) and VmRSS
//    (/proc/PID/status: first, last, max) of each service.
// A benchmark, not a test: the numbers depend on the machine's load (print `uptime` with them).
//
//   build/bin/bench_stage_load --domain 19 --tps 200 --candidates 3 --sources 3 --hz 10 --seconds 60
//       [--fusion-cpu 0] [--belief-cpu 1] [--transport fastdds] [--seed 1] [--json out.json]

#include <sched.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bftsmpc/scenario/run_spec.hpp"
#include "bftsmpc/service/codec.hpp"
#include "bftsmpc/service/reader_match.hpp"
#include "bftsmpc/service/runtime.hpp"
#include "bftsmpc/transport/topics.hpp"
#include "bftsmpc/transport/transport.hpp"

using namespace bftsmpc;
using BenchClock = std::chrono::steady_clock;

namespace {

struct Options {
  int domain = 19;
  int tps = 200;
  int candidates = 3;
  int sources = 3;
  double hz = 10.0;
  double seconds = 60.0;
  int fusion_cpu = 0;
  int belief_cpu = 1;
  std::string transport = "fastdds";
  uint64_t seed = 1;
  std::string json;
  std::string scenario = std::string(BFTSMPC_SCENARIOS_DIR) + "/highway.yaml";
  std::string bin_dir = BFTSMPC_BIN_DIR;
};

/// The highway run's spec (planner problem, risk parameters) with `tps` synthetic TPs of
/// `candidates` candidates each and `sources` sources on every TP: source 0 scripted, the others
/// measurement sources. Error: the scenario cannot be loaded, or the spec does not validate.
Result<scenario::RunSpec> load_spec(const Options& o, uint32_t run_id) {
  auto sc = scenario::load_scenario(o.scenario);
  if (!sc) return make_error(sc.error().message);
  scenario::RunSpec s = scenario::make_run_spec(sc.value(), belief::RiskMethod::inverse_plausibility,
                                                sc->planner.size_law, sc->seed, scenario::RunMode::realtime, run_id);
  s.scenario = "load_" + std::to_string(o.tps) + "x" + std::to_string(o.candidates) + "x" + std::to_string(o.sources);
  s.total_steps = static_cast<int>(o.seconds * o.hz) + 1;
  s.tps.clear();
  for (int t = 0; t < o.tps; ++t) {
    scenario::RunTp tp;
    tp.name = "TP" + std::to_string(t);
    for (int c = 0; c < o.candidates; ++c) tp.candidates.push_back("c" + std::to_string(c));
    s.tps.push_back(tp);
  }
  s.sources.clear();
  for (int i = 0; i < o.sources; ++i) {
    scenario::SourceModel src;
    src.name = i == 0 ? "intention" : "sensor" + std::to_string(i);
    src.kind = i == 0 ? scenario::EvidenceKind::scripted : scenario::EvidenceKind::measurement;
    for (int t = 0; t < o.tps; ++t) src.tps.push_back(static_cast<std::size_t>(t));
    src.discount_rate = 0.1;
    s.sources.push_back(src);
  }
  if (auto st = scenario::validate(s); !st) return make_error(st.error().message);
  return s;
}

/// Step k's evidence: a random mass function (scripted) or offsets (measurement), seeded.
std::vector<msg::Evidence> make_evidence(const scenario::RunSpec& s, int64_t k, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<msg::Evidence> out;
  for (std::size_t i = 0; i < s.sources.size(); ++i) {
    for (std::size_t t : s.sources[i].tps) {
      scenario::EvidenceSample e;
      e.source = i;
      e.tp = t;
      e.kind = s.sources[i].kind;
      const std::size_t m = s.tps[t].candidates.size();
      if (e.kind == scenario::EvidenceKind::scripted) {
        e.uncertainty = 0.1 + 0.3 * u(rng);
        std::vector<double> w(m);
        double sum = 0.0;
        for (auto& x : w) sum += (x = u(rng) + 1e-3);
        for (double x : w) e.masses.push_back((1.0 - e.uncertainty) * x / sum);
      } else {
        for (std::size_t c = 0; c < m; ++c) e.candidate_offsets_m.push_back(3.5 * static_cast<double>(c) + noise(rng));
      }
      out.push_back(service::encode_evidence(e, s.run_id, k));
    }
  }
  return out;
}

/// fork + exec `argv` pinned to `cpu`, output to `log`; dies with this process.
pid_t spawn(const std::vector<std::string>& argv, int cpu, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (::sched_setaffinity(0, sizeof set, &set) != 0) std::perror("sched_setaffinity");
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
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

struct ProcSample {
  double cpu_s = 0.0;
  int64_t rss_kb = 0;
};

ProcSample sample_proc(pid_t pid) {
  ProcSample p;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close != std::string::npos) {
    std::istringstream rest(text.substr(close + 2));
    std::string field;
    long long utime = 0, stime = 0;
    for (int i = 0; i < 13 && rest >> field; ++i) {
      if (i == 11) utime = std::stoll(field);
      if (i == 12) stime = std::stoll(field);
    }
    p.cpu_s = static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      status >> p.rss_kb;
      break;
    }
    status.ignore(1 << 20, '\n');
  }
  return p;
}

double quantile(std::vector<double> xs, double q) {
  if (xs.empty()) return 0.0;
  std::sort(xs.begin(), xs.end());
  const std::size_t i = std::min(xs.size() - 1, static_cast<std::size_t>(q * static_cast<double>(xs.size() - 1) + 0.5));
  return xs[i];
}

/// Receptions of risk assessments: per step, the send time and the arrival of each TP's.
class Receptions {
 public:
  explicit Receptions(std::size_t steps) : send_ns_(steps, 0), last_ns_(steps, 0), count_(steps, 0) {}
  void sent(int64_t k, int64_t ns) {
    std::lock_guard<std::mutex> lk(m_);
    send_ns_[static_cast<std::size_t>(k)] = ns;
  }
  void received(const msg::RiskAssessment& r, int64_t ns) {
    std::lock_guard<std::mutex> lk(m_);
    if (r.step < 0 || static_cast<std::size_t>(r.step) >= count_.size()) return;
    const auto k = static_cast<std::size_t>(r.step);
    ++count_[k];
    ++total_;
    last_ns_[k] = std::max(last_ns_[k], ns);
    if (send_ns_[k] > 0) sample_latency_ms_.push_back(static_cast<double>(ns - send_ns_[k]) * 1e-6);
    cv_.notify_all();
  }
  /// Waits until `n` risk assessments arrived in all, or the deadline passes.
  bool wait_total(std::size_t n, BenchClock::time_point deadline) {
    std::unique_lock<std::mutex> lk(m_);
    return cv_.wait_until(lk, deadline, [&] { return total_ >= n; });
  }
  struct Result {
    std::vector<double> sample_ms, step_ms;
    std::size_t complete_steps = 0, total = 0;
    std::string incomplete;  // "step 12: 0 of 200, ..." (the first few)
  };
  Result result(std::size_t per_step) {
    std::lock_guard<std::mutex> lk(m_);
    Result r{sample_latency_ms_, {}, 0, total_, {}};
    std::size_t listed = 0;
    for (std::size_t k = 0; k < count_.size(); ++k)
      if (count_[k] >= per_step) {
        ++r.complete_steps;
        r.step_ms.push_back(static_cast<double>(last_ns_[k] - send_ns_[k]) * 1e-6);
      } else if (++listed <= 10) {
        r.incomplete += (r.incomplete.empty() ? "" : ", ") + std::string("step ") + std::to_string(k) + ": " +
                        std::to_string(count_[k]) + " of " + std::to_string(per_step);
      }
    return r;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<int64_t> send_ns_, last_ns_;
  std::vector<std::size_t> count_;
  std::size_t total_ = 0;
  std::vector<double> sample_latency_ms_;
};

int run(const Options& o) {
  const uint32_t run_id = 7000 + static_cast<uint32_t>(::getpid() % 1000);
  auto spec = load_spec(o, run_id);
  if (!spec) {
    std::fprintf(stderr, "bench_stage_load: %s\n", spec.error().message.c_str());
    return 2;
  }
  const std::string dir = "/tmp/bench_stage_load-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string block = "service:\n  domain_id: " + std::to_string(o.domain) + "\n  transport: " + o.transport +
                            "\n  log_level: warn\n  heartbeat_period_s: 1.0\n";
  std::ofstream(dir + "/fusion.yaml") << block << "fusion:\n  max_pending_steps: 16\n";
  std::ofstream(dir + "/belief.yaml") << block << "belief:\n  method: from_run\n";
  const pid_t fusion = spawn({o.bin_dir + "/bftsmpc-fusion", "--config", dir + "/fusion.yaml"}, o.fusion_cpu,
                             dir + "/fusion.log");
  const pid_t belief = spawn({o.bin_dir + "/bftsmpc-belief", "--config", dir + "/belief.yaml"}, o.belief_cpu,
                             dir + "/belief.log");
  auto part = transport::make_participant(o.transport, o.domain, {.name = "bench_stage_load"});
  if (!part) {
    std::fprintf(stderr, "bench_stage_load: %s\n", part.error().message.c_str());
    return 3;
  }
  const std::size_t steps = static_cast<std::size_t>(o.seconds * o.hz);
  Receptions rx(steps);
  std::mutex hb_m;
  std::map<std::string, msg::Heartbeat> hb;
  std::condition_variable hb_cv;
  auto hb_sub = (*part)->create_subscriber(topics::heartbeat, [&](const msg::Heartbeat& h, const transport::SampleInfo&) {
    std::lock_guard<std::mutex> lk(hb_m);
    hb[h.service_name] = h;
    hb_cv.notify_all();
  });
  auto risk_sub = (*part)->create_subscriber(
      topics::risk_assessment, [&](const msg::RiskAssessment& r, const transport::SampleInfo&) {
        if (r.run_id == run_id) rx.received(r, service::wall_now_ns());
      });
  auto spec_pub = (*part)->create_publisher(topics::run_spec);
  auto step_pub = (*part)->create_publisher(topics::scenario_step);
  auto ev_pub = (*part)->create_publisher(topics::evidence);
  if (!hb_sub || !risk_sub || !spec_pub || !step_pub || !ev_pub) {
    std::fprintf(stderr, "bench_stage_load: endpoint creation failed\n");
    return 3;
  }
  msg::RunSpec m = service::encode_run_spec(spec.value());
  m.source_timestamp_ns = service::wall_now_ns();
  if (!(*spec_pub)->write(m)) return 3;
  auto ready = [&](const char* name) {
    auto it = hb.find(name);
    return it != hb.end() && (it->second.state == "ready" || it->second.state == "running") && it->second.run_id == run_id;
  };
  {
    std::unique_lock<std::mutex> lk(hb_m);
    if (!hb_cv.wait_for(lk, std::chrono::seconds(60), [&] { return ready("perception_fusion") && ready("belief"); })) {
      std::fprintf(stderr, "bench_stage_load: services not ready in 60 s (logs in %s)\n", dir.c_str());
      return 4;
    }
  }
  // The scenario player's start condition (reader_match.hpp): every writer of the run, the
  // services' and this one's, has matched every reader on the domain. A stage reports "ready" as
  // soon as it has the run spec, before it has created (let alone matched) the endpoints of the
  // run; a step played before the fusion's opinion writer has matched the belief's reader loses
  // that step's opinions once the next step's replace them (keyed_latest keeps one per TP).
  const auto unmatched = [&] {  // call with hb_m held
    std::vector<service::WriterMatches> stages;
    for (const auto& [name, h] : hb)
      if (h.run_id == run_id)
        if (auto w = service::writer_matches_of(h, name)) stages.push_back(std::move(*w));
    return service::unmatched_readers_on_domain(**part, "bench_stage_load", std::move(stages));
  };
  {
    std::unique_lock<std::mutex> lk(hb_m);
    const auto waited_from = BenchClock::now();
    const auto first = unmatched();
    std::vector<std::string> left;
    hb_cv.wait_for(lk, service::kReaderMatchWait * 4, [&] { return (left = unmatched()).empty(); });
    const double waited_s = std::chrono::duration<double>(BenchClock::now() - waited_from).count();
    if (!left.empty()) {
      std::fprintf(stderr, "bench_stage_load: readers still unmatched after %.1f s: %s (logs in %s)\n", waited_s,
                   left.front().c_str(), dir.c_str());
      return 4;
    }
    if (!first.empty())
      std::fprintf(stderr, "bench_stage_load: waited %.2f s after ready for the readers to be matched (first: %s)\n",
                   waited_s, first.front().c_str());
  }
  std::mt19937_64 rng(o.seed);
  const auto period = std::chrono::duration_cast<BenchClock::duration>(std::chrono::duration<double>(1.0 / o.hz));
  const ProcSample f0 = sample_proc(fusion), b0 = sample_proc(belief);
  std::vector<ProcSample> fs{f0}, bs{b0};
  const auto t0 = BenchClock::now();
  auto next_sample = t0 + std::chrono::seconds(1);
  std::size_t written = 0;
  for (std::size_t k = 0; k < steps; ++k) {
    std::this_thread::sleep_until(t0 + static_cast<int64_t>(k) * period);  // the player's 10 Hz clock
    auto ev = make_evidence(spec.value(), static_cast<int64_t>(k), rng);
    const int64_t now = service::wall_now_ns();
    rx.sent(static_cast<int64_t>(k), now);
    for (auto& e : ev) {
      e.source_timestamp_ns = now;
      if ((*ev_pub)->write(e)) ++written;
    }
    msg::ScenarioStep tick;
    tick.source_timestamp_ns = now;
    tick.step = static_cast<int64_t>(k);
    tick.run_id = run_id;
    tick.total_steps = spec->total_steps;
    if (auto st = (*step_pub)->write(tick); !st)
      std::fprintf(stderr, "bench_stage_load: step %zu: %s\n", k, st.error().message.c_str());
    if (BenchClock::now() >= next_sample) {
      fs.push_back(sample_proc(fusion));
      bs.push_back(sample_proc(belief));
      next_sample += std::chrono::seconds(1);
    }
  }
  const double send_s = std::chrono::duration<double>(BenchClock::now() - t0).count();
  rx.wait_total(steps * static_cast<std::size_t>(o.tps), BenchClock::now() + std::chrono::seconds(10));
  const double wall_s = std::chrono::duration<double>(BenchClock::now() - t0).count();
  const ProcSample f1 = sample_proc(fusion), b1 = sample_proc(belief);
  fs.push_back(f1);
  bs.push_back(b1);
  msg::Heartbeat hf, hbl;
  {
    // The services' counters as of the end of the run: a heartbeat made after it (1 s period).
    const int64_t end_ns = service::wall_now_ns();
    std::unique_lock<std::mutex> lk(hb_m);
    hb_cv.wait_for(lk, std::chrono::seconds(3), [&] {
      return hb["perception_fusion"].source_timestamp_ns > end_ns && hb["belief"].source_timestamp_ns > end_ns;
    });
    hf = hb["perception_fusion"];
    hbl = hb["belief"];
  }
  const transport::EndpointStatus risk_status = (*risk_sub)->status();
  ::kill(fusion, SIGTERM);
  ::kill(belief, SIGTERM);
  int st = 0;
  ::waitpid(fusion, &st, 0);
  ::waitpid(belief, &st, 0);

  auto r = rx.result(static_cast<std::size_t>(o.tps));
  auto rss_max = [](const std::vector<ProcSample>& v) {
    int64_t x = 0;
    for (const auto& p : v) x = std::max(x, p.rss_kb);
    return x;
  };
  auto counter = [](const msg::Heartbeat& h, const char* name) -> long long {
    for (const auto& c : h.counters)
      if (c.name == name) return c.value;
    return 0;
  };
  char buf[4096];
  std::snprintf(
      buf, sizeof buf,
      "{\"tps\": %d, \"candidates\": %d, \"sources\": %d, \"hz\": %.1f, \"steps\": %zu, \"send_s\": %.2f,\n"
      " \"evidence_per_s\": %.0f, \"risk_per_s\": %.0f, \"risk_received\": %zu, \"risk_expected\": %zu,\n"
      " \"complete_steps\": %zu, \"latency_ms\": {\"median\": %.2f, \"p99\": %.2f, \"max\": %.2f},\n"
      " \"step_latency_ms\": {\"median\": %.2f, \"p99\": %.2f, \"max\": %.2f},\n"
      " \"fusion\": {\"cpu_pct\": %.1f, \"rss_kb_first\": %lld, \"rss_kb_last\": %lld, \"rss_kb_max\": %lld, "
      "\"evidence_in\": %lld, \"steps_fused\": %lld, \"dropped_or_malformed\": %lld, \"stale_samples\": %lld, "
      "\"future_samples\": %lld},\n"
      " \"belief\": {\"cpu_pct\": %.1f, \"rss_kb_first\": %lld, \"rss_kb_last\": %lld, \"rss_kb_max\": %lld, "
      "\"opinions_in\": %lld, \"risk_out\": %lld, \"stale_samples\": %lld, \"errors\": %lld},\n"
      " \"bench_risk_reader\": {\"samples\": %llu, \"lost_reported_by_dds\": %llu}}\n",
      o.tps, o.candidates, o.sources, o.hz, steps, send_s, static_cast<double>(written) / send_s,
      static_cast<double>(r.total) / wall_s, r.total, steps * static_cast<std::size_t>(o.tps), r.complete_steps,
      quantile(r.sample_ms, 0.5), quantile(r.sample_ms, 0.99), quantile(r.sample_ms, 1.0), quantile(r.step_ms, 0.5),
      quantile(r.step_ms, 0.99), quantile(r.step_ms, 1.0), 100.0 * (f1.cpu_s - f0.cpu_s) / wall_s,
      static_cast<long long>(f0.rss_kb), static_cast<long long>(f1.rss_kb), static_cast<long long>(rss_max(fs)),
      counter(hf, "evidence_in"), counter(hf, "steps_fused"), counter(hf, "errors"), counter(hf, "stale_samples"),
      counter(hf, "future_samples"), 100.0 * (b1.cpu_s - b0.cpu_s) / wall_s, static_cast<long long>(b0.rss_kb),
      static_cast<long long>(b1.rss_kb), static_cast<long long>(rss_max(bs)), counter(hbl, "opinions_in"),
      counter(hbl, "risk_out"), counter(hbl, "stale_samples"), counter(hbl, "errors"),
      static_cast<unsigned long long>(risk_status.samples), static_cast<unsigned long long>(risk_status.lost_or_failed));
  std::fputs(buf, stdout);
  if (!o.json.empty()) std::ofstream(o.json) << buf;
  if (r.complete_steps != steps) {
    std::fprintf(stderr, "bench_stage_load: %zu of %zu steps complete (%s); service logs kept in %s\n",
                 r.complete_steps, steps, r.incomplete.c_str(), dir.c_str());
    return 1;
  }
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_stage_load: perception_fusion + belief under N TPs x M candidates x S sources at H Hz"};
  Options o;
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--tps", o.tps, "traffic participants")->check(CLI::Range(1, 5000))->capture_default_str();
  app.add_option("--candidates", o.candidates, "candidates per TP")->check(CLI::Range(1, 16))->capture_default_str();
  app.add_option("--sources", o.sources, "sources, each on every TP (the first scripted)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--hz", o.hz, "steps per second")->check(CLI::Range(0.1, 1000.0))->capture_default_str();
  app.add_option("--seconds", o.seconds, "measured duration")->check(CLI::Range(1.0, 36000.0))->capture_default_str();
  app.add_option("--fusion-cpu", o.fusion_cpu, "core the fusion is pinned to")->capture_default_str();
  app.add_option("--belief-cpu", o.belief_cpu, "core the belief service is pinned to")->capture_default_str();
  app.add_option("--transport", o.transport, "fastdds | cyclonedds")->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the synthetic evidence")->capture_default_str();
  app.add_option("--json", o.json, "also write the result to this file");
  CLI11_PARSE(app, argc, argv);
  return run(o);
}
