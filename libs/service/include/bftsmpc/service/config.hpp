#pragma once
// Strict YAML config loading for the services (house style: unknown, duplicate and missing keys
// rejected, wrong types and out-of-range values named, ALL problems reported at once as
// "FILE:LINE: key.path: message"), through the one reader of libs/common.
//
// Usage:
//   auto doc = load_yaml_file(path);                 // Result<YAML::Node>: unreadable / malformed
//   ConfigReader r(path, doc.value());
//   auto svc = read_common_config(r, "service");     // the `service:` block every service has
//   double t = r.number("step_timeout_s", 0.01, 600);
//   if (auto st = r.finish(); !st) ...               // unknown keys + every error so far
//
// Thread-safety: a ConfigReader is a single-threaded builder.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>
#include <yaml-cpp/yaml.h>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/yaml_reader.hpp"
#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

/// Reads a YAML file (bftsmpc::yaml::load_file). Errors: unreadable file, malformed YAML (with the
/// parser's line), a top-level value that is not a map.
Result<YAML::Node> load_yaml_file(const std::string& path);

/// As load_yaml_file, from text; `file_name` is used in the messages (the fuzz target's entry).
Result<YAML::Node> parse_yaml_config(const std::string& text, const std::string& file_name);

/// The project's strict reader over nested maps (bftsmpc/common/yaml_reader.hpp: its rules and
/// every message are documented there, shared with the scenario loader and the planner settings).
using ConfigReader = yaml::KeyReader;

/// The block every service config has under `service:`.
struct CommonConfig {
  /// DDS domain, 0..101. Overridden by --domain, then $BFTSMPC_DOMAIN_ID.
  int domain_id = 0;
  /// fastdds | cyclonedds. Overridden by --transport, then $BFTSMPC_TRANSPORT.
  std::string transport = "fastdds";
  /// trace | debug | info | warn | error | critical | off. Overridden by --log-level.
  std::string log_level = "info";
  /// Period of the heartbeat topic (s), 0.05..60.
  double heartbeat_period_s = 1.0;
  /// DDS Security (optional `security:` map with the keys identity_ca, identity_certificate,
  /// private_key, permissions_ca, governance, permissions: paths of existing files, see
  /// docs/security.md); absent = unsecured participant.
  std::optional<transport::SecurityFiles> security;
};

/// Reads the `service:` block (keys domain_id, transport, log_level, heartbeat_period_s, and the
/// optional security map).
CommonConfig read_common_config(ConfigReader& reader, const std::string& key = "service");

/// Name of the environment variable with the domain id: "BFTSMPC_DOMAIN_ID".
inline constexpr const char* kDomainEnvVar = "BFTSMPC_DOMAIN_ID";

/// Domain id with the precedence option > $BFTSMPC_DOMAIN_ID > config. Errors: a non-integer or
/// out-of-range value (names it and where it came from).
Result<int> resolve_domain_id(std::optional<int> cli_option, const char* env_value, int config_value);

}  // namespace bftsmpc::service
