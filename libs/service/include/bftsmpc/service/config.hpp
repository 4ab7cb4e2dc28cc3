#pragma once
// Strict YAML config loading for the services (house style: unknown and missing keys rejected,
// out-of-range values named, ALL problems reported at once as "FILE:LINE: key.path: message").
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

namespace bftsmpc::service {

/// Reads a YAML file. Errors: unreadable file, malformed YAML (with the parser's line), a
/// top-level value that is not a mapping.
Result<YAML::Node> load_yaml_file(const std::string& path);

/// Collects errors while reading keys of nested mappings; every key read is remembered so that
/// finish() can report the keys nobody asked for.
class ConfigReader {
 public:
  ConfigReader(std::string file_name, YAML::Node root);

  /// Descends into the mapping `key` of the current mapping (an error if missing or not a
  /// mapping; the reader then stays at a dummy node so that later reads only add errors).
  void push(const std::string& key);
  void pop();

  /// Required number in [lo, hi].
  double number(const std::string& key, double lo, double hi);
  /// Required integer in [lo, hi].
  int64_t integer(const std::string& key, int64_t lo, int64_t hi);
  bool boolean(const std::string& key);
  /// Required string; if `choices` is non-empty it must be one of them.
  std::string string(const std::string& key, const std::vector<std::string>& choices = {});

  /// Adds an error at the current mapping (e.g. a cross-key check).
  void error(const std::string& key, const std::string& message);

  /// Reports unknown keys (every mapping that was pushed) and all errors collected.
  Status finish();

 private:
  struct Frame {
    YAML::Node node;
    std::string path;
    std::vector<std::string> used;
    bool valid = true;
  };
  YAML::Node child(const std::string& key);
  std::string where(const YAML::Node& n, const std::string& key) const;
  void check_unknown(const Frame& f);

  std::string file_;
  std::vector<Frame> stack_;
  std::vector<std::string> errors_;
};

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
};

/// Reads the `service:` block (keys domain_id, transport, log_level, heartbeat_period_s).
CommonConfig read_common_config(ConfigReader& reader, const std::string& key = "service");

/// Name of the environment variable with the domain id: "BFTSMPC_DOMAIN_ID".
inline constexpr const char* kDomainEnvVar = "BFTSMPC_DOMAIN_ID";

/// Domain id with the precedence option > $BFTSMPC_DOMAIN_ID > config. Errors: a non-integer or
/// out-of-range value (names it and where it came from).
Result<int> resolve_domain_id(std::optional<int> cli_option, const char* env_value, int config_value);

}  // namespace bftsmpc::service
