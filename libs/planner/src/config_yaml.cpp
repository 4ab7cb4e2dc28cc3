// Planner settings from YAML. The YAML keys are the PlannerConfig field names; ranges are not
// repeated here: planner::validate() is the one place that knows them, and its problems are
// mapped back to the line of the key they name.

#include "bftsmpc/planner/config_yaml.hpp"

#include <array>
#include <climits>
#include <limits>
#include <vector>

namespace bftsmpc::planner {

namespace {

constexpr double kMax = std::numeric_limits<double>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename Enum, std::size_t N>
std::vector<std::string> names(const std::array<Enum, N>& values) {
  std::vector<std::string> out;
  for (Enum v : values) out.push_back(to_string(v));
  return out;
}

template <typename Enum, std::size_t N>
Enum from_name(const std::array<Enum, N>& values, const std::string& name, Enum fallback) {
  for (Enum v : values)
    if (name == to_string(v)) return v;
  return fallback;  // the reader has recorded the unknown name
}

class Settings {
 public:
  explicit Settings(yaml::KeyReader& r) : r_(r) {}

  void number(const char* key, double& field, double lo = -kMax, double hi = kMax) {
    if (auto v = r_.optional_number(key, lo, hi)) field = *v;
  }
  void integer(const char* key, int& field) {
    if (auto v = r_.optional_integer(key, INT_MIN, INT_MAX)) field = static_cast<int>(*v);
  }
  void boolean(const char* key, bool& field) {
    if (auto v = r_.optional_boolean(key)) field = *v;
  }
  template <typename Enum, std::size_t N>
  void choice(const char* key, Enum& field, const std::array<Enum, N>& values) {
    if (auto v = r_.optional_string(key, names(values))) field = from_name(values, *v, field);
  }
  template <std::size_t N>
  void numbers(const char* key, std::array<double, N>& field) {
    if (!r_.take(key).IsDefined()) return;
    r_.reader().sequence(r_.node(), r_.path(), key, N, N,
                         [&](const YAML::Node& item, const std::string& p, std::size_t i) {
                           const double v = r_.reader().number_node(item, p, -kMax, kMax);
                           if (i < N) field[i] = v;
                         });
  }
  void numbers(const char* key, std::vector<double>& field) {
    if (!r_.take(key).IsDefined()) return;
    std::vector<double> values;
    r_.reader().sequence(r_.node(), r_.path(), key, 0, SIZE_MAX,
                         [&](const YAML::Node& item, const std::string& p, std::size_t) {
                           values.push_back(r_.reader().number_node(item, p, -kMax, kMax));
                         });
    field = values;
  }
  void guesses(const char* key, std::vector<InitialGuess>& field) {
    if (!r_.take(key).IsDefined()) return;
    std::vector<InitialGuess> values;
    const auto valid = names(kInitialGuesses);
    r_.reader().sequence(
        r_.node(), r_.path(), key, 1, SIZE_MAX,
        [&](const YAML::Node& item, const std::string& p, std::size_t) {
          values.push_back(from_name(kInitialGuesses, r_.reader().choice_node(item, p, valid), kInitialGuesses.front()));
        });
    field = values;
  }

