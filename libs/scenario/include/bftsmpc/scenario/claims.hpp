#pragma once
// The paper's qualitative outcomes (section IV, docs/maths.md §6) as checks on run summaries, shared by
// the end-to-end tests and the robustness sweep of bftsmpc-sim.
//
// Highway (scenario name "highway"):
//   ip_safe / ct_safe           inverse_plausibility / tightening: no collision, no safety violation
//   all_slower                  all's mean speed <= 0.95 × min(IP's, CT's)
//   all_costlier                J_all > max(J_IP, J_CT)
//   most_likely_violates_tp2    most_likely violates the nominal safety ellipse of TP2
//   (reported, not asserted by the issue) ip_overtakes_tp1, ct_overtakes_tp1, all_never_overtakes_tp1,
//   ip_cheaper_than_ct
// Intersection ("intersection"):
//   ip_cheapest / ct_cheapest   J of IP / CT below each of most_likely, all, probability
//   (reported) all_never_passes_tp1, most_likely_stops (min speed < 0.5 m/s), new_methods_safe
// Thread-safety: pure functions.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "bftsmpc/scenario/runner.hpp"

namespace bftsmpc::scenario {

struct ClaimResult {
  std::string name;
  bool asserted_by_issue = false;  ///< part of the issue's "Done when"
  bool holds = false;
  std::string detail;              ///< the numbers behind the verdict
  /// The signed difference that decides a claim about costs or speeds (holds iff margin > 0),
  /// e.g. J_ct − J_ip for ip_cheaper_than_ct; NaN for claims about counts (safety, overtaking).
  double margin = std::numeric_limits<double>::quiet_NaN();
  std::string margin_text;         ///< what margin is, e.g. "J_ct − J_ip"; empty with a NaN margin
};

/// Claims for the scenario `scenario_name` from one run per method (keyed by method name).
/// Unknown scenario names or missing methods give an empty list.
std::vector<ClaimResult> evaluate_claims(const std::string& scenario_name,
                                         const std::map<std::string, RunSummary>& by_method);

}  // namespace bftsmpc::scenario
