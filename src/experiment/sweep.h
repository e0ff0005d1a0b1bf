// sweep and merge: every controller of a sweep spec on every case of it, in parallel on one
// machine, as one shard of many (the cases whose index is I modulo N), or as a Slurm job array.
// Each run's summary is written atomically as soon as it ends, so an interrupted sweep resumes
// where it stopped; merge builds one table and report from all the cases, the same bytes however
// the cases were split. What `armsim sweep` / `armsim merge` and armsim.sweep() / armsim.merge()
// call.
//
// OUT/sweep.toml      the spec as given (a copy)
// OUT/sweep.json      what merge needs: the base scene, controllers, swept keys, case count
// OUT/cases/NNNNNN/   scene.toml (the case's exact scene: `armsim run` reruns it alone), case.json
//                     (its index, values and --set assignments), CONTROLLER.json (summary.json)
//                     and, with series, CONTROLLER/ (what `armsim run` writes)
// OUT/results.csv     one row per case and controller: the swept values, the metrics (no timing)
// OUT/timing.csv      the same rows' wall-clock figures (they vary run to run)
// OUT/report/         report.md, report.json, report.csv, figures/ (report/sweep_report.h)
// OUT/slurm/          sweep.sbatch and merge.sbatch (write_slurm_jobs)
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace armsim {

struct SweepOptions {
  std::string spec;   // the sweep spec (TOML; models/sweeps/README.md)
  std::string out;    // new, empty, or this sweep's (resumed, other shards)
  std::string shard;  // "I/N": cases I, I+N, ...; empty: every case
  int jobs = 0;       // runs at once; 0: one per core
  bool resume = false;   // skip the runs whose results OUT holds already
  bool series = false;   // also keep each run's time series
  bool figures = true, quiet = false;
  // How messages name the inputs: "--" and "SPEC" for the command, "" and "spec" for Python.
  std::string option_prefix = "--", spec_name = "SPEC";
};

struct MergeResult {
  std::size_t cases = 0, controllers = 0;
  std::size_t incomplete = 0;  // runs that did not complete (results.csv: complete = false)
  std::string out;             // the sweep's directory: results.csv, timing.csv, report/
  std::string summary;         // the report's first section (report.md up to its second heading)
  bool figures = false;        // drawn into OUT/report/figures/
  bool complete() const { return incomplete == 0; }
};

struct SweepResult {
  std::size_t shard = 0, shards = 1;
  std::size_t cases = 0;        // of this shard
  std::size_t runs = 0;         // of this shard, those done before included
  std::size_t done_before = 0;  // found finished (resume)
  // Stopped by a signal: the finished runs are kept, and a resumed sweep continues.
  int stop_signal = 0;
  std::optional<MergeResult> merged;  // an unsharded sweep merges at once
  bool complete() const { return stop_signal == 0 && (!merged || merged->complete()); }
};

// The spec, the shard and OUT checked and every case prepared (its scene loaded; each controller
// built on the first) before anything is written; then the runs, and an unsharded sweep merged.
SweepResult run_sweep(const SweepOptions& options);

struct MergeOptions {
  std::string dir;  // a sweep's output directory
  bool figures = true;
  std::string dir_name = "DIR";  // how messages name it
};

// Writes DIR/results.csv, DIR/timing.csv and DIR/report/ from every case's results. InputError if
// DIR is no sweep's; std::runtime_error listing the runs that are missing (shards not run yet).
MergeResult merge_sweep(const MergeOptions& options);

struct SlurmOptions {
  int shards = 0;  // array tasks; 0: 8 (at most the cases)
  std::string partition, time_limit;
  bool submit = false;  // submit the array and the merge (sbatch, dependency afterany)
  bool wait = false;    // with submit: until the merge job has ended
  std::string executable;  // armsim, as the jobs run it; empty: this program
  std::function<void(const std::string&)> notice;  // a line of news before a long wait (stdout by default)
};

struct SlurmResult {
  std::string out;  // absolute: OUT/slurm/sweep.sbatch and merge.sbatch
  std::size_t shards = 0;
  std::string array_job, merge_job;  // submitted: their job ids
  std::string failure;  // submitted, and sbatch or the merge job failed: why
};

// As run_sweep checks everything, then writes OUT/sweep.toml, OUT/sweep.json and the two job
// scripts (the array runs one shard per task with resume; the merge follows) instead of running.
SlurmResult write_slurm_jobs(const SweepOptions& options, const SlurmOptions& slurm);

}  // namespace armsim
