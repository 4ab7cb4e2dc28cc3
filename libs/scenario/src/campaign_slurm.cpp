#include "bftsmpc/scenario/campaign_slurm.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace bftsmpc::scenario {

namespace {

using nlohmann::json;

constexpr const char* kStateFormat = "bftsmpc-campaign-slurm/1";

/// What DIR/slurm/args.json holds: the campaign as typed and how it was submitted.
struct SlurmState {
  std::string dir;  ///< absolute
  CampaignArgs args;
  SlurmSettings settings;
};

fs::path slurm_dir(const std::string& dir) { return fs::path(dir) / "slurm"; }
fs::path task_dir(const std::string& dir, int k) { return slurm_dir(dir) / ("task-" + std::to_string(k)); }
fs::path task_keys(const std::string& dir, int k) {
  return slurm_dir(dir) / ("task-" + std::to_string(k) + ".keys");
}
fs::path task_output(const std::string& dir, int k) {
  return slurm_dir(dir) / ("task-" + std::to_string(k) + ".out");
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

/// A shell word: the text in single quotes ('\'' for a quote inside).
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

json state_to_json(const SlurmState& s) {
  const auto& a = s.args;
  return {{"format", kStateFormat},
          {"args",
           {{"scenario_files", a.scenario_files},
            {"seeds", a.seeds},
            {"first_seed", a.first_seed},
            {"methods", a.methods},
            {"size_law", a.size_law},
            {"vary_files", a.vary_files}}},
          {"launcher", s.settings.launcher},
          {"workdir", s.settings.workdir},
          {"partition", s.settings.partition},
          {"tasks", s.settings.tasks},
          {"jobs_per_task", s.settings.jobs_per_task}};
}

/// Reads DIR/slurm/args.json. Errors: DIR is not a campaign submitted to Slurm, the file is damaged.
Result<SlurmState> load_state(const std::string& dir) {
  const fs::path p = slurm_dir(dir) / "args.json";
  if (!fs::exists(p)) return make_error(dir + ": not a campaign submitted to Slurm (no " + p.string() + ")");
  const json j = json::parse(read_text(p), nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != kStateFormat)
    return make_error(p.string() + ": not a " + std::string(kStateFormat) + " file");
  try {
    SlurmState s;
    s.dir = fs::absolute(dir).lexically_normal().string();
    const json& a = j.at("args");
    s.args.scenario_files = a.at("scenario_files").get<std::vector<std::string>>();
    s.args.seeds = a.at("seeds").get<std::string>();
    s.args.first_seed = a.at("first_seed").get<std::string>();
    s.args.methods = a.at("methods").get<std::vector<std::string>>();
    s.args.size_law = a.at("size_law").get<std::string>();
    s.args.vary_files = a.at("vary_files").get<std::vector<std::string>>();
    s.settings.launcher = j.at("launcher").get<std::string>();
    s.settings.workdir = j.at("workdir").get<std::string>();
    s.settings.partition = j.at("partition").get<std::string>();
    s.settings.tasks = j.at("tasks").get<int>();
    s.settings.jobs_per_task = j.at("jobs_per_task").get<int>();
    return s;
  } catch (const json::exception& e) {
    return make_error(p.string() + ": " + e.what());
  }
}

/// The campaign of a saved state, read in its working directory (the paths are as typed there),
/// and its plan. The working directory of this process becomes the campaign's.
Result<std::pair<CampaignSpec, CampaignPlan>> open_campaign(const SlurmState& s) {
  std::error_code ec;
  fs::current_path(s.settings.workdir, ec);
  if (ec)
    return make_error(s.settings.workdir +
                      ": cannot enter the campaign's working directory: " + ec.message());
  auto spec = make_campaign_spec(s.args);
  if (!spec) return make_error(spec.error().message);
  auto plan = prepare_campaign(spec.value(), s.dir);
  if (!plan) return make_error(plan.error().message);
  return std::make_pair(spec.value(), plan.value());
}

/// The job id sbatch --parsable printed ("123" or "123;cluster").
Result<std::string> submit(const std::vector<std::string>& argv) {
  const CommandOutput r = run_program(argv);
  std::string id;
  for (char c : r.output) {
    if (c < '0' || c > '9') break;
    id += c;
  }
  if (r.exit_code != 0 || id.empty()) {
    std::string cmd;
    for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
    return make_error(cmd + ": failed (exit " + std::to_string(r.exit_code) + "): " + r.output);
  }
  return id;
}

std::string array_spec(const std::vector<int>& tasks) {
  std::string s;
  for (int k : tasks) s += (s.empty() ? "" : ",") + std::to_string(k);
  return s;
}

/// Waits until job `id` has left the queue (squeue no longer lists it, or no longer knows it),
/// polling every 0.2 s. Returns false when stop_requested() turned true first. Errors: squeue
/// fails otherwise (the controller is down), with its message.
Result<bool> wait_for_job(const std::string& id, const std::function<bool()>& stop_requested) {
  for (;;) {
    const CommandOutput r = run_program({"squeue", "-h", "-j", id, "-o", "%i"});
    if (r.exit_code == 0 && lines_of(r.output).empty()) return true;
    if (r.exit_code != 0 && r.output.find("Invalid job id") != std::string::npos) return true;
    if (r.exit_code != 0)
      return make_error("squeue -j " + id + ": failed (exit " + std::to_string(r.exit_code) +
                        "): " + r.output);
    for (int i = 0; i < 4; ++i) {
      if (stop_requested && stop_requested()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
}

/// Submits `tasks` of the array (and, without wait, the merge job after them); with wait, waits
/// and merges here. Returns the exit code.
int submit_tasks(const std::string& name, const SlurmState& s, const std::vector<int>& tasks, bool wait,
                 const std::function<bool()>& stop_requested, std::ostream& out, std::ostream& err) {
  const std::string sd = slurm_dir(s.dir).string();
  std::vector<std::string> common = {"sbatch", "--parsable", "--chdir=" + s.settings.workdir};
  if (!s.settings.partition.empty()) common.push_back("--partition=" + s.settings.partition);
  std::vector<std::string> array = common;
  for (const std::string& a :
       {"--array=" + array_spec(tasks), std::string("--job-name=bftsmpc-campaign"),
        "--output=" + sd + "/task-%a.out", "--cpus-per-task=" + std::to_string(s.settings.jobs_per_task),
        sd + "/task.sh"})
    array.push_back(a);
  auto id = submit(array);
  if (!id) {
    err << name << ": " << id.error().message << "\n";
    return kCampaignExitFailed;
  }
  std::string merge_id;
  if (!wait) {
    std::vector<std::string> merge = common;
    for (const std::string& a :
         {"--dependency=afterany:" + id.value(), std::string("--job-name=bftsmpc-campaign-merge"),
          "--output=" + sd + "/merge-" + id.value() + ".out", sd + "/merge.sh"})
      merge.push_back(a);
    auto m = submit(merge);
    if (!m) {
      err << name << ": " << m.error().message << "\n";
      return kCampaignExitFailed;
    }
    merge_id = m.value();
  }
  {
    std::ofstream log(slurm_dir(s.dir) / "submissions.jsonl", std::ios::app);
    log << json{{"array_job", id.value()},
                {"tasks", tasks},
                {"merge_job", merge_id.empty() ? json(nullptr) : json(merge_id)}}
               .dump()
        << "\n";
  }
  err << name << ": submitted array job " << id.value() << " (tasks " << array_spec(tasks) << ")";
  if (!wait) {
    err << " and merge job " << merge_id << "; campaign.json when it has run (" << sd << "/merge-"
        << id.value() << ".out), or earlier: bftsmpc campaign merge " << s.dir << "\n";
    return kCampaignExitOk;
  }
  err << "; waiting for it to finish\n";
  const auto left = wait_for_job(id.value(), stop_requested);
  if (!left) {
    err << name << ": " << left.error().message << "; the tasks may still run: bftsmpc campaign merge "
        << s.dir << " when they have\n";
    return kCampaignExitFailed;
  }
  if (!left.value()) {
    err << name << ": interrupted; the tasks stay queued (scancel " << id.value()
        << " to cancel them); bftsmpc campaign merge " << s.dir << " gathers what has run\n";
    return kCampaignExitInterrupted;
  }
  return slurm_merge_command(name, s.dir, out, err);
}

/// A task's runs.jsonl: each complete line with the key of its run.
std::vector<std::pair<std::string, std::string>> task_runs(const fs::path& path) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string text = read_text(path);
  const std::size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  for (const auto& line : lines_of(text.substr(0, complete))) {
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;
    if (auto r = summary_from_json(j)) out.emplace_back(run_key(r.value()), line);
  }
  return out;
}

struct TaskGap {
  int task = 0;
  std::size_t runs = 0, missing = 0;
};

/// Per task, how many of its runs are not among `have`.
std::vector<TaskGap> task_gaps(const SlurmState& s, const std::set<std::string>& have) {
  std::vector<TaskGap> gaps;
  for (int k = 0; k < s.settings.tasks; ++k) {
    TaskGap g{k, 0, 0};
    for (const auto& key : lines_of(read_text(task_keys(s.dir, k)))) {
      ++g.runs;
      g.missing += have.count(key) ? 0 : 1;
    }
    if (g.missing > 0) gaps.push_back(g);
  }
  return gaps;
}

/// Why task K lost runs, from its output: its "run failed" lines (at most three) or its last line.
std::string task_reason(const std::string& dir, int k) {
  const fs::path p = task_output(dir, k);
  if (!fs::exists(p)) return "no output: the task has not run";
  const auto lines = lines_of(read_text(p));
  std::string why;
  int n = 0;
  for (const auto& l : lines)
    if (l.find("run failed: ") != std::string::npos && n++ < 3) why += "\n    " + l;
  if (why.empty()) why = lines.empty() ? std::string(" (empty output)") : "\n    " + lines.back();
  return p.string() + ":" + why;
}

}  // namespace

CommandOutput run_program(const std::vector<std::string>& argv) {
  CommandOutput r;
  if (argv.empty()) return r;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    r.output = std::string("pipe: ") + std::strerror(errno);
    return r;
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    r.output = std::string("fork: ") + std::strerror(errno);
    ::close(fds[0]);
    ::close(fds[1]);
    return r;
  }
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) ::dup2(null, STDIN_FILENO);
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execvp(a[0], a.data());
    const std::string msg = argv[0] + ": cannot run: " + std::strerror(errno) + "\n";
    (void)!::write(STDOUT_FILENO, msg.data(), msg.size());
    ::_exit(127);
  }
  ::close(fds[1]);
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) {
      r.output.append(buf, static_cast<std::size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;
    }
  }
  ::close(fds[0]);
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::vector<std::vector<std::string>> slurm_shares(const CampaignPlan& plan, int tasks) {
  const std::size_t n =
      std::min<std::size_t>(static_cast<std::size_t>(std::max(tasks, 1)), plan.pending.size());
  std::vector<std::vector<std::string>> shares(n);
  for (std::size_t i = 0; i < plan.pending.size(); ++i)
    shares[i % n].push_back(plan.runs[plan.pending[i]].key());
  return shares;
}

