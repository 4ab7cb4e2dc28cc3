#pragma once
// Planner settings from YAML: every PlannerConfig field under its own name (docs/planner.md,
// "Settings file"; deploy/config/planner_settings.example.yaml lists every key with its default).
//
// Rules (the project's one strict reader, bftsmpc/common/yaml_reader.hpp):
//  - every key is optional; an absent key keeps the value of `defaults`;
//  - unknown keys, duplicate keys, wrong types and empty / `~` values are errors;
//  - enums by name (size_law, formulation, multistart, degraded_choice, linear_solver, the
//    entries of initial_guesses); q_diag / p_diag (4 numbers), r_diag / s_diag (2 numbers) and
//    lane_centres_m are YAML lists; guess_screening_factor accepts .inf, no other number does;
//  - the resulting config must pass planner::validate(); each of its problems is reported at the
//    line of the offending key ("FILE:LINE: path.key: value 0 must be in [1, 100]"), or at the
//    map's line with "(default)" when the value came from `defaults` (e.g. a cross-key check).
// Every problem is reported at once, one per line.
//
// Thread-safety: plain functions; the reader passed in is not shared.

#include <string>

#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/yaml_reader.hpp"
#include "bftsmpc/planner/config.hpp"

namespace bftsmpc::planner {

/// Reads the planner settings map `key` of the current map of `reader` (e.g. a service config's
/// `planner_settings:` block), starting from `defaults`. The map is the block's own: every key in
/// it must be a planner setting. Every problem is recorded in `reader` (so that reader.finish()
/// reports it with the rest of the file, in the same "FILE:LINE: key.path: message" form) and
/// also returned: the Error holds exactly this block's problems, one per line.
/// Errors: `key` missing or not a map, every problem listed above.
Result<PlannerConfig> read_planner_config(yaml::KeyReader& reader, const std::string& key,
                                          const PlannerConfig& defaults = {});

/// A whole document of planner settings (its top level is the settings map). Errors: malformed
/// YAML, a top level that is not a map, every problem of read_planner_config().
Result<PlannerConfig> parse_planner_config(const std::string& yaml_text, const std::string& file_name,
                                           const PlannerConfig& defaults = {});

/// As parse_planner_config() for the file at `path`. Errors: the file cannot be read, as above.
Result<PlannerConfig> load_planner_config(const std::string& path, const PlannerConfig& defaults = {});

}  // namespace bftsmpc::planner
