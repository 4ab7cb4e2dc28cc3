// bench_belief: transforms and combinations per second for M = 2..8 candidates (median over
// repeats). A program, not a test: run it by hand, paste its table into docs/BENCHMARKS.md ("Belief core").
//
// Opinion shape (fixed seed): every singleton, the M−1 adjacent pairs {θi, θi+1}, and Θ — 2M focal
// sets, the kind of opinion a fusion of per-candidate likelihoods with a few ambiguous pairs gives.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "bftsmpc/belief/belief.hpp"
#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/common/stats.hpp"

namespace bf = bftsmpc::belief;

namespace {

bf::MassFunction make_opinion(int m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::vector<bf::FocalEntry> e;
  for (int i = 0; i < m; ++i) e.push_back({bf::singleton(i), u(rng)});
  for (int i = 0; i + 1 < m; ++i) e.push_back({bf::singleton(i) | bf::singleton(i + 1), 0.3 * u(rng)});
  e.push_back({bf::full_set(m), u(rng)});
  double s = 0;
  for (const auto& x : e) s += x.mass;
  for (auto& x : e) x.mass /= s;
  return bf::MassFunction::create(m, e).value();
}

volatile double g_sink = 0;  // keeps the optimiser from dropping the work

struct Case {
  std::string name;
  std::function<double()> run;  // one operation; returns something to sink
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_belief: belief-core operations per second for M = 2..8 (median over repeats)"};
  int repeats = 7;
  double min_repeat_ms = 20.0;
  int max_m = 8;
  uint64_t seed = 42;
  app.add_option("--repeats", repeats, "timed repeats per case")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--min-repeat-ms", min_repeat_ms, "minimum duration of one repeat")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  app.add_option("--max-m", max_m, "largest frame")->check(CLI::Range(2, 16))->capture_default_str();
  app.add_option("--seed", seed, "seed of the random opinions")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const bftsmpc::SteadyClock clock;
  std::mt19937_64 rng(seed);
  std::vector<std::string> names;
  std::vector<std::vector<double>> table;  // [case][m-2] = median ops/s

  for (int m = 2; m <= max_m; ++m) {
    const bf::MassFunction a = make_opinion(m, rng), b = make_opinion(m, rng);
    const bf::MassFunction pair[] = {a, b};
    std::vector<Case> cases = {
        {"transform inverse_plausibility", [&] { return bf::inverse_plausibility(a).value()[0]; }},
        {"transform normalized_singletons", [&] { return bf::normalized_singletons(a).value()[0]; }},
        {"transform pignistic", [&] { return bf::pignistic(a).value()[0]; }},
        {"transform plausibility", [&] { return bf::plausibility_transform(a).value()[0]; }},
        {"combine conjunctive (2 inputs)", [&] { return bf::conjunctive(pair).value().conflict; }},
        {"combine dempster (2 inputs)", [&] { return bf::dempster(pair).value().conflict; }},
        {"combine yager (2 inputs)", [&] { return bf::yager(pair).value().conflict; }},
        {"combine dubois_prade (2 inputs)", [&] { return bf::dubois_prade(pair).value().conflict; }},
        {"combine disjunctive (2 inputs)", [&] { return bf::disjunctive(pair).value().conflict; }},
        {"fusion cumulative (CBF)", [&] { return bf::cumulative_fusion(a, b).value().uncertainty(); }},
        {"fusion weighted (WBF)", [&] { return bf::weighted_fusion(a, b).value().uncertainty(); }},
        {"risk inverse_plausibility",
         [&] { return bf::compute_risk(a, bf::RiskMethod::inverse_plausibility).value()[0].beta; }},
        {"risk tightening", [&] { return bf::compute_risk(a, bf::RiskMethod::tightening).value()[0].scale; }},
    };
    if (table.empty()) {
      for (const auto& c : cases) names.push_back(c.name);
      table.resize(cases.size());
    }
    for (size_t ci = 0; ci < cases.size(); ++ci) {
      auto& c = cases[ci];
      // Calibrate the iteration count so that one repeat lasts at least min_repeat_ms.
      long iters = 1;
      for (;;) {
        const int64_t t0 = clock.now_ns();
        for (long i = 0; i < iters; ++i) g_sink = g_sink + c.run();
        const double ms = static_cast<double>(clock.now_ns() - t0) / 1e6;
        if (ms >= min_repeat_ms) break;
        iters *= 2;
      }
      std::vector<double> rates;
      for (int r = 0; r < repeats; ++r) {
        const int64_t t0 = clock.now_ns();
        for (long i = 0; i < iters; ++i) g_sink = g_sink + c.run();
        const double s = static_cast<double>(clock.now_ns() - t0) / 1e9;
        rates.push_back(static_cast<double>(iters) / s);
      }
      table[ci].push_back(bftsmpc::summarize(rates).median);
    }
  }

  std::printf(
      "Median operations per second over %d repeats (each >= %.0f ms), opinions with 2M focal sets, seed "
      "%llu\n\n",
      repeats, min_repeat_ms, static_cast<unsigned long long>(seed));
  std::printf("| operation |");
  for (int m = 2; m <= max_m; ++m) std::printf(" M=%d |", m);
  std::printf("\n|---|");
  for (int m = 2; m <= max_m; ++m) std::printf("---:|");
  std::printf("\n");
  for (size_t ci = 0; ci < names.size(); ++ci) {
    std::printf("| %s |", names[ci].c_str());
    for (double v : table[ci]) {
      if (v >= 1e6) {
        std::printf(" %.2fM |", v / 1e6);
      } else {
        std::printf(" %.0fk |", v / 1e3);
      }
    }
    std::printf("\n");
  }
  return 0;
}
