#pragma once
// `bftsmpc record` and `bftsmpc replay` (docs/record.md): the subcommands the launcher registers.
//
//   bftsmpc record --domain D --out FILE.db [--transport T] [--duration S] [--topics a,b]
//   bftsmpc replay FILE.db --domain D [--rate R] [--topics a,b] [--wait-readers N] [--transport T]
//   bftsmpc replay FILE.db --into planner --domain D [--step-timeout S] [--transport T]
//
// Exit codes: 0 done (record: also after SIGINT/SIGTERM, which is how a recording ends), 1 a
// DDS or file failure, 2 bad command line, 130 replay interrupted.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/service/runtime.hpp"

namespace bftsmpc::record {

struct RecordOptions {
  int domain = -1;
  std::string out;
  std::string transport;
  double duration_s = 0;  ///< 0 = until SIGINT/SIGTERM
  std::vector<std::string> topics;
};

struct ReplayOptions {
  std::string file;
  int domain = -1;
  std::string transport;
  double rate = 1.0;
  std::vector<std::string> topics;
  int wait_readers = 0;
  std::string into;  ///< "" or "planner"
  double step_timeout_s = 60;
};

int run_record(const RecordOptions& o, service::ShutdownWatcher& shutdown);
int run_replay(const ReplayOptions& o, service::ShutdownWatcher& shutdown);

/// The two subcommands, added to the launcher's CLI.
class Commands {
 public:
  explicit Commands(CLI::App& app);
  /// The exit code of the selected subcommand, or nothing if neither was selected.
  std::optional<int> dispatch(service::ShutdownWatcher& shutdown) const;

 private:
  RecordOptions record_;
  ReplayOptions replay_;
  CLI::App* record_cmd_ = nullptr;
  CLI::App* replay_cmd_ = nullptr;
};

}  // namespace bftsmpc::record
