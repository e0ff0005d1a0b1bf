// armsim bench: the command line of experiment/bench.h (which says why each run is a process).
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include <armsim/core/interrupt.h>
#include <armsim/experiment/bench.h>

namespace armsim {
namespace {

struct BenchCli {
  BenchOptions options;
  std::string controllers;
};

int command_bench(BenchCli& c) {
  BenchOptions& o = c.options;
  if (!c.controllers.empty()) o.controllers = controller_list(c.controllers);
  const BenchResult r = run_bench(o);
  if (r.stop_signal) {
    fmt::print(stderr, "armsim: stopped by {}; runs so far in {} (marked INCOMPLETE)\n", signal_name(r.stop_signal), o.out);
    return 128 + r.stop_signal;
  }
  fmt::print("{}{}", r.table, r.comparison.empty() ? "" : "\n" + r.comparison);
  if (!r.complete())
    fmt::print(stderr, "armsim: run-time failure: some runs did not complete (bench.md lists them); outputs in {}\n", o.out);
  if (r.regressed) fmt::print(stderr, "armsim: regression against {} ({}/compare.md lists it)\n", o.compare, o.out);
  return r.complete() && !r.regressed ? 0 : 1;
}

struct BenchChildCli {
  std::string usage_file;
  std::vector<std::string> run_args;
};

}  // namespace

void add_bench_commands(CLI::App& app, CommandActions& actions) {
  auto bc = std::make_shared<BenchCli>();
  BenchOptions& bo = bc->options;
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
      "or no longer known; the median compute per sample slower by more than --compute-threshold %; a run that\n"
      "kept the speed limit and no longer does (fastest joint above 1.05 x limit); a run that no longer completes.\n"
      "Runs in one bench only are listed, not failures.\n"
      "Exit status 1 also when a run fails; 2 for bad input (OLD.json included), before any run.");
  bench->add_option("scenes", bo.scenes, "Scene files or names (default: every shipped scene)");
  bench->add_option("--controllers", bc->controllers, "Comma-separated controller names (default: every registered one, the open-loop `constant` included)");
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
  bench->add_option("--compute-floor", bo.thresholds.compute_floor_us,
                    "With --compare: ... and slower by more than this many microseconds (below it, a change is "
                    "timer and scheduler noise)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6))
      ->needs(compare);
  add_duration_option(bench, bo.duration);
  add_set_option(bench, bo.overrides);
  bench->add_flag("--quiet,-q", bo.quiet, "No progress on stderr");
  add_plugin_option(bench);
  actions[bench] = [bc] { return command_bench(*bc); };

  // The launcher of one run (experiment/bench.h); not for the command line.
  auto cc = std::make_shared<BenchChildCli>();
  CLI::App* child = app.add_subcommand("bench-child", "");
  child->group("");
  child->add_option("usage_file", cc->usage_file)->required();
  child->add_option("run_args", cc->run_args)->required();  // after "--": the run's words, options included
  actions[child] = [cc] { return run_bench_child(cc->usage_file, cc->run_args); };
}

}  // namespace armsim