int slurm_campaign_command(const std::string& name, const CampaignArgs& args, const CampaignSpec& spec,
                           const std::string& dir, const SlurmSettings& settings, std::ostream& out,
                           std::ostream& err) {
  if (const CommandOutput v = run_program({"sbatch", "--version"}); v.exit_code != 0) {
    err << name << ": --backend slurm: sbatch does not run here (" << v.output.substr(0, v.output.find('\n'))
        << "); install slurm-client and point SLURM_CONF at the cluster\n";
    return kCampaignExitRefused;
  }
  const std::string abs_dir = fs::absolute(dir).lexically_normal().string();
  if (fs::exists(slurm_dir(abs_dir) / "args.json")) {
    err << name << ": " << abs_dir << " already holds a campaign submitted to Slurm; see its state with "
        << "bftsmpc campaign merge " << abs_dir << ", resubmit failed tasks with bftsmpc campaign resubmit "
        << abs_dir << "\n";
    return kCampaignExitRefused;
  }
  auto plan = prepare_campaign(spec, abs_dir);
  if (!plan) {
    err << name << ": " << plan.error().message << "\n";
    return kCampaignExitRefused;
  }
  const auto shares = slurm_shares(plan.value(), settings.tasks);
  err << name << ": " << plan->runs.size() << " runs, " << plan->done.size() << " already in " << abs_dir
      << "/runs.jsonl, " << plan->pending.size() << " to run in " << shares.size() << " Slurm array task"
      << (shares.size() == 1 ? "" : "s") << " of " << settings.jobs_per_task << " worker process"
      << (settings.jobs_per_task == 1 ? "" : "es") << "\n";
  if (shares.empty()) {  // every run is in DIR/runs.jsonl already: nothing to submit
    const json campaign = aggregate_campaign(spec, plan->done);
    if (auto st = write_campaign_file(abs_dir + "/campaign.json", campaign.dump(2) + "\n"); !st) {
      err << name << ": " << st.error().message << "\n";
      return kCampaignExitFailed;
    }
    out << campaign_tables(campaign) << "\nnothing to submit; " << abs_dir << "/campaign.json\n";
    return kCampaignExitOk;
  }
  SlurmState s{abs_dir, args, settings};
  s.settings.tasks = static_cast<int>(shares.size());
  std::error_code ec;
  fs::create_directories(slurm_dir(abs_dir), ec);
  if (ec) {
    err << name << ": " << slurm_dir(abs_dir).string() << ": cannot create: " << ec.message() << "\n";
    return kCampaignExitFailed;
  }
  const std::string head =
      "#!/bin/sh\n# bftsmpc campaign in " + abs_dir + " (docs/campaign.md, \"On a Slurm cluster\")\n";
  const std::string launcher = shell_quote(settings.launcher), qdir = shell_quote(abs_dir);
  std::vector<std::pair<fs::path, std::string>> files = {
      {slurm_dir(abs_dir) / "task.sh",
       head + "exec " + launcher + " campaign task " + qdir + " \"$SLURM_ARRAY_TASK_ID\"\n"},
      {slurm_dir(abs_dir) / "merge.sh", head + "exec " + launcher + " campaign merge " + qdir + "\n"}};
  for (std::size_t k = 0; k < shares.size(); ++k) {
    std::string keys;
    for (const auto& key : shares[k]) keys += key + "\n";
    files.emplace_back(task_keys(abs_dir, static_cast<int>(k)), keys);
  }
  files.emplace_back(slurm_dir(abs_dir) / "args.json",
                     state_to_json(s).dump(2) + "\n");  // last: marks it complete
  for (const auto& [path, text] : files)
    if (auto st = write_campaign_file(path.string(), text); !st) {
      err << name << ": " << st.error().message << "\n";
      return kCampaignExitFailed;
    }
  for (const char* script : {"task.sh", "merge.sh"})
    fs::permissions(slurm_dir(abs_dir) / script,
                    fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                        fs::perms::others_read | fs::perms::others_exec,
                    ec);
  std::vector<int> all(shares.size());
  for (std::size_t k = 0; k < shares.size(); ++k) all[k] = static_cast<int>(k);
  return submit_tasks(name, s, all, settings.wait, settings.stop_requested, out, err);
}

