#pragma once
// Helpers of the monitor and record/replay process tests: read the JSON reports a
// bftsmpc-monitor child wrote to its log, wait for one that satisfies a condition (deadline, no sleep).

#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::test {

/// Every JSON report line of a monitor log (its stderr log lines start with '[').
inline std::vector<nlohmann::json> read_reports(const std::string& log_path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(log_path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line.front() != '{') continue;
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded()) out.push_back(std::move(j));
  }
  return out;
}

/// Waits until some report of the log (after the first `skip`) satisfies pred; returns it (null
/// json at the deadline).
inline nlohmann::json wait_for_report(const std::string& log_path, const std::function<bool(const nlohmann::json&)>& pred,
                                      std::chrono::milliseconds timeout, size_t skip = 0) {
  nlohmann::json found;
  transport::wait_until(
      [&] {
        const auto reports = read_reports(log_path);
        for (size_t i = skip; i < reports.size(); ++i)
          if (const auto& r = reports[i]; pred(r)) {
            found = r;
            return true;
          }
        return false;
      },
      std::chrono::steady_clock::now() + timeout, nullptr, std::chrono::milliseconds(100));
  return found;
}

inline const nlohmann::json* find_participant(const nlohmann::json& report, const std::string& name) {
  for (const auto& p : report.at("participants"))
    if (p.at("name") == name) return &p;
  return nullptr;
}

inline const nlohmann::json* find_endpoint(const nlohmann::json& participant, const std::string& topic,
                                           const std::string& kind) {
  for (const auto& e : participant.at("endpoints"))
    if (e.at("topic") == topic && e.at("kind") == kind) return &e;
  return nullptr;
}

}  // namespace bftsmpc::test
