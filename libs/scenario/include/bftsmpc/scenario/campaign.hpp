#pragma once
// Campaigns: every (scenario, size law, seed, method) run of a set, in parallel worker processes,
// resumable, and their statistics (docs/campaign.md: the directory layout, every key of
// campaign.json with its unit and how each interval is computed).
//
//   DIR/manifest.json   what the campaign is (scenarios with their content hashes, vary files,
//                       seeds, methods, size laws); a different campaign in DIR is refused
//   DIR/runs.jsonl      one run summary (runner.hpp to_json) per finished run, appended, flushed
//   DIR/scenarios/      the varied scenario file per (scenario, seed) when a vary file is given
//   DIR/campaign.json   the statistics (aggregate_campaign)
// Thread-safety: run_campaign blocks one thread and forks workers; the rest are pure functions.

#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/campaign_vary.hpp"
#include "bftsmpc/scenario/runner.hpp"

namespace bftsmpc::scenario {

struct CampaignScenario {
  std::string name;   ///< the scenario's `name:` (the runs' "scenario")
  std::string path;   ///< its file
  std::string text;   ///< the file's content
  std::optional<VarySpec> vary;
  std::string vary_text;  ///< the vary file's content (empty without one)
  std::vector<SizeLaw> size_laws;
};

struct CampaignSpec {
  std::vector<CampaignScenario> scenarios;
  std::uint64_t first_seed = 1;
  int seeds = 1;  ///< seeds first_seed .. first_seed + seeds − 1
  std::vector<belief::RiskMethod> methods;
};

struct CampaignOptions;

/// A campaign's command line as typed (bftsmpc campaign, bftsmpc-sim robustness).
struct CampaignArgs {
  std::vector<std::string> scenario_files;  ///< resolved paths, one per scenario
  std::string seeds = "1";                  ///< the number of seeds, 1..100000
  std::string first_seed = "1";             ///< 0..2^63−1
  std::vector<std::string> methods;         ///< empty: all five
  std::string size_law;                     ///< empty: each scenario's; a law; or "both"
  std::vector<std::string> vary_files;      ///< each names the scenario it applies to
};

/// Validates every argument and reads the files; every problem at once, one per line, each naming
/// the value (e.g. "--seeds '0': expected a whole number in 1..100000"). Errors: a bad number, an
/// unknown method or size law, a duplicate, a scenario or vary file the strict loaders reject, a
/// vary file for a scenario not in the campaign or two for one scenario, two scenarios of one name.
Result<CampaignSpec> make_campaign_spec(const CampaignArgs& args);

/// Exit codes of a campaign command (docs/campaign.md).
inline constexpr int kCampaignExitOk = 0;           ///< every run finished
inline constexpr int kCampaignExitFailed = 1;       ///< a run failed (re-running retries it), or an I/O error
inline constexpr int kCampaignExitRefused = 2;      ///< bad input or a different campaign in DIR: nothing ran
inline constexpr int kCampaignExitInterrupted = 130;

/// The whole command: prepare DIR, run, write campaign.json, print the tables on `out` and the
/// progress and problems on `err`; returns one of the exit codes above. `name` prefixes messages.
int campaign_command(const std::string& name, const CampaignSpec& spec, const std::string& dir,
                     const CampaignOptions& options, std::ostream& out, std::ostream& err);

/// One run of a campaign and the scenario file its worker loads.
struct CampaignRun {
  std::string scenario;
  SizeLaw size_law = SizeLaw::confidence_region;
  std::uint64_t seed = 0;
  belief::RiskMethod method = belief::RiskMethod::inverse_plausibility;
  std::string scenario_file;
  /// "scenario/size_law/seed/method", the identity of a run in runs.jsonl.
  std::string key() const;
  /// The worker's request line (docs/campaign.md, "Workers").
  nlohmann::json request() const;
};

/// The identity key() of a run summary.
std::string run_key(const RunSummary& s);

/// The manifest of a campaign (what manifest.json holds).
nlohmann::json campaign_manifest(const CampaignSpec& spec);

struct CampaignPlan {
  std::vector<CampaignRun> runs;     ///< every run, in campaign order
  std::vector<std::size_t> pending;  ///< indices of the runs not yet in runs.jsonl
  std::vector<RunSummary> done;      ///< the runs already in runs.jsonl
};

/// Creates or re-opens DIR for `spec`: writes manifest.json (or checks it: a different campaign
/// is refused, naming the first differing field), writes the varied scenario files and checks each
/// with the strict scenario loader, reads runs.jsonl (a torn last line, from a killed campaign, is
/// cut off). Errors (all refuse the campaign before a run starts): DIR unusable, DIR holds other
/// files but no manifest, a different campaign, a vary key that does not resolve, a varied
/// scenario the loader rejects (names the seed), an unreadable runs.jsonl line.
Result<CampaignPlan> prepare_campaign(const CampaignSpec& spec, const std::string& dir);

/// campaign.json from the runs (any order; runs of other campaigns are ignored).
nlohmann::json aggregate_campaign(const CampaignSpec& spec, const std::vector<RunSummary>& runs);

/// The results as a Markdown table per scenario (for the terminal and the docs).
std::string campaign_tables(const nlohmann::json& campaign);

struct CampaignOptions {
  int jobs = 2;
  std::vector<std::string> worker_argv;  ///< the worker program and its arguments
  std::function<bool()> stop_requested = [] { return false; };
  std::ostream* progress = nullptr;      ///< progress output (null: none)
  bool progress_bar = false;             ///< a \r-updated bar (a terminal) instead of plain lines
};

struct CampaignOutcome {
  std::size_t runs = 0;       ///< in the campaign
  std::size_t resumed = 0;    ///< already in runs.jsonl at the start
  std::size_t ran = 0;        ///< finished now
  std::size_t failed = 0;     ///< failed now (not in runs.jsonl; a re-run retries them)
  bool interrupted = false;
  std::vector<std::string> failures;  ///< "key: reason"
  nlohmann::json campaign;    ///< what campaign.json holds
  double wall_s = 0.0;
};

/// Runs the pending runs of `plan` with workers, appending each finished run to DIR/runs.jsonl,
/// then writes DIR/campaign.json over every finished run. Errors: a worker cannot be started,
/// runs.jsonl or campaign.json cannot be written.
Result<CampaignOutcome> run_campaign(const CampaignSpec& spec, const CampaignPlan& plan, const std::string& dir,
                                     const CampaignOptions& options);

/// Answers worker requests (request() lines) from `in` on `out` until end of input: each answer is
/// the run's to_json line, or {"error": message}. Returns 0. (`bftsmpc-sim worker`.)
int serve_worker_requests(std::istream& in, std::ostream& out);

/// The run summaries of a runs.jsonl file (none if it does not exist); a torn last line is cut
/// off the file. Errors: a line that is not a run summary (FILE:LINE), the file cannot be cut.
Result<std::vector<RunSummary>> read_campaign_runs(const std::string& path);

/// Writes `text` to `path` atomically (a temporary file renamed over it). Errors name the path.
Status write_campaign_file(const std::string& path, const std::string& text);

}  // namespace bftsmpc::scenario
