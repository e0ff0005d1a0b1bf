#include "bench.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <thread>

#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/parallel.h>
#include <armsim/core/staging.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/text.h>
#include <armsim/experiment/inputs.h>
#include <armsim/report/outputs.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

struct BenchScene {
  std::string name, file;  // file: absolute, as the children are given it
};

// The scenes given, else every shipped one; each loaded and checked, and every controller built
// on it (its table, weights and sample time) and dropped, so that bad input fails before any run.
std::vector<BenchScene> bench_scenes(const BenchOptions& o, const std::vector<std::string>& controllers) {
  std::vector<std::string> names = o.scenes;
  if (names.empty()) names = list_scene_files();
  std::vector<BenchScene> scenes;
  std::set<std::string> files, stems;
  for (const std::string& n : names) {
    const Scene scene = load_checked_scene(n, true, o.overrides);
    const std::string file = fs::weakly_canonical(fs::absolute(scene.file)).string();
    if (!files.insert(file).second) continue;  // named twice
    // Runs go to OUT/runs/<scene name>/: two scenes of one name would share it.
    if (!stems.insert(scene.name).second)
      throw InputError(fmt::format("{}: another scene of the bench is also named '{}' (field 'name')", n, scene.name));
    for (const std::string& c : controllers) const SceneStepper built(scene, c);
    scenes.push_back({scene.name, file});
  }
  return scenes;
}

// `git describe` of the clone the armsim binary was built in (a build directory inside it), when the
// binary is inside one and git is installed; empty otherwise (an installed armsim).
std::string source_revision(const std::string& executable) {
  std::error_code ec;
  const fs::path exe = fs::canonical(executable, ec);
  const std::string git = find_executable("git");
  if (ec || git.empty()) return "";
  bool in_clone = false;
  for (fs::path p = exe.parent_path(); !in_clone && p.has_relative_path(); p = p.parent_path())
    in_clone = fs::exists(p / ".git", ec);
  if (!in_clone) return "";
  std::string text;
  const int status = run_child({git, "describe", "--always", "--dirty", "--abbrev=12"}, exe.parent_path().string(), &text);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return "";
  return text.substr(0, text.find('\n'));
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) return line.substr(line.find(':') + 2);
  return "";
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string last_line(const std::string& file) {
  std::ifstream in(file);
  std::string last;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) last = line;
  return last;
}

// VmHWM of this process (KiB): what a child started now may count as its own peak at most.
long own_peak_kib() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}

// One run: `armsim run` (through the launcher) writing DIR inside the bench's staged directory,
// its stderr in DIR.log (kept when not empty: the scene's warnings, the reason of a failure).
// Throws Interrupted on SIGINT / SIGTERM, the run having been passed the signal.
BenchRun bench_one(const BenchOptions& o, const std::string& executable, const BenchScene& scene, const std::string& controller,
                   const std::string& dir, double duration) {
  const std::string log = dir + ".log", usage_file = dir + ".usage";
  std::vector<std::string> argv = {executable, "bench-child", usage_file, "--", "run", scene.file, "--controller",
                                   controller, "--out", dir, "--quiet"};
  if (duration > 0) argv.insert(argv.end(), {"--duration", fmt::format("{}", duration)});
  for (const std::string& s : o.overrides) argv.insert(argv.end(), {"--set", s});
  const std::vector<std::string> plugins = plugin_arguments();
  argv.insert(argv.end(), plugins.begin(), plugins.end());
  fs::create_directories(fs::path(dir).parent_path());
  // Close-on-exec: another thread's child must not inherit them (dup2 onto 0, 1 and 2 clears it).
  const int err = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (err < 0) throw std::runtime_error(fmt::format("{}: cannot create ({})", log, std::strerror(errno)));
  const int null = open("/dev/null", O_RDWR | O_CLOEXEC);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = -1;
  try {
    pid = spawn_child(argv, null, null, err);  // its one-line summary is not needed: summary.json is read
  } catch (...) {
    close(err), close(null);
    throw;
  }
  close(err), close(null);
  const int status = wait_child(pid, nullptr, true);
  BenchRun r;
  const std::string summary = dir + "/summary.json";
  // The run's own account (complete or not) whatever the exit status: a run that became unstable
  // exits 1 with its summary marked incomplete.
  if (fs::exists(summary)) {
    try {
      std::ifstream in(summary);
      r = bench_run_from_summary(nlohmann::json::parse(in));
    } catch (const nlohmann::json::exception& e) {
      r.complete = false;
      r.failure = fmt::format("{}: unreadable ({})", summary, e.what());
    }
  }
  r.scene = scene.name;
  r.controller = controller;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::error_code ec;
  if (std::ifstream in(usage_file); in) {
    long kib = 0;
    double wall = 0;
    if (in >> kib >> wall) r.peak_rss_mib = static_cast<double>(kib) / 1024.0, r.wall_s = wall;  // KiB on Linux
    in.close();
    fs::remove(usage_file, ec);
  }
  const bool exited_ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!exited_ok && (r.complete || r.failure.empty())) {
    r.complete = false;
    const std::string said = last_line(log);
    r.failure = fmt::format("armsim run: {}{}", describe_status(status), said.empty() ? "" : ": " + said);
  }
  if (fs::file_size(log, ec) == 0 && !ec) fs::remove(log, ec);
  return r;
}