int slurm_task_command(const std::string& name, const std::string& dir, int task, CampaignOptions options,
                       std::ostream& out, std::ostream& err) {
  auto s = load_state(dir);
  if (!s) {
    err << name << ": " << s.error().message << "\n";
    return kCampaignExitRefused;
  }
  if (task < 0 || task >= s->settings.tasks) {
    err << name << ": task '" << task << "': this campaign has tasks 0.." << s->settings.tasks - 1 << "\n";
    return kCampaignExitRefused;
  }
  auto c = open_campaign(s.value());
  if (!c) {
    err << name << ": " << c.error().message << "\n";
    return kCampaignExitRefused;
  }
  const auto& [spec, whole] = c.value();
  const fs::path td = task_dir(s->dir, task);
  std::error_code ec;
  fs::create_directories(td, ec);
  auto done = read_campaign_runs((td / "runs.jsonl").string());
  if (!done) {
    err << name << ": " << done.error().message << "\n";
    return kCampaignExitFailed;
  }
  std::set<std::string> mine, have;
  for (const auto& key : lines_of(read_text(task_keys(s->dir, task)))) mine.insert(key);
  for (const auto& r : done.value()) have.insert(run_key(r));
  CampaignPlan plan;
  plan.runs = whole.runs;
  plan.done = done.value();
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    if (mine.count(plan.runs[i].key()) && !have.count(plan.runs[i].key())) plan.pending.push_back(i);
  options.jobs = s->settings.jobs_per_task;
  err << name << ": task " << task << ": " << mine.size() << " runs, " << mine.size() - plan.pending.size()
      << " already in " << (td / "runs.jsonl").string() << ", " << plan.pending.size() << " to run with "
      << options.jobs << " worker process" << (options.jobs == 1 ? "" : "es") << "\n";
  auto r = run_campaign(spec, plan, td.string(), options);
  if (!r) {
    err << name << ": " << r.error().message << "\n";
    return kCampaignExitFailed;
  }
  for (const auto& f : r->failures) err << name << ": run failed: " << f << "\n";
  out << "task " << task << ": " << r->ran << " runs in " << r->wall_s << " s wall (" << r->failed
      << " failed)\n";
  if (r->interrupted) return kCampaignExitInterrupted;
  return r->failed > 0 ? kCampaignExitFailed : kCampaignExitOk;
}

