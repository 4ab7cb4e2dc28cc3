#include "bftsmpc/service/shard.hpp"

#include <charconv>
#include <optional>
#include <string_view>
#include <set>

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::service {

namespace {
std::optional<int> parse_int(std::string_view s) {
  int v = 0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}
}  // namespace

Result<Shard> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto fail = [&] {
    return make_error("--shard '" + text + "': expected K/N with 1 <= K <= N <= " + std::to_string(kMaxShards) +
                      " (e.g. 2/3: the second of three shards)");
  };
  if (slash == std::string::npos) return fail();
  auto k = parse_int(std::string_view(text).substr(0, slash));
  auto n = parse_int(std::string_view(text).substr(slash + 1));
  if (!k || !n || *n < 1 || *n > kMaxShards || *k < 1 || *k > *n) return fail();
  return Shard{*k, *n};
}

std::string to_string(const Shard& s) { return std::to_string(s.index) + "/" + std::to_string(s.count); }

int shard_of_tp(int tp_id, int count) {
  BFTSMPC_CHECK(tp_id >= 0 && count >= 1, "tp_id=" << tp_id << " count=" << count);
  return tp_id % count + 1;
}

bool serves(const Shard& s, int tp_id) { return tp_id >= 0 && shard_of_tp(tp_id, s.count) == s.index; }

Shard shard_of_heartbeat(const msg::Heartbeat& h) {
  Shard s;
  for (const auto& c : h.counters) {
    if (c.name == kShardIndexCounter) s.index = static_cast<int>(c.value);
    if (c.name == kShardCountCounter) s.count = static_cast<int>(c.value);
  }
  return s;
}

std::string shard_name(const std::string& service, const Shard& s) {
  return s.count == 1 ? service : service + " shard " + to_string(s);
}

std::vector<std::string> ShardSet::conflicts() const {
  std::vector<std::string> out;
  std::set<int> counts;
  for (const auto& [key, pids] : pids_) {
    counts.insert(key.first);
    if (pids.size() < 2) continue;
    std::string list;
    for (uint32_t p : pids) list += (list.empty() ? "" : ", ") + std::to_string(p);
    out.push_back(shard_name(service_, {key.second, key.first}) + " served twice (pids " + list + ")");
  }
  if (counts.size() > 1) {
    std::string list;
    for (const auto& [key, pids] : pids_) list += (list.empty() ? "" : " and ") + to_string({key.second, key.first});
    out.push_back(service_ + " announced as " + list + " (every shard of a stage must have the same N)");
  }
  return out;
}

std::vector<std::string> ShardSet::missing() const {
  std::vector<std::string> out;
  if (pids_.empty()) return out;
  const int n = pids_.begin()->first.first;
  for (int k = 1; k <= n; ++k)
    if (!pids_.count({n, k})) out.push_back(shard_name(service_, {k, n}));
  return out;
}

}  // namespace bftsmpc::service