std::string progress_line(const BenchRun& r) {
  const auto it = r.metrics.find(kBenchComputeKey);
  const std::string line = fmt::format("{} / {}: compute {:.1f} us median, {:.1f} MiB peak, {:.2f} s", r.scene, r.controller,
                                       it == r.metrics.end() ? NAN : it->second, r.peak_rss_mib, r.wall_s);
  return r.complete ? line : line + " FAILED: " + r.failure;
}

}  // namespace

bool BenchResult::complete() const {
  return stop_signal == 0 && std::all_of(bench.runs.begin(), bench.runs.end(), [](const BenchRun& r) { return r.complete; });
}

int run_bench_child(const std::string& usage_file, const std::vector<std::string>& run_args) {
  std::vector<std::string> argv = {"/proc/self/exe"};
  argv.insert(argv.end(), run_args.begin(), run_args.end());
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = spawn_child(argv);  // the bench set our stdin, stdout and stderr: the run's
  const long launcher_kib = own_peak_kib();
  rusage usage{};
  const int status = wait_child(pid, &usage, true);  // a signal is passed on to the run
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Above the launcher's own peak, ru_maxrss is the run's; at or below it, it says nothing (0).
  const long kib = usage.ru_maxrss > launcher_kib ? usage.ru_maxrss : 0;
  write_whole_file(usage_file, fmt::format("{} {}\n", kib, wall));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

BenchResult run_bench(const BenchOptions& o) {
  // Everything checked before any run or output: the old bench, the controllers, the scenes.
  std::optional<Bench> old_bench;
  if (!o.compare.empty()) {
    check_path_option(o.compare, o.option_prefix + "compare");
    old_bench = read_bench_file(o.compare);
  }
  const std::vector<std::string> controllers = checked_controller_names(
      o.controllers.empty() ? default_controllers(Roster::kBench) : o.controllers, o.option_prefix + "controllers");
  const double duration = optional_duration(o.duration, o.option_prefix + "duration");
  const std::vector<BenchScene> scenes = bench_scenes(o, controllers);
  const std::string executable = o.executable.empty() ? this_program() : o.executable;
  BenchResult result;
  result.out = o.out;
  Bench& bench = result.bench;
  bench.jobs = checked_pool_size(o.jobs, o.option_prefix + "jobs");
  bench.cores = std::thread::hardware_concurrency();
  bench.date = utc_now();
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) == 0) bench.host = host;
  bench.cpu = cpu_model();
  bench.revision = source_revision(executable);
  bench.duration_s = duration;
  bench.overrides = o.overrides;
  Staged out(o.out, Staged::Kind::kDirectory, o.option_prefix + "out");

  const size_t per_scene = controllers.size(), total = scenes.size() * per_scene;
  bench.runs.resize(total);
  std::vector<char> finished(total, 0);
  BatchProgress progress(total, "bench", o.quiet);
  parallel_for(total, bench.jobs, [&](size_t i) {
    const BenchScene& scene = scenes[i / per_scene];
    const std::string& controller = controllers[i % per_scene];
    try {
      bench.runs[i] = bench_one(o, executable, scene, controller, fmt::format("{}/runs/{}/{}", out.path(), scene.name, controller),
                                duration);
    } catch (const Interrupted&) {
      return;  // the pool stops claiming; the batch is marked INCOMPLETE below
    }
    finished[i] = 1;
    progress.done(progress_line(bench.runs[i]));
  });
  if (const int sig = interrupt_signal()) {
    // Like the league: the runs finished so far stay, no table from a partial bench.
    std::string why = fmt::format("stopped by {}; runs not finished:\n", signal_name(sig));
    for (size_t i = 0; i < total; ++i)
      if (!finished[i]) why += fmt::format("  {} / {}\n", scenes[i / per_scene].name, controllers[i % per_scene]);
    write_file(out.path() + "/" + kIncompleteName, why);
    out.commit("armsim bench", true);
    result.stop_signal = sig;
    return result;
  }
  result.table = bench_markdown(bench);
  write_file(out.path() + "/bench.md", result.table);
  write_file(out.path() + "/bench.json", bench_json(bench).dump(2) + "\n");
  if (old_bench) {
    const BenchComparison cmp = compare_benches(*old_bench, bench, o.thresholds);
    result.comparison = bench_comparison_markdown(cmp, *old_bench, bench, o.compare);
    write_file(out.path() + "/compare.md", result.comparison);
    result.regressed = cmp.regression();
  }
  out.commit("armsim bench", !result.complete());
  return result;
}

}  // namespace armsim
