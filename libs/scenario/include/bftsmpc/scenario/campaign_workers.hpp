#pragma once
// Worker processes for a campaign. Ipopt is not thread-safe, so runs go in parallel in separate
// processes: `jobs` copies of a worker program (`bftsmpc-sim worker`), each fed one request line on
// its stdin at a time and answering with one line on its stdout (docs/campaign.md, "Workers").
// A worker that dies is reported as a failed request and replaced.
// Thread-safety: run_with_workers is a blocking call for one thread; it forks.

#include <functional>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::scenario {

struct WorkerOutcome {
  std::size_t request = 0;  ///< index into the request list
  bool ok = false;          ///< false: the worker died before answering (`line` says how)
  std::string line;         ///< the worker's answer line (without the newline)
};

/// Runs every request line through `jobs` workers started as `argv` (argv[0] a path). `on_outcome`
/// is called on this thread in completion order. `stop_requested` is polled at least every 200 ms;
/// when it returns true the workers are killed and the call returns. Workers get the default
/// signal mask and die with this process (PR_SET_PDEATHSIG). Errors: a worker cannot be started
/// (fork/exec failure, named). Returns the number of requests answered.
Result<std::size_t> run_with_workers(const std::vector<std::string>& argv, int jobs,
                                     const std::vector<std::string>& requests,
                                     const std::function<void(const WorkerOutcome&)>& on_outcome,
                                     const std::function<bool()>& stop_requested);

}  // namespace bftsmpc::scenario
