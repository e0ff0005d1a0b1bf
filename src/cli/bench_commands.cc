// armsim bench: every controller on every scene, each run in a child process (`armsim run`, the
// same binary), for its metrics, its compute per sample and its peak memory. The memory is why
// runs are processes: threads of one process share one peak resident size, while wait4() gives
// each child's own. A pool of --jobs threads each drives one child at a time.
//
// A child's ru_maxrss also counts its parent's memory at exec (posix_spawn shares the parent's
// memory until then and the kernel keeps the larger figure; fork copies it), so a run started by
// the bench itself, which has loaded every scene, would read at least the bench's own peak. Each
// run is therefore started by a launcher, `armsim bench-child` (hidden): a fresh armsim that loads
// nothing, stays smaller than any run, and writes the run's own ru_maxrss and wall clock to a file.
#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <thread>

#include "commands.h"
#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/parallel.h>
#include <armsim/core/staging.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/text.h>
#include <armsim/report/bench.h>
#include <armsim/report/outputs.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

struct BenchOptions {
  std::vector<std::string> scenes, overrides;
  std::string controllers, out, compare;
  std::optional<double> duration;
  int jobs = 0;
  BenchThresholds thresholds;
  bool quiet = false;
} bo;

// Every registered controller, the open-loop `constant` included: it is the floor of the loop's
// cost and of a run's memory, against which the others are read.
std::string all_controllers() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : controller_registry()) names.push_back(e.name);
  return fmt::format("{}", fmt::join(names, ","));
}

struct BenchScene {
  std::string name, file;  // file: absolute, as the children are given it
};

