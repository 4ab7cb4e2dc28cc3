#pragma once
// The JSON Lines protocol of bftsmpc-tool (see docs/belief.md): one request object per line in,
// one response object per line out, in the same order.
//
// Thread-safety: handle_request is a pure function.

#include <string>
#include <string_view>

namespace bftsmpc::tool {

struct ProtocolOptions {
  /// Significant digits of every number in a response (1..17; 17 round-trips doubles exactly).
  int precision = 6;
};

/// The response line (without the newline) for one request line. Never throws for bad input:
/// malformed JSON, unknown ops or keys, wrong types and invalid masses all give
/// {"ok":false,"error":"..."}. `line_number` (1-based) is quoted in parse errors.
std::string handle_request(std::string_view line, int line_number, const ProtocolOptions& options);

/// The protocol description printed by --help.
std::string protocol_help();

}  // namespace bftsmpc::tool
