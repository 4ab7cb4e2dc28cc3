#pragma once
// Where the built-in scenarios and the plotting script are, for the scenario service and the
// launcher. Search order (first hit wins):
//   scenarios: an existing path as given; then NAME.yaml in $BFTSMPC_SCENARIOS_DIR,
//              <exe dir>/../../scenarios (build tree), <exe dir>/../share/bftsmpc/scenarios
//              (install), and the source tree the binary was built from.
//   plot script: $BFTSMPC_PLOT_SCRIPT, <exe dir>/../../plots/plot_run.py, the source tree's.

#include <string>
#include <vector>

#include "bftsmpc/common/result.hpp"

namespace bftsmpc::service {

/// Directory of the running executable (/proc/self/exe), empty if unknown.
std::string executable_dir();

/// The directories searched for built-in scenarios, in order.
std::vector<std::string> scenario_search_dirs();

/// Absolute path of a scenario given by path or built-in name. Error: neither an existing file
/// nor a built-in name (lists the directories searched and the names found there).
Result<std::string> resolve_scenario(const std::string& name_or_path);

/// Absolute path of plots/plot_run.py, empty if not found.
std::string find_plot_script();

/// Runs /usr/bin/python3 plot_run.py --out OUT RUN_DIRS...; Error: script missing or failed.
Status make_plots(const std::vector<std::string>& run_dirs, const std::string& out_dir);

}  // namespace bftsmpc::service
