#include "output_dir.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace fs = std::filesystem;

namespace bftsmpc::launcher {

namespace {

bool has_ext(const fs::path& p, const char* ext) { return p.extension() == ext; }

/// True if every entry of `dir` is a regular file accepted by `ok_file` (no subdirectories).
bool only_files(const fs::path& dir, bool (*ok_file)(const fs::path&)) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec) || !ok_file(it->path())) return false;
  }
  return !ec;
}

bool player_output(const fs::path& p) {
  const std::string n = p.filename().string();
  return n == "summary.json" || n == "record.jsonl" || has_ext(p, ".png");
}
bool log_file(const fs::path& p) { return has_ext(p, ".log"); }
bool config_file(const fs::path& p) { return has_ext(p, ".yaml"); }

std::string quoted(const std::string& path) { return "'" + path + "'"; }

}  // namespace

Result<OutputDir> prepare_output_dir(const std::string& path, const std::vector<std::string>& method_names) {
  const std::string where = "--out " + quoted(path);
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) return make_error(where + ": cannot create the directory: " + ec.message());
  if (!fs::is_directory(path, ec)) return make_error(where + ": exists and is not a directory");

  // Writable: really create (and remove) a file; permission bits alone miss read-only mounts.
  const std::string probe = (fs::path(path) / (".bftsmpc-write-test-" + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return make_error(where + ": not writable: " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());

  OutputDir out;
  out.path = path;
  std::vector<std::string> foreign;
  for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    const bool is_dir = it->is_directory(ec) && !it->is_symlink(ec);
    const bool is_file = it->is_regular_file(ec) && !it->is_symlink(ec);
    bool ours = false;
    if (is_file) {
      ours = name == "summary.json" || name == "comparison.json" || name == "record.jsonl" || has_ext(p, ".png");
    } else if (is_dir) {
      if (name == "logs")
        ours = only_files(p, log_file);
      else if (name == "config")
        ours = only_files(p, config_file);
      else if (std::find(method_names.begin(), method_names.end(), name) != method_names.end())
        ours = only_files(p, player_output);
    }
    if (ours)
      out.stale.push_back(is_dir ? name + "/" : name);
    else
      foreign.push_back(is_dir ? name + "/" : name);
  }
  if (ec) return make_error(where + ": cannot list the directory: " + ec.message());
  if (!foreign.empty()) {
    std::sort(foreign.begin(), foreign.end());
    std::string list;
    for (std::size_t i = 0; i < foreign.size() && i < 5; ++i) list += (i ? ", " : "") + foreign[i];
    if (foreign.size() > 5) list += ", ... (" + std::to_string(foreign.size()) + " in all)";
    return make_error(where + " holds entries that are not outputs of bftsmpc (" + list +
                      "); give a new or empty directory, or remove them");
  }
  std::sort(out.stale.begin(), out.stale.end());
  return out;
}

Status remove_stale_outputs(const OutputDir& dir) {
  for (const auto& entry : dir.stale) {
    std::error_code ec;
    const fs::path p = fs::path(dir.path) / (entry.back() == '/' ? entry.substr(0, entry.size() - 1) : entry);
    fs::remove_all(p, ec);
    if (ec) return make_error("cannot remove " + p.string() + ": " + ec.message());
  }
  return Ok{};
}

}  // namespace bftsmpc::launcher
