#pragma once
// The cluster backend of a campaign: the pending runs go to a Slurm job array (`sbatch --array`),
// each array task runs its share with the same worker code as the local backend
// (run_campaign, one worker process per requested CPU) into its own directory, and a merge step
// gathers the tasks' runs into DIR/runs.jsonl and writes the same campaign.json as a local
// campaign (docs/campaign.md, "On a Slurm cluster").
//
//   DIR/slurm/args.json        the campaign's arguments and the submission settings
//   DIR/slurm/task-K.keys      the run keys of array task K, one per line
//   DIR/slurm/task-K/          task K's campaign directory (runs.jsonl, campaign.json)
//   DIR/slurm/task-K.out       task K's output (Slurm's --output)
//   DIR/slurm/task.sh, merge.sh the batch scripts
//   DIR/slurm/submissions.jsonl one line per submission: array job id, tasks, merge job id
// Thread-safety: every function blocks one thread; the task and merge steps fork workers.

#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/campaign.hpp"

namespace bftsmpc::scenario {

inline constexpr int kSlurmMaxTasks = 1000;  ///< Slurm's default MaxArraySize is 1001 (indices 0..1000)

struct SlurmSettings {
  std::string launcher;   ///< absolute path of the bftsmpc program the tasks run
  std::string workdir;    ///< the directory the tasks run in (where the command was typed)
  std::string partition;  ///< empty: the cluster's default partition
  int tasks = 10;         ///< array tasks (at most the number of pending runs)
  int jobs_per_task = 1;  ///< worker processes per task (= --cpus-per-task)
  bool wait = false;      ///< wait for the array, then merge here instead of by a dependent job
  std::function<bool()> stop_requested = [] { return false; };  ///< polled while waiting (then exit 130)
};

/// The outcome of running a program to completion: its exit code (−1: it could not be run or
/// was killed) and everything it printed on stdout and stderr.
struct CommandOutput {
  int exit_code = -1;
  std::string output;
};

/// Runs argv (argv[0] looked up in PATH) with the environment of this process, to completion.
CommandOutput run_program(const std::vector<std::string>& argv);

/// Splits the pending runs of `plan` into at most `tasks` shares of nearly equal size (run i of
/// the pending list to share i mod tasks, so every share mixes scenarios and methods).
std::vector<std::vector<std::string>> slurm_shares(const CampaignPlan& plan, int tasks);

/// The command `bftsmpc campaign ... --backend slurm`: prepares DIR as a local campaign does,
/// writes the shares and batch scripts, submits the array and (without settings.wait) a merge job
/// depending on it. With settings.wait it waits for the array to leave the queue and merges here,
/// returning the merge's exit code. Exit codes as campaign_command; 2 also when sbatch is missing.
int slurm_campaign_command(const std::string& name, const CampaignArgs& args, const CampaignSpec& spec,
                           const std::string& dir, const SlurmSettings& settings, std::ostream& out,
                           std::ostream& err);

/// `bftsmpc campaign task DIR K`: runs array task K's share into DIR/slurm/task-K/ (resuming what
/// that directory already holds). Exit codes as campaign_command.
int slurm_task_command(const std::string& name, const std::string& dir, int task, CampaignOptions options,
                       std::ostream& out, std::ostream& err);

/// `bftsmpc campaign merge DIR`: appends every task's runs not yet in DIR/runs.jsonl to it,
/// writes DIR/campaign.json and prints the tables; lists each task with missing runs
/// ("task 3 failed: 2 of 10 runs missing; ...") and the command that resubmits them.
/// Exit codes: 0 every run of the campaign is in runs.jsonl, 1 runs are missing, 2 DIR is not a
/// cluster campaign.
int slurm_merge_command(const std::string& name, const std::string& dir, std::ostream& out,
                        std::ostream& err);

/// `bftsmpc campaign resubmit DIR [--tasks K,...] [--wait]`: submits the given tasks (default:
/// every task with missing runs) again as one array, and a merge (or waits and merges).
int slurm_resubmit_command(const std::string& name, const std::string& dir, const std::vector<int>& tasks,
                           bool wait, const std::function<bool()>& stop_requested, std::ostream& out,
                           std::ostream& err);

}  // namespace bftsmpc::scenario
