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

// The statistics above, as one JSON document (what report.json holds). Every metric of
// metric_columns() except the machine-dependent ones (compute time per sample, real-time factor:
// listed in "excluded_metrics"); values in the metric's own unit (summary.json's, not the display
// scale); no value is null. Shape (keys stable):
//   {"cases": N, "controllers": [...], "variables": [...], "confidence": 0.95,
//    "metrics": [{"key", "label", "better": "lower"|"higher", "display_scale"}], "excluded_metrics": [key],
//    "overall": {controller: {metric: STATS}},
//    "paired": [{"a": controller, "b": controller (a before b in the controllers' order),
//                "metrics": {metric: {"n" (cases where both have a value), "a_only", "b_only",
//                                     "mean_difference" (a - b), "ci_low", "ci_high",
//                                     "a_wins_share", "b_wins_share", "ties_share" (of n, by `better`)}}}],
//    "by_variable": [{"variable", "grouping": "values"|"quantile_bins"|"skipped", "numeric", "distinct_values",
//                     "groups": [{"label" (the value's TOML text, or "[lo, hi]"), "value" (the number, or
//                                 the bin's centre; null for text), "low", "high" (bins), "cases",
//                                 "statistics": {controller: {metric: STATS}}}]}]}
//   STATS = {"n" (runs with a value), "n_missing" (complete, no value), "n_failed" (complete false),
//            "mean", "sd" (sample), "ci_low", "ci_high" (Student t; null for n < 2), "min", "median", "max"}
nlohmann::json sweep_statistics(const SweepTable& table);

// Markdown: per controller the main metrics over all cases (mean ± sd, interval, failed runs),
// the paired comparisons, then per swept variable the main metric per group.
std::string sweep_markdown(const SweepTable& table);

// Writes OUT/report.md, OUT/report.json, OUT/report.csv (long format: one row per controller,
// metric, variable and group, columns controller,metric,variable,group,n,n_missing,n_failed,mean,
// sd,ci_low,ci_high,min,median,max; the rows over all cases have empty variable and group; an
// empty number is no value) and, when `gnuplot` is not empty,
// OUT/figures/<metric>_vs_<variable>.{png,svg} (mean and interval per controller against the
// variable, log scale when the values span decades) with their script OUT/figures/sweep.gp.
// Figures: for each numeric variable (bins drawn at their centre) and each of MSE, max error
// after reaching and transition time; characters of the variable other than letters, digits,
// '.', '-' and '_' become '_' in the file name; the script and its .dat files name each other
// relative to OUT/figures. Files go through write_file (staging.h). Returns the figures' paths;
// runtime_error if gnuplot fails or leaves a figure incomplete.
std::vector<std::string> write_sweep_report(const SweepTable& table, const std::string& out_dir,
                                            const std::string& gnuplot);

}  // namespace armsim
