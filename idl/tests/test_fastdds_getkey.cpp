// The generated Fast DDS getKey() is reentrant (idl/patch_fastddsgen.py).
//
// Fast DDS calls getKey() on one type object from the writing thread and from its receive
// threads at once. fastddsgen's version serialised every key into one member buffer; two threads
// could then file a sample under the other's instance handle. Here several threads compute the
// handles of distinct keys on one shared type object and every handle must equal the one computed
// alone beforehand: both the hashed (string key, > 16 bytes) and the raw (<= 16 bytes) paths.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "bftsmpc_wirePubSubTypes.h"

namespace {

using eprosima::fastrtps::rtps::InstanceHandle_t;

constexpr int kThreads = 4;
constexpr int kRounds = 20000;

template <typename PubSub, typename Sample>
std::vector<std::string> handles_of(PubSub& type, std::vector<Sample>& samples) {
  std::vector<std::string> out;
  for (auto& sample : samples) {
    InstanceHandle_t handle;
    EXPECT_TRUE(type.getKey(&sample, &handle, false));
    out.emplace_back(reinterpret_cast<const char*>(static_cast<const unsigned char*>(handle.value)), 16);
  }
  return out;
}

// Every thread recomputes its own sample's handle kRounds times on the shared type object;
// returns how many of those differed from the handle computed single-threaded.
template <typename PubSub, typename Sample>
int mismatches_under_contention(PubSub& type, std::vector<Sample>& samples) {
  const std::vector<std::string> expected = handles_of(type, samples);
  for (std::size_t i = 1; i < expected.size(); ++i) {
    EXPECT_NE(expected[i], expected[0]) << "test keys must give distinct handles";
  }
  std::atomic<int> wrong{0};
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      while (!go.load()) {
      }
      for (int r = 0; r < kRounds; ++r) {
        InstanceHandle_t handle;
        type.getKey(&samples[static_cast<std::size_t>(t)], &handle, false);
        if (std::string(reinterpret_cast<const char*>(static_cast<const unsigned char*>(handle.value)), 16) !=
            expected[static_cast<std::size_t>(t)]) {
          wrong.fetch_add(1);
        }
      }
    });
  }
  go.store(true);
  for (auto& thread : threads) thread.join();
  return wrong.load();
}

TEST(WireFastddsGetKey, HashedStringKeyIsReentrant) {
  bftsmpc::wire::HeartbeatPubSubType type;
  std::vector<bftsmpc::wire::Heartbeat> samples(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    samples[static_cast<std::size_t>(t)].service_name("service_number_" + std::to_string(t));
    samples[static_cast<std::size_t>(t)].pid(static_cast<uint32_t>(1000 + t));
  }
  EXPECT_EQ(mismatches_under_contention(type, samples), 0);
}

TEST(WireFastddsGetKey, RawShortKeyIsReentrant) {
  bftsmpc::wire::OpinionPubSubType type;
  std::vector<bftsmpc::wire::Opinion> samples(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    samples[static_cast<std::size_t>(t)].run_id(static_cast<uint32_t>(7 + t));
    samples[static_cast<std::size_t>(t)].tp_id(100 * (t + 1));
  }
  EXPECT_EQ(mismatches_under_contention(type, samples), 0);
}

TEST(WireFastddsGetKey, ShortKeyHandleIsTheZeroPaddedKey) {
  // The raw path copies 16 bytes of the buffer: bytes past the key must be zero, on every call.
  bftsmpc::wire::OpinionPubSubType type;
  bftsmpc::wire::Opinion sample;
  sample.run_id(0x01020304u);
  sample.tp_id(0x05060708);
  InstanceHandle_t handle;
  ASSERT_TRUE(type.getKey(&sample, &handle, false));
  const std::array<unsigned char, 16> expected{1, 2, 3, 4, 5, 6, 7, 8, 0, 0, 0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(handle.value[i], expected[i]) << "byte " << i;
}

}  // namespace
