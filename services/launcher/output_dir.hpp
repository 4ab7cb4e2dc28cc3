#pragma once
// The launcher's output directory (--out): created, checked writable, and cleared of an earlier
// run's outputs, before any service starts.
//
// Policy (why: re-running the same command must work — the default directory is the same every
// time — but `--out .` or `--out ~` must never delete a user's files): the directory may hold
// only what bftsmpc writes there:
//   summary.json, comparison.json, record.jsonl, *.png, logs/ (*.log), config/ (*.yaml), and a
//   subdirectory per risk method (compare) holding summary.json, record.jsonl, *.png.
// Those are removed (the earlier run's outputs would otherwise mix with this run's: a stale
// summary.json would survive a run that dies before writing its own). Anything else and the run
// is refused, naming the foreign entries.
//
// Thread-safety: plain functions, no shared state.

#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::launcher {

struct OutputDir {
  std::string path;
  /// Entries (relative names, directories with a trailing '/') of an earlier run, to be removed.
  std::vector<std::string> stale;
};

/// Creates `path` (and parents) if needed, checks that a file can be created in it, and lists
/// the earlier run's entries. `method_names` are the names a per-method subdirectory may have.
/// Errors (each names `--out` and the path): cannot be created (with the OS reason), exists but
/// is not a directory, not writable (with the OS reason), holds foreign entries (lists them).
Result<OutputDir> prepare_output_dir(const std::string& path, const std::vector<std::string>& method_names);

/// Removes the stale entries found by prepare_output_dir. Error: an entry could not be removed.
Status remove_stale_outputs(const OutputDir& dir);

}  // namespace bftsmpc::launcher
