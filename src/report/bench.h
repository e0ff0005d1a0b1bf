// The bench (`armsim bench`): every run's metrics, compute time and peak memory, written as
// bench.json and bench.md, and the comparison of two benches (a regression check). Plain structs
// and free functions: the command fills them from child processes, the tests by hand.
//
// A run's metrics are those of the metric table (metric_table.h) under the same keys as its
// summary.json; bench.json nests them the same way ("step_time_us": {"median", "p99", "max"}).
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace armsim {

struct BenchRun {
  std::string scene, controller;
  bool complete = false;
  std::string failure;  // why the run did not complete; empty when it did
  // metric_columns() key -> value in the key's unit; NaN (JSON null) when the run has none.
  std::map<std::string, double> metrics;
  double sample_time_s = 0;  // the controller's; 0 when unknown
  double peak_rss_mib = 0;   // peak resident memory of the run's process; 0 when unknown
  double wall_s = 0;         // wall clock of the run's process, start to exit
};

struct Bench {
  std::string revision;  // `git describe --always --dirty` of the tree armsim sits in; empty if none
  std::string date;      // UTC, ISO 8601
  std::string host, cpu;
  unsigned cores = 0;
  std::size_t jobs = 0;
  double duration_s = -1;  // --duration; < 0: each scene's
  std::vector<std::string> overrides;  // --set
  std::vector<BenchRun> runs;
};

// A run's metrics read from its summary.json (scene, controller, complete, incomplete_reason,
// sample_time_s and every metric key; a key absent or null is NaN).
BenchRun bench_run_from_summary(const nlohmann::json& summary);

// Compute per sample as a fraction of the sample time: `statistic` is "median", "p99" or "max".
// NaN when either is unknown.
double fraction_of_sample_time(const BenchRun& run, const std::string& statistic);

nlohmann::json bench_json(const Bench& bench);
// Reads bench_json's output back. InputError naming `file` and the field when it is not one.
Bench bench_from_json(const nlohmann::json& j, const std::string& file);
// Reads and checks a bench.json file (InputError naming it when missing, not JSON or malformed).
Bench read_bench_file(const std::string& file);

// Per scene, one table: a row per metric, a column per controller.
std::string bench_markdown(const Bench& bench);

// What counts as a regression, in per cent of the old value.
struct BenchThresholds {
  double tracking_pct = 10;  // a tracking metric (bench_tracking_keys) worse by more than this
  double compute_pct = 25;   // compute per sample (median) slower by more than this
  // ... and by more than this many microseconds: a 1.6 -> 2.2 us median is +39 % but within the
  // timer's and the scheduler's noise on a shared machine.
  double compute_floor_us = 2.0;
};

// The metrics held to thresholds.tracking_pct: the tracking errors and the time to reach the path
// (deterministic: they change only when the code or the scene does). The others (effort,
// saturation, speeds, timing, memory) are compared and shown but never fail the check, but for
// the compute median and the speed verdict (a run compliant before and not now).
const std::vector<std::string>& bench_tracking_keys();
// The compute key held to thresholds.compute_pct.
inline constexpr const char* kBenchComputeKey = "step_time_us.median";
// The speed verdict's key (metric_table.h: 1 compliant, 0 not, null without a limit).
inline constexpr const char* kBenchComplianceKey = "speed_limit_compliant";

struct MetricChange {
  std::string key;
  double old_value = 0, new_value = 0;
  // (new - old) / |old| in per cent; +-inf when old is 0 and new is not; NaN when either is
  // missing or both are 0 (no ratio).
  double change_pct = 0;
  bool regression = false;
  std::string why;  // for a regression: the threshold passed, or "no value any more"
};

struct RunComparison {
  std::string scene, controller;
  bool old_complete = true, new_complete = true;
  std::vector<MetricChange> changes;  // every metric whose value differs (and peak memory, wall)
  bool regression() const;            // a change is one, or the run no longer completes
};

struct BenchComparison {
  std::vector<RunComparison> runs;  // matched by (scene, controller), in the new bench's order
  std::vector<std::pair<std::string, std::string>> only_old, only_new;  // listed, not failures
  BenchThresholds thresholds;
  bool regression() const;
};

BenchComparison compare_benches(const Bench& old_bench, const Bench& new_bench, const BenchThresholds& thresholds);
// Markdown: what changed per run (old, new, change %, REGRESSION), the runs in only one bench,
// and the verdict. `old_file` names the old bench in the heading.
std::string bench_comparison_markdown(const BenchComparison& comparison, const Bench& old_bench,
                                      const Bench& new_bench, const std::string& old_file);

}  // namespace armsim
