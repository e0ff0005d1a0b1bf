// The one table of a run's scalar metrics: summary.json, the comparison table and the one-line
// summary all read it, so adding a metric to every output is one entry in metric_table.cc (after
// computing it in sim/metrics.cc). Vector-valued facts (per-joint speeds) and the controller's own
// figures (RunResult::controller_metrics) are written beside it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <armsim/sim/simulation.h>

namespace armsim {

// Which way a metric is better, for rankings (the league).
enum class Better { kLower, kHigher };

struct MetricColumn {
  std::string key;    // summary.json field; "a.b" nests b in object a
  std::string label;  // the comparison table's row, with its display unit
  std::string brief;  // the one-line summary's phrase, "{}" standing for the value; empty: not there
  std::string unit;   // appended to the value in the brief phrase (when it has one)
  std::string format; // fmt spec of the displayed value, e.g. "{:.4g}"
  double display_scale = 1;  // displayed = value * display_scale (fractions shown in %)
  Better better = Better::kLower;
  // The value in the key's unit; NaN when the run has none (JSON null, "n/a" in tables).
  std::function<double(const RunResult&)> value;
  // Wall-clock figures (compute time, real-time factor): they vary run to run and machine to
  // machine, so sweeps keep them apart from the results that must be bit-identical.
  bool machine_dependent = false;
};

// In the comparison table's order.
const std::vector<MetricColumn>& metric_columns();
// The column with this key; std::logic_error if there is none (a key written in the code).
const MetricColumn& metric_column(const std::string& key);
// Where the column sits in summary.json, as a JSON pointer: "a.b" -> "/a/b".
std::string metric_json_pointer(const MetricColumn& column);

// The column's value as displayed (scaled and formatted), or "n/a".
std::string display_value(const MetricColumn& column, const RunResult& r);

// The column's brief phrase with its value and unit, e.g. "RMS 0.326 mm" ("RMS n/a").
std::string brief_value(const MetricColumn& column, const RunResult& r);

}  // namespace armsim
