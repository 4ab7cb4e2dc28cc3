// bench_monitor_qos: which reader QoS receives what a canonical (RELIABLE, TRANSIENT_LOCAL) writer
// sends right after discovery, per backend route. The numbers behind the --qos default
// (docs/monitor.md, "Reader QoS").
//
// Per trial: fresh participants, a writer and a reader on a fresh topic in one process, wait until the WRITER
// reports the match (what a service does before its first write), write 5 EgoState samples, wait
// up to 3 s for them. A trial is complete when all 5 arrive.
//
// Usage: bench_monitor_qos [--trials N] [--domain D]   (default 10 trials, domain 9)

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bftsmpc/transport/topics.hpp"

namespace {

using namespace bftsmpc;
using namespace std::chrono_literals;

struct Outcome {
  int complete = 0, trials = 0;
  std::vector<size_t> received;
};

Outcome run(transport::Backend wb, transport::Backend rb, const transport::Qos& reader_qos, int trials,
            int domain, int& topic_counter) {
  Outcome o;
  for (int t = 0; t < trials; ++t) {
    // Fresh participants per trial: the situation of a service starting next to the monitor
    // (with participants already discovered, endpoint discovery is fast and losses rarer).
    auto w = transport::make_participant(wb, domain, {.name = "qos_matrix_writer"});
    auto r = transport::make_participant(rb, domain, {.name = "qos_matrix_reader"});
    if (!w || !r) {
      std::fprintf(stderr, "participant: %s\n", (!w ? w.error() : r.error()).message.c_str());
      std::exit(1);
    }
    const std::string topic = "bftsmpc_qos_matrix/t" + std::to_string(topic_counter++);
    auto pub =
        (*w)->create_publisher<msg::EgoState>(topic, transport::qos_of(transport::QosProfile::reliable));
    auto sub = (*r)->create_subscriber<msg::EgoState>(topic, reader_qos);
    if (!pub || !sub) {
      std::fprintf(stderr, "endpoint: %s\n", (!pub ? pub.error() : sub.error()).message.c_str());
      std::exit(1);
    }
    (*pub)->wait_for_matched(1, 10s);
    for (int i = 0; i < 5; ++i) {
      msg::EgoState e;
      e.step = i;
      (void)(*pub)->write(e);
    }
    std::vector<transport::Sample<msg::EgoState>> got;
    (*sub)->wait_for_samples(got, 5, 3s);
    ++o.trials;
    if (got.size() == 5) ++o.complete;
    o.received.push_back(got.size());
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 10, domain = 9;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--trials")
      trials = std::atoi(argv[i + 1]);
    else if (a == "--domain")
      domain = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: bench_monitor_qos [--trials N] [--domain D]\n");
      return 2;
    }
  }
  using transport::Backend;
  using transport::Durability;
  using transport::Reliability;
  const std::vector<std::pair<const char*, transport::Qos>> qos{
      {"RELIABLE, TRANSIENT_LOCAL (canonical)", transport::qos_of(transport::QosProfile::reliable)},
      {"BEST_EFFORT, VOLATILE (monitor)", {Reliability::best_effort, Durability::volatile_, 64}},
      {"RELIABLE, VOLATILE", {Reliability::reliable, Durability::volatile_, 64}},
  };
  const std::vector<std::pair<Backend, Backend>> routes{{Backend::fastdds, Backend::fastdds},
                                                        {Backend::fastdds, Backend::cyclonedds},
                                                        {Backend::cyclonedds, Backend::fastdds},
                                                        {Backend::cyclonedds, Backend::cyclonedds}};
  int counter = 0;
  std::printf(
      "| reader QoS | Fast->Fast | Fast->Cyclone | Cyclone->Fast | Cyclone->Cyclone "
      "|\n|---|---|---|---|---|\n");
  for (const auto& [name, q] : qos) {
    std::printf("| %s |", name);
    for (const auto& [wb, rb] : routes) {
      const auto o = run(wb, rb, q, trials, domain, counter);
      std::string got;
      for (size_t n : o.received) got += std::to_string(n);
      std::printf(" %d/%d (%s) |", o.complete, o.trials, got.c_str());
      std::fflush(stdout);
    }
    std::printf("\n");
  }
  return 0;
}
