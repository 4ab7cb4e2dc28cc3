#pragma once
// Shards of a stage service (docs/services.md, "Shards"): `--shard K/N` makes a perception_fusion
// or belief process serve only the TPs of shard K of N. The TP of id t belongs to shard
// (t mod N) + 1: stable (the same on every host, backend and run; it depends on t and N only) and,
// as tp_ids are 0..n-1 in run-spec order, balanced to within one TP. Each process announces its
// shard in its heartbeat (counters "shard_index" = K and "shard_count" = N; an unsharded stage
// announces 1/1); ShardSet checks the announcements of one stage: every shard exactly once.
//
// Thread-safety: values only; ShardSet is not thread-safe (one per check).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/msg/messages.hpp"

namespace bftsmpc::service {

struct Shard {
  int index = 1;  ///< K, 1..count
  int count = 1;  ///< N, 1..kMaxShards
  bool operator==(const Shard&) const = default;
};

constexpr int kMaxShards = 64;
constexpr const char* kShardIndexCounter = "shard_index";
constexpr const char* kShardCountCounter = "shard_count";

/// "K/N" with 1 <= K <= N <= kMaxShards. Error: names the text and the expected form.
Result<Shard> parse_shard(const std::string& text);
/// "K/N".
std::string to_string(const Shard& s);
/// The shard (1-based) that serves TP `tp_id` among `count`: (tp_id mod count) + 1.
/// Precondition: tp_id >= 0, count >= 1 (checked).
int shard_of_tp(int tp_id, int count);
/// Whether shard `s` serves TP `tp_id`.
bool serves(const Shard& s, int tp_id);
/// The shard a heartbeat announces; 1/1 when it announces none (an unsharded stage).
Shard shard_of_heartbeat(const msg::Heartbeat& h);
/// "belief shard 2/3"; just the service name for an unsharded stage (1/1).
std::string shard_name(const std::string& service, const Shard& s);

/// The live processes of one stage service for one run, by the shard each announces; says which
/// shard is missing or served twice.
class ShardSet {
 public:
  explicit ShardSet(std::string service) : service_(std::move(service)) {}
  void add(const Shard& s, uint32_t pid) { pids_[{s.count, s.index}].push_back(pid); }
  /// Nothing announced at all.
  bool empty() const { return pids_.empty(); }
  /// Shards served by two or more processes (or announced with different N), each named:
  /// "belief shard 1/2 served twice (pids 10, 11)", "perception_fusion announced as 1/2 and 1/3".
  /// Empty when every process has a shard of its own and all announce the same N.
  std::vector<std::string> conflicts() const;
  /// The shards of the announced N that no process serves, each named: "belief shard 2/2".
  /// Precondition: conflicts() is empty.
  std::vector<std::string> missing() const;

 private:
  std::string service_;
  std::map<std::pair<int, int>, std::vector<uint32_t>> pids_;  // (N, K) -> pids
};

}  // namespace bftsmpc::service
