// bench: every controller on every scene, each run in a child process (`armsim run`), for its metrics, its compute per sample and its peak memory. The memory is why
// runs are processes: threads of one process share one peak resident size, while wait4() gives
// each child's own. A pool of --jobs threads each drives one child at a time.
//
// A child's ru_maxrss also counts its parent's memory at exec (posix_spawn shares the parent's
// memory until then and the kernel keeps the larger figure; fork copies it), so a run started by
// the bench itself, which has loaded every scene, would read at least the bench's own peak. Each
// run is therefore started by a launcher, `armsim bench-child` (hidden): a fresh armsim that loads
// nothing, stays smaller than any run, and writes the run's own ru_maxrss and wall clock to a file.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <armsim/report/bench.h>

namespace armsim {

struct BenchOptions {
  std::vector<std::string> scenes;       // names or files; none: every shipped scene
  std::vector<std::string> controllers;  // none: default_controllers(Roster::kBench)
  std::vector<std::string> overrides;    // KEY=VALUE, applied to every scene (and passed to each run)
  std::string out;                       // output directory (required)
  std::string compare;                   // an earlier bench.json to check this bench against; empty: none
  BenchThresholds thresholds;            // with compare
  std::optional<double> duration;        // s; none: each scene's
  int jobs = 0;                          // runs at once; 0: one per core
  bool quiet = false;
  std::string executable;  // the armsim command each run is a child of; empty: this program
  std::string option_prefix = "--";  // inputs.h
};

struct BenchResult {
  Bench bench;
  std::string table;       // bench.md
  std::string comparison;  // compare.md (with compare)
  bool regressed = false;  // with compare: a regression (compare.md lists it)
  std::string out;
  // Stopped by a signal: the runs finished so far are kept, OUT is marked INCOMPLETE, no table.
  int stop_signal = 0;
  bool complete() const;  // not stopped, and every run complete (bench.md lists those that are not)
};

// The old bench, the controllers and the scenes checked (every controller built on every scene)
// before any run; then OUT/runs/<scene>/<controller>/ per run (its stderr beside it as
// <controller>.log when not empty), OUT/bench.json, OUT/bench.md and, with compare, OUT/compare.md.
BenchResult run_bench(const BenchOptions& options);

// `armsim bench-child USAGE_FILE -- RUN_ARGS...`, the launcher of one run (see the top): runs
// this program with RUN_ARGS, writes the run's own peak resident KiB and wall seconds to
// USAGE_FILE, returns the run's exit status (128 + its signal).
int run_bench_child(const std::string& usage_file, const std::vector<std::string>& run_args);

}  // namespace armsim
