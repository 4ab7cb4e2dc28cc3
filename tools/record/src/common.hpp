#pragma once
// What record and replay share: the domain/transport/topic checks and the exit codes.

#include <iostream>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::record {

inline constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2, kExitSignalled = 130;

inline int usage(const char* cmd, const std::string& message) {
  std::cerr << "bftsmpc " << cmd << ": " << message << "\n";
  return kExitUsage;
}
inline int failure(const char* cmd, const std::string& message) {
  std::cerr << "bftsmpc " << cmd << ": " << message << "\n";
  return kExitFailed;
}

struct CommonSetup {
  transport::Backend backend = transport::Backend::fastdds;
  std::vector<std::string> topics;  ///< full canonical names; empty = all
  bool selected(const std::string& name) const;
};

/// Checks --domain (required, 0..101), --transport (option > $BFTSMPC_TRANSPORT > fastdds) and
/// --topics (canonical names, with or without "bftsmpc/"). Error names the value.
Result<CommonSetup> resolve_common(int domain, const std::string& transport, const std::vector<std::string>& topics);

}  // namespace bftsmpc::record
