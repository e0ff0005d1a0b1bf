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
  // A run's value as words (a verdict), instead of `format`, NaN included; empty: the number.
  // Statistics over runs (the sweep's means) still show the number, scaled.
  std::function<std::string(double)> text = nullptr;
};

// In the comparison table's order.
const std::vector<MetricColumn>& metric_columns();
// The column with this key; std::logic_error if there is none (a key written in the code).
const MetricColumn& metric_column(const std::string& key);
// Where the column sits in summary.json, as a JSON pointer: "a.b" -> "/a/b".
std::string metric_json_pointer(const MetricColumn& column);

// The column's value as displayed (scaled and formatted, or its text), or "n/a".
std::string display_value(const MetricColumn& column, const RunResult& r);
// The same for a run's value read back (bench.json, summary.json).
std::string display_number(const MetricColumn& column, double value);

// The speed-limit verdict as a number: 1 compliant, 0 not, NaN without a limit (the column
// "speed_limit_compliant", so that sweeps average it into the share of compliant runs).
double compliance_value(Compliance c);
// Back from that number (a value read from summary.json).
Compliance compliance_of(double value);

// The column's brief phrase with its value and unit, e.g. "RMS 0.326 mm" ("RMS n/a").
std::string brief_value(const MetricColumn& column, const RunResult& r);

}  // namespace armsim
