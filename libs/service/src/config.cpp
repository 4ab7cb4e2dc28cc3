#include "bftsmpc/service/config.hpp"

#include <cstdlib>

#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

namespace {

Result<YAML::Node> top_level_map(Result<YAML::Node> root, const std::string& file_name) {
  if (!root) return root;
  if (!root.value().IsMap())
    return make_error(file_name + ": the top level must be a map of keys, got " + yaml::describe(root.value()));
  return root;
}

}  // namespace

Result<YAML::Node> load_yaml_file(const std::string& path) {
  return top_level_map(yaml::load_file(path, "config file"), path);
}

Result<YAML::Node> parse_yaml_config(const std::string& text, const std::string& file_name) {
  return top_level_map(yaml::parse(text, file_name), file_name);
}

namespace {
/// The optional `security:` map of the service block; every file must exist.
std::optional<transport::SecurityFiles> read_security_files(ConfigReader& r) {
  if (!r.push_optional("security")) return std::nullopt;
  transport::SecurityFiles f;
  const auto file = [&](const std::string& key) {
    std::string path = r.string(key);
    if (!path.empty())
      if (auto st = transport::check_security_file("file", path); !st) r.error(key, st.error().message);
    return path;
  };
  f.identity_ca = file("identity_ca");
  f.identity_certificate = file("identity_certificate");
  f.private_key = file("private_key");
  f.permissions_ca = file("permissions_ca");
  f.governance = file("governance");
  f.permissions = file("permissions");
  r.pop();
  return f;
}
}  // namespace

CommonConfig read_common_config(ConfigReader& r, const std::string& key) {
  CommonConfig c;
  r.push(key);
  c.domain_id = static_cast<int>(r.integer("domain_id", transport::kMinDomainId, transport::kMaxDomainId));
  c.transport = r.string("transport", transport::available_backends());
  c.log_level = r.string("log_level", {"trace", "debug", "info", "warn", "error", "critical", "off"});
  c.heartbeat_period_s = r.number("heartbeat_period_s", 0.05, 60.0);
  c.security = read_security_files(r);
  r.pop();
  return c;
}

Result<int> resolve_domain_id(std::optional<int> cli_option, const char* env_value, int config_value) {
  int v = config_value;
  std::string from = "the config file";
  if (cli_option) {
    v = *cli_option;
    from = "--domain";
  } else if (env_value && *env_value) {
    from = std::string("$") + kDomainEnvVar;
    char* end = nullptr;
    long parsed = std::strtol(env_value, &end, 10);
    if (end == env_value || *end != '\0')
      return make_error(from + "='" + env_value + "' is not an integer domain id");
    v = static_cast<int>(parsed);
  }
  if (v < transport::kMinDomainId || v > transport::kMaxDomainId)
    return make_error("domain id " + std::to_string(v) + " from " + from + " outside " +
                      std::to_string(transport::kMinDomainId) + ".." + std::to_string(transport::kMaxDomainId));
  return v;
}

}  // namespace bftsmpc::service
