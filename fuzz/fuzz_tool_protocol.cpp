// libFuzzer target: the JSON Lines protocol of bftsmpc-tool (tools/bftsmpc_tool/protocol.hpp).
// The first byte picks the precision (1..17), the rest is split into request lines as the tool
// reads stdin. Property: every line gets one response line that is a JSON object with "ok".
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  bftsmpc::tool::ProtocolOptions options;
  options.precision = 1 + data[0] % 17;
  std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  int line_number = 0;
  while (!rest.empty()) {
    const auto nl = rest.find('\n');
    const std::string_view line = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
    const std::string response = bftsmpc::tool::handle_request(line, ++line_number, options);
    const auto j = nlohmann::json::parse(response, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("ok") || !j["ok"].is_boolean() || response.find('\n') != std::string::npos) {
      std::fprintf(stderr, "line %d: response is not one JSON object with \"ok\": %s\n", line_number, response.c_str());
      std::abort();
    }
  }
  return 0;
}
