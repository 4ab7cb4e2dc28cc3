// libFuzzer target: the services' strict config loader (libs/service/config.hpp) on arbitrary
// text: the YAML parse and top-level check, the `service:` block every service has, and the
// planner service's `planner.solver` settings (the largest block, planner::read_planner_config).
// Property: no crash, no exception; a rejection names the file.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bftsmpc/planner/config_yaml.hpp"
#include "bftsmpc/service/config.hpp"

namespace {

void check_names_file(const std::string& message) {
  if (message.find("fuzz.yaml") == std::string::npos) {
    std::fprintf(stderr, "rejection without the file name: %s\n", message.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bftsmpc::service;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto doc = parse_yaml_config(text, "fuzz.yaml");
  if (!doc) {
    check_names_file(doc.error().message);
    return 0;
  }
  ConfigReader r("fuzz.yaml", doc.value());
  (void)read_common_config(r);
  if (r.push_optional("planner")) {
    (void)r.number("deadline_s", 0.001, 60.0);
    (void)bftsmpc::planner::read_planner_config(r, "solver");
    r.pop();
  }
  if (auto st = r.finish(); !st) check_names_file(st.error().message);
  return 0;
}
