#include "bftsmpc/service/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "bftsmpc/transport/transport.hpp"

namespace bftsmpc::service {

Result<YAML::Node> load_yaml_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(path + ": cannot read the config file");
  std::stringstream ss;
  ss << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(ss.str());
  } catch (const YAML::Exception& e) {
    return make_error(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) return make_error(path + ": the top level must be a mapping of keys");
  return root;
}

ConfigReader::ConfigReader(std::string file_name, YAML::Node root) : file_(std::move(file_name)) {
  stack_.push_back({root, "", {}, root.IsMap()});
}

std::string ConfigReader::where(const YAML::Node& n, const std::string& key) const {
  std::ostringstream os;
  os << file_;
  if (n.IsDefined() && n.Mark().line >= 0) os << ":" << n.Mark().line + 1;
  os << ": " << (stack_.back().path.empty() ? "" : stack_.back().path + ".") << key;
  return os.str();
}

void ConfigReader::error(const std::string& key, const std::string& message) {
  errors_.push_back(where(stack_.back().node, key) + ": " + message);
}

YAML::Node ConfigReader::child(const std::string& key) {
  Frame& f = stack_.back();
  if (!f.valid) return YAML::Node(YAML::NodeType::Undefined);
  f.used.push_back(key);
  YAML::Node n = f.node[key];
  if (!n.IsDefined() || n.IsNull()) {
    errors_.push_back(where(f.node, key) + ": missing key");
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return n;
}

void ConfigReader::push(const std::string& key) {
  YAML::Node n = child(key);
  const std::string path = stack_.back().path.empty() ? key : stack_.back().path + "." + key;
  bool valid = n.IsDefined() && n.IsMap();
  if (n.IsDefined() && !n.IsMap()) errors_.push_back(where(n, key) + ": expected a mapping of keys");
  stack_.push_back({valid ? n : YAML::Node(YAML::NodeType::Map), path, {}, valid});
}

void ConfigReader::check_unknown(const Frame& f) {
  if (!f.valid) return;
  for (const auto& kv : f.node) {
    const std::string k = kv.first.as<std::string>();
    if (std::find(f.used.begin(), f.used.end(), k) == f.used.end())
      errors_.push_back(file_ + ":" + std::to_string(kv.first.Mark().line + 1) + ": " +
                        (f.path.empty() ? "" : f.path + ".") + k + ": unknown key");
  }
}

void ConfigReader::pop() {
  if (stack_.size() <= 1) return;
  check_unknown(stack_.back());
  stack_.pop_back();
}

double ConfigReader::number(const std::string& key, double lo, double hi) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return lo;
  double v = 0.0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    errors_.push_back(where(n, key) + ": expected a number, got '" + (n.IsScalar() ? n.Scalar() : "a non-scalar") + "'");
    return lo;
  }
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream os;
    os << where(n, key) << ": " << v << " outside [" << lo << ", " << hi << "]";
    errors_.push_back(os.str());
  }
  return v;
}

int64_t ConfigReader::integer(const std::string& key, int64_t lo, int64_t hi) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return lo;
  int64_t v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<int64_t>();
  } catch (const YAML::Exception&) {
    errors_.push_back(where(n, key) + ": expected an integer, got '" + (n.IsScalar() ? n.Scalar() : "a non-scalar") +
                      "'");
    return lo;
  }
  if (v < lo || v > hi)
    errors_.push_back(where(n, key) + ": " + std::to_string(v) + " outside [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
  return v;
}

bool ConfigReader::boolean(const std::string& key) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return false;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    errors_.push_back(where(n, key) + ": expected true or false, got '" + (n.IsScalar() ? n.Scalar() : "a non-scalar") +
                      "'");
    return false;
  }
}

std::string ConfigReader::string(const std::string& key, const std::vector<std::string>& choices) {
  YAML::Node n = child(key);
  if (!n.IsDefined()) return {};
  if (!n.IsScalar()) {
    errors_.push_back(where(n, key) + ": expected a string");
    return {};
  }
  std::string v = n.Scalar();
  if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    errors_.push_back(where(n, key) + ": '" + v + "' is not one of: " + list);
  }
  return v;
}

Status ConfigReader::finish() {
  while (stack_.size() > 1) pop();
  check_unknown(stack_.front());
  if (errors_.empty()) return Ok{};
  std::string all;
  for (const auto& e : errors_) all += (all.empty() ? "" : "\n") + e;
  return make_error(all);
}

CommonConfig read_common_config(ConfigReader& r, const std::string& key) {
  CommonConfig c;
  r.push(key);
  c.domain_id = static_cast<int>(r.integer("domain_id", transport::kMinDomainId, transport::kMaxDomainId));
  c.transport = r.string("transport", transport::available_backends());
  c.log_level = r.string("log_level", {"trace", "debug", "info", "warn", "error", "critical", "off"});
  c.heartbeat_period_s = r.number("heartbeat_period_s", 0.05, 60.0);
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
