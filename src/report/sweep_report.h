// The report of a sweep (`armsim sweep`, `armsim merge`): every controller run on the same cases
// (scenes drawn from one base scene by changing swept keys), summarised per controller, per metric
// and per swept variable, with paired comparisons between controllers over the same cases.
//
// Statistics: mean, sample standard deviation and a 95 % Student-t interval of the mean over the
// runs that have a value (a run that never reached the path has no error after reaching: it is
// counted apart, as "no value", never as a number). Per swept variable, cases are grouped by the
// variable's value when it takes few distinct values (a grid, a list) and by quantile bins when it
// takes many (random sampling). Paired: for two controllers, the per-case differences over the
// cases where both have a value (mean, 95 % interval) and the share of cases each wins (by the
// metric's direction, MetricColumn::better; ties counted apart).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace armsim {

struct SweepTable {
  std::vector<std::string> variables;    // swept dotted scene keys, in the spec's order
  std::vector<std::string> controllers;  // in the order given
  std::size_t cases = 0;
  // The value each case gave each variable, [case * variables.size() + v]: as a number (NaN when
  // not numeric, e.g. a string or an array) and as its TOML text.
  std::vector<double> numbers;
  std::vector<std::string> texts;
  // Each run's summary.json, [case * controllers.size() + c]; a run that ended early has
  // "complete": false (its metrics are not used; it is counted as failed).
  std::vector<nlohmann::json> summaries;

  const nlohmann::json& summary(std::size_t c, std::size_t controller) const {
    return summaries[c * controllers.size() + controller];
  }
};

// The statistics above, as one JSON document (what report.json holds).
nlohmann::json sweep_statistics(const SweepTable& table);

// Markdown: per controller the main metrics over all cases (mean ± sd, interval, failed runs),
// the paired comparisons, then per swept variable the main metric per group.
std::string sweep_markdown(const SweepTable& table);

// Writes OUT/report.md, OUT/report.json, OUT/report.csv (long format: one row per controller,
// metric, variable and group: n, mean, sd, ci_low, ci_high) and, when `gnuplot` is not empty,
// OUT/figures/<metric>_vs_<variable>.{png,svg} (mean and interval per controller against the
// variable, log scale when the values span decades) with their script OUT/figures/sweep.gp.
// Files go through write_file (staging.h). Returns the figures' paths.
std::vector<std::string> write_sweep_report(const SweepTable& table, const std::string& out_dir,
                                            const std::string& gnuplot);

}  // namespace armsim
