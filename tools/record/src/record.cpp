// `bftsmpc record`: every canonical topic's samples into an SQLite recording (bag.hpp).

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <type_traits>

#include "bag.hpp"
#include "bftsmpc/common/clock.hpp"
#include "bftsmpc/monitor/canonical_topics.hpp"
#include "bftsmpc/monitor/msg_json.hpp"
#include "commands.hpp"
#include "common.hpp"

namespace bftsmpc::record {

namespace {

/// Samples queued by the middleware callbacks, written by the main thread.
struct Queue {
  std::mutex mutex;
  std::vector<BagMessage> pending;
  std::map<int64_t, uint64_t> counts;  // by topic id
  void push(BagMessage m) {
    std::lock_guard<std::mutex> lk(mutex);
    ++counts[m.topic_id];
    pending.push_back(std::move(m));
  }
  std::vector<BagMessage> take() {
    std::lock_guard<std::mutex> lk(mutex);
    std::vector<BagMessage> out;
    out.swap(pending);
    return out;
  }
};

constexpr std::chrono::milliseconds kFlushPeriod{200};

}  // namespace

int run_record(const RecordOptions& o, service::ShutdownWatcher& shutdown) {
  auto setup = resolve_common(o.domain, o.transport, o.topics);
  if (!setup) return usage("record", setup.error().message);
  if (o.out.empty()) return usage("record", "--out FILE.db is required");
  if (!(o.duration_s >= 0)) return usage("record", fmt::format("bad --duration {}: must be >= 0 s", o.duration_s));
  auto bag = Bag::create(o.out);
  if (!bag) return usage("record", bag.error().message);

  auto part = transport::make_participant(setup->backend, o.domain, {.name = "bftsmpc-record", .announce_period = transport::kObserverAnnouncePeriod});
  if (!part) return failure("record", part.error().message);
  Queue queue;
  std::vector<std::shared_ptr<void>> subscribers;
  std::map<int64_t, std::function<transport::EndpointStatus()>> status;  // by topic id
  std::map<int64_t, std::string> names;
  std::optional<Error> error;
  monitor::for_each_canonical_topic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::value_type;
    if (error || !setup->selected(std::string(topic.name))) return;
    auto id = (*bag)->add_topic({0, std::string(topic.name), std::string(msg::TypeTraits<T>::type_name),
                                 kSerializationFormat, std::string(transport::to_string(topic.profile))});
    if (!id) {
      error = id.error();
      return;
    }
    names[*id] = std::string(topic.name);
    const int64_t topic_id = *id;
    auto sub = (*part)->create_subscriber(topic, [&queue, topic_id](const T& s, const transport::SampleInfo& info) {
      const nlohmann::json j = s;
      queue.push({topic_id, info.reception_timestamp_ns, info.dds_source_timestamp_ns, info.writer_guid,
                  nlohmann::json::to_cbor(j)});
    });
    if (!sub) {
      error = sub.error();
      return;
    }
    std::shared_ptr<transport::Subscriber<T>> shared(std::move(*sub));
    status[topic_id] = [shared] { return shared->status(); };
    subscribers.push_back(shared);
  });
  if (error) return failure("record", error->message);
  const int64_t start_ns = SystemClock().now_ns();
  (void)(*bag)->set_metadata("domain_id", std::to_string(o.domain));
  (void)(*bag)->set_metadata("transport", std::string(transport::to_string(setup->backend)));
  (void)(*bag)->set_metadata("start_ns", std::to_string(start_ns));
  std::cerr << "bftsmpc record: recording " << names.size() << " topics on DDS domain " << o.domain << " ("
            << transport::to_string(setup->backend) << ") to " << o.out << "; Ctrl-C stops" << std::endl;

  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = o.duration_s > 0 ? t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                    std::chrono::duration<double>(o.duration_s))
                                         : std::chrono::steady_clock::time_point::max();
  while (!shutdown.requested() && std::chrono::steady_clock::now() < deadline) {
    shutdown.wait_for(std::min(kFlushPeriod, std::chrono::duration_cast<std::chrono::milliseconds>(
                                                 deadline - std::chrono::steady_clock::now())));
    if (auto s = (*bag)->write(queue.take()); !s) return failure("record", s.error().message);
  }
  std::map<int64_t, transport::EndpointStatus> final_status;
  for (const auto& [id, f] : status) final_status[id] = f();
  status.clear();
  subscribers.clear();  // no callback after this
  if (auto s = (*bag)->write(queue.take()); !s) return failure("record", s.error().message);
  const int64_t end_ns = SystemClock().now_ns();
  (void)(*bag)->set_metadata("end_ns", std::to_string(end_ns));
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bag->reset();  // closes the database (folds the WAL journal into the file)

  uint64_t total = 0;
  for (const auto& [id, n] : queue.counts) total += n;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(o.out, ec);
  std::cout << fmt::format("bftsmpc record: {} messages on {} topics in {:.1f} s to {} ({:.1f} kB){}\n", total,
                           queue.counts.size(), secs, o.out, ec ? 0.0 : static_cast<double>(bytes) / 1e3,
                           shutdown.requested() ? " (stopped by signal)" : "");
  std::cout << fmt::format("  {:<32} {:>8} {:>8} {:>6}\n", "topic", "messages", "writers", "errors");
  for (const auto& [id, name] : names) {
    const auto it = queue.counts.find(id);
    const auto& st = final_status[id];
    std::cout << fmt::format("  {:<32} {:>8} {:>8} {:>6}\n", name, it == queue.counts.end() ? 0 : it->second, st.matched,
                             st.callback_errors);
    if (!st.last_callback_error.empty()) std::cout << "    last error: " << st.last_callback_error << "\n";
  }
  return kExitOk;
}

}  // namespace bftsmpc::record
