// libFuzzer target: the strict scenario loader (libs/scenario, docs/scenarios.md) on arbitrary text.
// Property: parse_scenario never crashes, never throws, and every rejection names the file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "bftsmpc/scenario/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto sc = bftsmpc::scenario::parse_scenario(text, "fuzz.yaml");
  if (!sc && sc.error().message.find("fuzz.yaml") == std::string::npos) {
    std::fprintf(stderr, "rejection without the file name: %s\n", sc.error().message.c_str());
    std::abort();
  }
  return 0;
}
