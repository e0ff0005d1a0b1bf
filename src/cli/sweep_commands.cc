// armsim sweep and armsim merge: the command line of experiment/sweep.h (which describes what OUT
// holds).
#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "commands.h"
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/experiment/sweep.h>

namespace armsim {
namespace {

struct SweepCli {
  SweepOptions options;
  SlurmOptions slurm_options;
  bool slurm = false, no_figures = false;
};

struct MergeCli {
  MergeOptions options;
  bool no_figures = false, quiet = false;
};

// What a merge prints, and its exit status: 1 when runs did not complete.
int report_merge(const MergeResult& m, bool quiet) {
  if (!quiet) fmt::print("{}\n", m.summary);
  fmt::print("{} cases x {} controllers: {}/results.csv, {}/report/report.md{}\n", m.cases, m.controllers, m.out, m.out,
             m.figures ? fmt::format(", figures in {}/report/figures/", m.out) : "");
  if (m.complete()) return 0;
  fmt::print(stderr, "armsim: run-time failure: {} runs did not complete (the plant became unstable; results.csv says "
                     "which: complete = false); outputs in {}\n", m.incomplete, m.out);
  return 1;
}

int command_slurm(const SweepCli& c) {
  const SlurmOptions& so = c.slurm_options;
  const SlurmResult r = write_slurm_jobs(c.options, so);
  if (!so.submit) {
    fmt::print("submit: job=$(sbatch --parsable {0}/slurm/sweep.sbatch) && sbatch --dependency=afterany:$job {0}/slurm/merge.sbatch\n", r.out);
    return 0;
  }
  if (!r.failure.empty()) {
    fmt::print(stderr, "armsim: run-time failure: {}\n", r.failure);
    return 1;
  }
  fmt::print("merge job {}{}\n", r.merge_job, so.wait ? fmt::format(" done: {}/results.csv", r.out) : " queued after it");
  return 0;
}

int command_sweep(SweepCli& c) {
  SweepOptions& o = c.options;
  const SlurmOptions& so = c.slurm_options;
  o.figures = !c.no_figures;
  if (c.slurm && !o.shard.empty()) throw InputError("--slurm writes one job per shard: give no --shard");
  if (!c.slurm && (so.submit || so.shards || !so.partition.empty() || !so.time_limit.empty()))
    throw InputError("--submit, --shards, --partition and --time go with --slurm");
  if (so.wait && !so.submit) throw InputError("--wait goes with --submit");
  if (c.slurm) return command_slurm(c);
  const SweepResult r = run_sweep(o);
  if (r.stop_signal) {
    fmt::print(stderr, "armsim: stopped by {}: finished runs are kept in {}; armsim sweep {} --out {} --resume continues\n",
               signal_name(r.stop_signal), o.out, o.spec, o.out);
    return 128 + r.stop_signal;
  }
  if (!r.merged) {
    fmt::print("shard {}/{}: {} cases, {} runs in {}; when every shard is done: armsim merge {}\n", r.shard, r.shards,
               r.cases, r.runs, o.out, o.out);
    return 0;
  }
  return report_merge(*r.merged, o.quiet);
}

int command_merge(MergeCli& c) {
  c.options.figures = !c.no_figures;
  try {
    return report_merge(merge_sweep(c.options), c.quiet);
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {  // runs missing: shards not run yet
    if (interrupt_signal()) throw;
    fmt::print(stderr, "armsim: {}\n", e.what());
    return 1;
  }
}

}  // namespace

void add_sweep_commands(CLI::App& app, CommandActions& actions) {
  auto sc = std::make_shared<SweepCli>();
  SweepOptions& so = sc->options;
  SlurmOptions& slurm = sc->slurm_options;
  CLI::App* sweep = app.add_subcommand(
      "sweep",
      "Run every controller of a sweep spec (models/sweeps/*.toml) on every case of it: a base scene with\n"
      "keys varied over a grid or drawn at random. Writes OUT/cases/NNNNNN/ (each case's exact scene and each\n"
      "run's summary, atomically: --resume continues an interrupted sweep), then OUT/results.csv and\n"
      "OUT/report/ (statistics per controller, metric and swept variable; paired comparisons; figures).\n"
      "Past one machine: --shard I/N runs one slice (then armsim merge OUT), --slurm writes a Slurm job array.");
  sweep->add_option("spec", so.spec, "Sweep spec (TOML; models/sweeps/README.md)")->required();
  sweep->add_option("--out,-o", so.out, "Output directory (new, empty, or this sweep's with --resume / other shards)")->required();
  sweep->add_option("--jobs,-j", so.jobs, "Runs at once (default: one per core; with --slurm: CPUs per array task)")
      ->check(CLI::Range(1, 1024));
  sweep->add_flag("--resume", so.resume, "Skip the runs whose results OUT holds already");
  sweep->add_option("--shard", so.shard, "Run shard I of N (cases I, I+N, ...), e.g. 0/4; then armsim merge OUT");
  sweep->add_flag("--series", so.series, "Also keep each run's time series (OUT/cases/NNNNNN/CONTROLLER/)");
  sweep->add_flag("--slurm", sc->slurm, "Write OUT/slurm/sweep.sbatch (an sbatch --array job, one task per shard) and merge.sbatch");
  sweep->add_option("--shards", slurm.shards, "With --slurm: array tasks (default 8, at most the cases)")->check(CLI::Range(1, 100000));
  sweep->add_option("--partition", slurm.partition, "With --slurm: the partition (#SBATCH --partition)");
  sweep->add_option("--time", slurm.time_limit, "With --slurm: each task's time limit (#SBATCH --time, e.g. 1:00:00)");
  sweep->add_flag("--submit", slurm.submit, "With --slurm: submit the array and the merge (dependency afterany)");
  sweep->add_flag("--wait", slurm.wait, "With --submit: wait until the merge job has ended (its status is armsim's)");
  sweep->add_flag("--quiet,-q", so.quiet, "No progress on stderr");
  sweep->add_flag("--no-figures", sc->no_figures, "Do not draw the report's figures (needs gnuplot)");
  add_plugin_option(sweep);
  actions[sweep] = [sc] { return command_sweep(*sc); };

  auto mc = std::make_shared<MergeCli>();
  CLI::App* merge = app.add_subcommand(
      "merge", "Combine a sweep's cases (all shards) into OUT/results.csv, OUT/timing.csv and OUT/report/;\n"
               "the same bytes as an unsharded sweep. Exit 1 if runs are missing or did not complete.");
  merge->add_option("dir", mc->options.dir, "The sweep's output directory")->required();
  merge->add_flag("--no-figures", mc->no_figures, "Do not draw the report's figures");
  merge->add_flag("--quiet,-q", mc->quiet, "Print only where the outputs are");
  add_plugin_option(merge);
  actions[merge] = [mc] { return command_merge(*mc); };
}

}  // namespace armsim