int slurm_merge_command(const std::string& name, const std::string& dir, std::ostream& out,
                        std::ostream& err) {
  auto s = load_state(dir);
  if (!s) {
    err << name << ": " << s.error().message << "\n";
    return kCampaignExitRefused;
  }
  auto c = open_campaign(s.value());
  if (!c) {
    err << name << ": " << c.error().message << "\n";
    return kCampaignExitRefused;
  }
  const auto& [spec, plan] = c.value();
  std::set<std::string> wanted, have;
  for (const auto& r : plan.runs) wanted.insert(r.key());
  std::vector<RunSummary> all = plan.done;
  for (const auto& r : all) have.insert(run_key(r));
  const fs::path runs_path = fs::path(s->dir) / "runs.jsonl";
  std::ofstream runs(runs_path, std::ios::app | std::ios::binary);
  std::size_t added = 0;
  for (int k = 0; k < s->settings.tasks; ++k)
    for (const auto& [key, line] : task_runs(task_dir(s->dir, k) / "runs.jsonl")) {
      if (!wanted.count(key) || have.count(key)) continue;
      runs << line << "\n";
      have.insert(key);
      all.push_back(summary_from_json(json::parse(line)).value());
      ++added;
    }
  if (!runs.flush()) {
    err << name << ": " << runs_path.string() << ": write failed\n";
    return kCampaignExitFailed;
  }
  const json campaign = aggregate_campaign(spec, all);
  if (auto st = write_campaign_file((fs::path(s->dir) / "campaign.json").string(), campaign.dump(2) + "\n");
      !st) {
    err << name << ": " << st.error().message << "\n";
    return kCampaignExitFailed;
  }
  out << campaign_tables(campaign) << "\n"
      << "merged " << added << " runs from " << s->settings.tasks << " tasks: " << have.size() << " of "
      << plan.runs.size() << " runs in " << runs_path.string() << "; " << s->dir << "/campaign.json\n";
  const auto gaps = task_gaps(s.value(), have);
  if (gaps.empty()) return kCampaignExitOk;
  std::vector<int> failed;
  for (const auto& g : gaps) {
    failed.push_back(g.task);
    err << name << ": task " << g.task << " failed: " << g.missing << " of " << g.runs << " runs missing; "
        << task_reason(s->dir, g.task) << "\n";
  }
  err << name << ": resubmit them alone: bftsmpc campaign resubmit " << s->dir << " --tasks "
      << array_spec(failed) << "\n";
  return kCampaignExitFailed;
}