 private:
  yaml::KeyReader& r_;
};

// planner::validate() says "planner config: KEY=VALUE REQUIREMENT; KEY=VALUE REQUIREMENT; ...",
// KEY possibly with an index ("q_diag[2]"). Each problem goes to the line of KEY (of its list
// entry) if the file sets it, else to the map's line marked "(default)".
void report_validation(yaml::KeyReader& r, const std::string& message) {
  std::string text = message;
  const std::string prefix = "planner config: ";
  if (text.rfind(prefix, 0) == 0) text = text.substr(prefix.size());
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find("; ", start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    start = end + 2;
    const std::size_t eq = item.find('=');
    const std::size_t space = item.find(' ', eq == std::string::npos ? 0 : eq);
    if (eq == std::string::npos || space == std::string::npos) {
      r.reader().error(r.node(), r.path(), item);  // a format this mapping does not know: as is
      continue;
    }
    const std::string key = item.substr(0, eq);
    const std::string value = item.substr(eq + 1, space - eq - 1);
    const std::string requirement = item.substr(space + 1);
    std::string field = key;
    long index = -1;
    if (const std::size_t bracket = key.find('['); bracket != std::string::npos) {
      field = key.substr(0, bracket);
      index = std::strtol(key.c_str() + bracket + 1, nullptr, 10);
    }
    YAML::Node at;
    YAML::Node n = yaml::Reader::value(r.node(), field, &at);
    if (n.IsDefined() && index >= 0 && n.IsSequence() && static_cast<std::size_t>(index) < n.size())
      at.reset(n[index]);
    if (n.IsDefined())
      r.reader().error(at, yaml::join_path(r.path(), key), "value " + value + " " + requirement);
    else
      r.reader().error(r.node(), yaml::join_path(r.path(), key),
                       "value " + value + " (default) " + requirement);
  }
}

// Reads every key of the current map of `r` into `c`, then validates a block that read cleanly
// (after a type error a field holds a neutral value that would only add a misleading message).
void read_settings(yaml::KeyReader& r, PlannerConfig& c) {
  const std::size_t errors_before = r.reader().errors().size();
  Settings s(r);
  // One line per PlannerConfig field, in the header's order (the test checks that none is left out).
  s.number("sample_time_s", c.sample_time_s);
  s.integer("horizon_steps", c.horizon_steps);
  s.numbers("q_diag", c.q_diag);
  s.numbers("p_diag", c.p_diag);
  s.numbers("r_diag", c.r_diag);
  s.numbers("s_diag", c.s_diag);
  s.number("v_ref_mps", c.v_ref_mps);
  s.number("lane_centre_y_m", c.lane_centre_y_m);
  s.numbers("lane_centres_m", c.lane_centres_m);
  s.number("y_min_m", c.y_min_m);
  s.number("y_max_m", c.y_max_m);
  s.number("vx_min_mps", c.vx_min_mps);
  s.number("vx_max_mps", c.vx_max_mps);
  s.number("vy_min_mps", c.vy_min_mps);
  s.number("vy_max_mps", c.vy_max_mps);
  s.number("ax_min_mps2", c.ax_min_mps2);
  s.number("ax_max_mps2", c.ax_max_mps2);
  s.number("ay_min_mps2", c.ay_min_mps2);
  s.number("ay_max_mps2", c.ay_max_mps2);
  s.number("ev_length_m", c.ev_length_m);
  s.number("ev_width_m", c.ev_width_m);
  s.choice("size_law", c.size_law, kSizeLaws);
  s.number("footprint_enclosing_factor", c.footprint_enclosing_factor);
  s.number("beta_cap", c.beta_cap);
  s.number("beta_min_linearized", c.beta_min_linearized);
  s.boolean("linearized_keep_footprint", c.linearized_keep_footprint);
  s.number("slack_penalty", c.slack_penalty);
  s.number("violation_tolerance", c.violation_tolerance);
  s.boolean("prune_unreachable", c.prune_unreachable);
  s.choice("degraded_choice", c.degraded_choice, kDegradedChoices);
  s.number("contact_margin_m", c.contact_margin_m);
  s.number("contact_sigma", c.contact_sigma);
  s.number("contact_horizon_s", c.contact_horizon_s);
  s.integer("contact_substeps", c.contact_substeps);
  s.number("contact_speed_tie_mps", c.contact_speed_tie_mps);
  s.number("failsafe_margin_m", c.failsafe_margin_m);
  s.number("failsafe_sigma", c.failsafe_sigma);
  s.guesses("initial_guesses", c.initial_guesses);
  s.number("braking_guess_ax_mps2", c.braking_guess_ax_mps2);
  s.number("guess_screening_factor", c.guess_screening_factor, -kInf, kInf);  // .inf: screen nothing
  s.choice("multistart", c.multistart, kMultistarts);
  s.integer("probe_polish_count", c.probe_polish_count);
  s.number("probe_improvement", c.probe_improvement);
  s.number("probe_polish_mu_init", c.probe_polish_mu_init);
  s.choice("formulation", c.formulation, kFormulations);
  s.choice("linear_solver", c.linear_solver, kLinearSolvers);
  s.integer("max_iterations", c.max_iterations);
  s.number("max_cpu_time_s", c.max_cpu_time_s);
  s.number("step_time_budget_s", c.step_time_budget_s);
  s.boolean("deadline_in_solver", c.deadline_in_solver);
  s.number("tolerance", c.tolerance);

  if (r.reader().errors().size() > errors_before) return;
  if (auto st = validate(c); !st.ok()) report_validation(r, st.error().message);
}

// Every problem recorded in `r` since `errors_before`, one per line.
Result<PlannerConfig> result_since(const yaml::Reader& r, std::size_t errors_before, PlannerConfig c) {
  const auto& e = r.errors();
  if (e.size() == errors_before) return c;
  std::string all;
  for (std::size_t i = errors_before; i < e.size(); ++i) all += (all.empty() ? "" : "\n") + e[i];
  return make_error(all);
}

Result<PlannerConfig> read_root(const YAML::Node& root, const std::string& file_name,
                                const PlannerConfig& defaults) {
  yaml::KeyReader r(file_name, root);
  PlannerConfig c = defaults;
  if (r.at_map()) read_settings(r, c);
  if (auto st = r.finish(); !st.ok()) return st.error();
  return c;
}

}  // namespace

Result<PlannerConfig> read_planner_config(yaml::KeyReader& r, const std::string& key,
                                          const PlannerConfig& defaults) {
  const std::size_t errors_before = r.reader().errors().size();
  PlannerConfig c = defaults;
  r.push(key);
  if (r.at_map()) read_settings(r, c);
  r.pop();
  return result_since(r.reader(), errors_before, c);
}

Result<PlannerConfig> parse_planner_config(const std::string& yaml_text, const std::string& file_name,
                                           const PlannerConfig& defaults) {
  auto root = yaml::parse(yaml_text, file_name);
  if (!root) return root.error();
  return read_root(root.value(), file_name, defaults);
}

Result<PlannerConfig> load_planner_config(const std::string& path, const PlannerConfig& defaults) {
  auto root = yaml::load_file(path, "planner settings file");
  if (!root) return root.error();
  return read_root(root.value(), path, defaults);
}

}  // namespace bftsmpc::planner
