// bftsmpc-tool: study belief-function opinions offline (JSON Lines on stdin -> stdout).

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "protocol.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "bftsmpc-tool: belief-function opinions, combination rules, transforms, constraint tightening\n"
      "and the per-method risk mapping of bftsmpc, over JSON Lines.\n\n" +
      bftsmpc::tool::protocol_help()};
  bftsmpc::tool::ProtocolOptions options;
  app.add_option("--precision", options.precision,
                 "significant digits of the numbers in responses (17: exact)")
      ->check(CLI::Range(1, 17))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  std::ios::sync_with_stdio(false);
  std::string line;
  int line_number = 0;
  while (std::getline(std::cin, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::cout << bftsmpc::tool::handle_request(line, line_number, options) << '\n' << std::flush;
  }
  return 0;
}