// The scenes given, else every shipped one; each loaded and checked, and every controller built
// on it (its table, weights and sample time) and dropped, so that bad input fails before any run.
std::vector<BenchScene> bench_scenes(const std::vector<std::string>& controllers) {
  std::vector<std::string> names = bo.scenes;
  if (names.empty()) names = list_scene_files();
  std::vector<BenchScene> scenes;
  std::set<std::string> files, stems;
  for (const std::string& n : names) {
    const Scene scene = load_checked_scene(n, true, bo.overrides);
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

// `git describe` of the clone the binary was built in (a build directory inside it), when the
// binary is inside one and git is installed; empty otherwise (an installed armsim).
std::string source_revision() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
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

// One run: `armsim run` in a child writing DIR (inside the bench's staged directory), its stderr
// in DIR.log (kept when not empty: the scene's warnings, the reason of a failure), reaped with
// its resource use. Throws Interrupted on SIGINT / SIGTERM, the child having been passed the signal.
// The run's figures the launcher leaves in DIR.usage: peak resident KiB and wall seconds.
struct ChildUsage {
  std::vector<std::string> run_args;
  std::string usage_file;
} bc;

// VmHWM of this process (KiB): what a child started now may count as its own peak at most.
long own_peak_kib() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}

int command_bench_child() {
  std::vector<std::string> argv = {"/proc/self/exe"};
  argv.insert(argv.end(), bc.run_args.begin(), bc.run_args.end());
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = spawn_child(argv);  // the bench set our stdin, stdout and stderr: the run's
  const long launcher_kib = own_peak_kib();
  rusage usage{};
  const int status = wait_child(pid, &usage, true);  // a signal is passed on to the run
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Above the launcher's own peak, ru_maxrss is the run's; at or below it, it says nothing (0).
  const long kib = usage.ru_maxrss > launcher_kib ? usage.ru_maxrss : 0;
  write_whole_file(bc.usage_file, fmt::format("{} {}\n", kib, wall));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// One run: `armsim run` (through the launcher) writing DIR inside the bench's staged directory,
// its stderr in DIR.log (kept when not empty: the scene's warnings, the reason of a failure).
// Throws Interrupted on SIGINT / SIGTERM, the run having been passed the signal.
BenchRun bench_one(const BenchScene& scene, const std::string& controller, const std::string& dir, double duration) {
  const std::string log = dir + ".log", usage_file = dir + ".usage";
  std::vector<std::string> argv = {"/proc/self/exe", "bench-child", usage_file, "--", "run", scene.file, "--controller",
                                   controller, "--out", dir, "--quiet"};
  if (duration > 0) argv.insert(argv.end(), {"--duration", fmt::format("{}", duration)});
  for (const std::string& o : bo.overrides) argv.insert(argv.end(), {"--set", o});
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

int command_bench() {
  // Everything checked before any run or output: the old bench, the controllers, the scenes.
  std::optional<Bench> old_bench;
  if (!bo.compare.empty()) {
    check_path_option(bo.compare, "--compare");
    old_bench = read_bench_file(bo.compare);
  }
  const std::vector<std::string> controllers = controller_list(bo.controllers.empty() ? all_controllers() : bo.controllers);
  const double duration = checked_duration(bo.duration);
  const std::vector<BenchScene> scenes = bench_scenes(controllers);
  Bench bench;
  bench.jobs = pool_size(bo.jobs);
  bench.cores = std::thread::hardware_concurrency();
  bench.date = utc_now();
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) == 0) bench.host = host;
  bench.cpu = cpu_model();
  bench.revision = source_revision();
  bench.duration_s = duration;
  bench.overrides = bo.overrides;
  Staged out(bo.out, Staged::Kind::kDirectory);

  const size_t per_scene = controllers.size(), total = scenes.size() * per_scene;
  bench.runs.resize(total);
  std::vector<char> finished(total, 0);
  BatchProgress progress(total, "bench", bo.quiet);
  parallel_for(total, bench.jobs, [&](size_t i) {
    const BenchScene& scene = scenes[i / per_scene];
    const std::string& controller = controllers[i % per_scene];
    try {
      bench.runs[i] = bench_one(scene, controller, fmt::format("{}/runs/{}/{}", out.path(), scene.name, controller), duration);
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
    fmt::print(stderr, "armsim: stopped by {}; runs so far in {} (marked INCOMPLETE)\n", signal_name(sig), bo.out);
    return 128 + sig;
  }
  const std::string table = bench_markdown(bench);
  write_file(out.path() + "/bench.md", table);
  write_file(out.path() + "/bench.json", bench_json(bench).dump(2) + "\n");
  std::string comparison;
  bool regressed = false;
  if (old_bench) {
    const BenchComparison cmp = compare_benches(*old_bench, bench, bo.thresholds);
    comparison = bench_comparison_markdown(cmp, *old_bench, bench, bo.compare);
    write_file(out.path() + "/compare.md", comparison);
    regressed = cmp.regression();
  }
  const bool all_complete = std::all_of(bench.runs.begin(), bench.runs.end(), [](const BenchRun& r) { return r.complete; });
  out.commit("armsim bench", !all_complete);
  fmt::print("{}{}", table, comparison.empty() ? "" : "\n" + comparison);
  if (!all_complete)
    fmt::print(stderr, "armsim: run-time failure: some runs did not complete (bench.md lists them); outputs in {}\n", bo.out);
  if (regressed) fmt::print(stderr, "armsim: regression against {} ({}/compare.md lists it)\n", bo.compare, bo.out);
  return all_complete && !regressed ? 0 : 1;
}

}  // namespace

void add_bench_commands(CLI::App& app, CommandActions& actions) {
  CLI::App* bench = app.add_subcommand(
      "bench",
      "Benchmark every controller on every shipped scene (or the scenes given), in parallel. Each run is a child\n"
      "`armsim run`, measured for its metrics, its compute per controller sample (median, p99, max; and against\n"
      "the sample time), its real-time factor, its peak memory (ru_maxrss of the run's own process) and its wall\n"
      "clock. Writes OUT/bench.json (with the git revision, date, host, cpu, cores), OUT/bench.md and each run in\n"
      "OUT/runs/<scene>/<controller>/ (its stderr beside it as <controller>.log when not empty); interrupted, the\n"
      "runs so far are kept and OUT is marked INCOMPLETE.\n"
      "With --compare OLD.json (an earlier OUT/bench.json; it may be this OUT's own), runs are matched by scene\n"
      "and controller, the changes are printed and written to OUT/compare.md, and a regression makes the exit\n"
      "status 1: a tracking metric (transition time, the errors after reaching) worse by more than --threshold %,\n"
      "or no longer known; the median compute per sample slower by more than --compute-threshold %; a run that no\n"
      "longer completes. Runs in one bench only are listed, not failures.\n"
      "Exit status 1 also when a run fails; 2 for bad input (OLD.json included), before any run.");
  bench->add_option("scenes", bo.scenes, "Scene files or names (default: every shipped scene)");
  bench->add_option("--controllers", bo.controllers, "Comma-separated controller names (default: every registered one)");
  bench->add_option("--out,-o", bo.out, "Output directory")->required();
  bench->add_option("--jobs,-j", bo.jobs,
                    "Runs at once (default: one per core; 1 for the least disturbed compute times)")
      ->check(CLI::Range(1, 1024));
  CLI::Option* compare = bench->add_option("--compare", bo.compare, "An earlier bench.json to check this bench against");
  compare->type_name("OLD.json");
  bench->add_option("--threshold", bo.thresholds.tracking_pct,
                    "With --compare: a tracking metric worse by more than this many per cent is a regression "
                    "(these metrics are deterministic: any change comes from the code or the scene)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6))
      ->needs(compare);
  bench->add_option("--compute-threshold", bo.thresholds.compute_pct,
                    "With --compare: the median compute per sample slower by more than this many per cent is a "
                    "regression (timings are noisy on a shared machine)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6))
      ->needs(compare);
  add_duration_option(bench, bo.duration);
  add_set_option(bench, bo.overrides);
  bench->add_flag("--quiet,-q", bo.quiet, "No progress on stderr");
  add_plugin_option(bench);
  actions[bench] = command_bench;

  // The launcher of one run (see the top of this file); not for the command line.
  CLI::App* child = app.add_subcommand("bench-child", "");
  child->group("");
  child->add_option("usage_file", bc.usage_file)->required();
  child->add_option("run_args", bc.run_args)->required();  // after "--": the run's words, options included
  actions[child] = command_bench_child;
}

}  // namespace armsim
