#include "bftsmpc/service/paths.hpp"

#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;

namespace bftsmpc::service {

std::string executable_dir() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return p.parent_path().string();
}

std::vector<std::string> scenario_search_dirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("BFTSMPC_SCENARIOS_DIR"); env && *env) dirs.emplace_back(env);
  const std::string exe = executable_dir();
  if (!exe.empty()) {
    dirs.push_back((fs::path(exe) / ".." / ".." / "scenarios").lexically_normal().string());
    dirs.push_back((fs::path(exe) / ".." / "share" / "bftsmpc" / "scenarios").lexically_normal().string());
  }
#ifdef BFTSMPC_SOURCE_DIR
  dirs.push_back(std::string(BFTSMPC_SOURCE_DIR) + "/scenarios");
#endif
  return dirs;
}

Result<std::string> resolve_scenario(const std::string& arg) {
  std::error_code ec;
  if (fs::is_regular_file(arg, ec)) return fs::absolute(arg).lexically_normal().string();
  std::string searched, names;
  for (const auto& d : scenario_search_dirs()) {
    fs::path p = fs::path(d) / (arg + ".yaml");
    if (fs::is_regular_file(p, ec)) return fs::absolute(p).lexically_normal().string();
    searched += (searched.empty() ? "" : ", ") + d;
    if (fs::is_directory(d, ec))
      for (const auto& e : fs::directory_iterator(d, ec))
        if (e.path().extension() == ".yaml") {
          const std::string n = e.path().stem().string();
          if (names.find(n) == std::string::npos) names += (names.empty() ? "" : ", ") + n;
        }
  }
  return make_error("scenario '" + arg + "' is neither a file nor a built-in scenario (built-in: " +
                    (names.empty() ? "none found" : names) + "; searched " + searched + ")");
}

std::string find_plot_script() {
  std::error_code ec;
  if (const char* env = std::getenv("BFTSMPC_PLOT_SCRIPT"); env && *env && fs::is_regular_file(env, ec)) return env;
  const std::string exe = executable_dir();
  if (!exe.empty()) {
    fs::path p = (fs::path(exe) / ".." / ".." / "plots" / "plot_run.py").lexically_normal();
    if (fs::is_regular_file(p, ec)) return p.string();
  }
#ifdef BFTSMPC_SOURCE_DIR
  fs::path p = fs::path(BFTSMPC_SOURCE_DIR) / "plots" / "plot_run.py";
  if (fs::is_regular_file(p, ec)) return p.string();
#endif
  return {};
}

Status make_plots(const std::vector<std::string>& run_dirs, const std::string& out_dir) {
  const std::string script = find_plot_script();
  if (script.empty()) return make_error("plots skipped: plots/plot_run.py not found (set $BFTSMPC_PLOT_SCRIPT)");
  std::string cmd = "/usr/bin/python3 '" + script + "' --out '" + out_dir + "'";
  for (const auto& d : run_dirs) cmd += " '" + d + "'";
  cmd += " > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return make_error("plotting failed: " + cmd);
  return Ok{};
}

}  // namespace bftsmpc::service