int slurm_resubmit_command(const std::string& name, const std::string& dir, const std::vector<int>& tasks,
                           bool wait, const std::function<bool()>& stop_requested, std::ostream& out,
                           std::ostream& err) {
  auto s = load_state(dir);
  if (!s) {
    err << name << ": " << s.error().message << "\n";
    return kCampaignExitRefused;
  }
  std::vector<int> chosen = tasks;
  for (int k : chosen)
    if (k < 0 || k >= s->settings.tasks) {
      err << name << ": --tasks '" << k << "': this campaign has tasks 0.." << s->settings.tasks - 1 << "\n";
      return kCampaignExitRefused;
    }
  if (chosen.empty()) {
    auto c = open_campaign(s.value());
    if (!c) {
      err << name << ": " << c.error().message << "\n";
      return kCampaignExitRefused;
    }
    std::set<std::string> have;
    for (const auto& r : c->second.done) have.insert(run_key(r));
    for (int k = 0; k < s->settings.tasks; ++k)
      for (const auto& kv : task_runs(task_dir(s->dir, k) / "runs.jsonl")) have.insert(kv.first);
    for (const auto& g : task_gaps(s.value(), have)) chosen.push_back(g.task);
    if (chosen.empty()) {
      err << name << ": every task of " << s->dir << " has all its runs; nothing to resubmit\n";
      return slurm_merge_command(name, s->dir, out, err);
    }
  }
  return submit_tasks(name, s.value(), chosen, wait, stop_requested, out, err);
}

}  // namespace bftsmpc::scenario
