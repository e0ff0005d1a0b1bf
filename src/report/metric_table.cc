#include <armsim/report/metric_table.h>

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include <armsim/core/text.h>
#include <armsim/core/units.h>

namespace armsim {

const std::vector<MetricColumn>& metric_columns() {
  static const std::vector<MetricColumn> columns = {
      {"mse_after_reach_mm2", "Mean of squared errors after reaching the path (mm^2)", "MSE after {}", "mm^2", "{:.4g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.mse_after_reach_mm2; }},
      {"transition_time_s", "Transition time (before reaching the path) (s)", "reached path at {}", "s", "{:.2f}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.transition_time.value_or(NAN); }},
      {"rmse_after_reach_mm", "RMS position error after reaching (mm)", "RMS {}", "mm", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.rmse_after_reach_mm; }},
      {"max_error_after_reach_mm", "Max position error after reaching (mm)", "max {}", "mm", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.max_error_after_reach_mm; }},
      {"rmse_whole_run_mm", "RMS position error, whole run (mm)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.rmse_whole_run_mm; }},
      {"max_error_whole_run_mm", "Max position error, whole run (mm)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.max_error_whole_run_mm; }},
      {"rmse_after_settle_mm", "RMS position error after the settling time (mm)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.rmse_after_settle_mm; }},
      {"max_error_after_settle_mm", "Max position error after the settling time (mm)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.max_error_after_settle_mm; }},
      {"mse_path_distance_after_reach_mm2", "Mean squared distance to the path after reaching (mm^2)", "", "", "{:.4g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.mse_path_distance_after_reach_mm2; }},
      {"rms_velocity_error_after_reach_mm_s", "RMS velocity error after reaching (mm/s)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.rms_velocity_error_after_reach_mm_s; }},
      {"control_effort_v2s", "Control effort, integral of sum v^2 (V^2 s)", "", "", "{:.4g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.control_effort_v2s; }},
      {"fraction_at_voltage_limit", "Samples at the voltage limit (%)", "{} at voltage limit", "%", "{:.1f}", 100, Better::kLower,
       [](const RunResult& r) { return r.metrics.fraction_at_voltage_limit; }},
      {"max_any_joint_speed_deg_s", "Max joint speed, fastest joint (deg/s)", "fastest joint {}", "deg/s", "{:.1f}", 1, Better::kLower,
       [](const RunResult& r) { return to_degrees(r.metrics.max_any_joint_speed); }},
      {"max_any_joint_speed_after_settle_deg_s", "Max joint speed after the first second (deg/s)", "", "", "{:.1f}", 1, Better::kLower,
       [](const RunResult& r) { return to_degrees(r.metrics.max_any_joint_speed_after_settle); }},
      {"fraction_above_speed_limit", "Logged instants above the joint speed limit (%)", "{} above speed limit", "%", "{:.1f}", 100, Better::kLower,
       [](const RunResult& r) { return r.metrics.fraction_above_speed_limit; }},
      {"max_any_joint_speed_after_reach_deg_s", "Max joint speed after reaching the path (deg/s)", "", "", "{:.1f}", 1, Better::kLower,
       [](const RunResult& r) { return to_degrees(r.metrics.max_any_joint_speed_after_reach); }},
      {"speed_excess_integral_deg", "Integral of the joint speed above the limit (deg)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return to_degrees(r.metrics.speed_excess_integral); }},
      {"max_speed_ratio", "Fastest joint over the speed limit (ratio)", "", "", "{:.3g}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.max_speed_ratio; }},
      {"speed_limit_compliant", fmt::format("Speed limit verdict: compliant when the fastest joint <= {} x limit (sweeps: % of runs compliant)", kComplianceSpeedFactor), "speed verdict {}", "", "{:.0f}", 100, Better::kHigher,
       [](const RunResult& r) { return compliance_value(speed_compliance(r.metrics)); }, false,
       [](double v) { return std::string(compliance_name(compliance_of(v))); }},
      {"step_time_us.median", "Compute per sample, median (us)", "step {} median", "us", "{:.1f}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.step_time_us.median; }, true},
      {"step_time_us.p99", "Compute per sample, p99 (us)", "", "", "{:.1f}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.step_time_us.p99; }, true},
      {"step_time_us.max", "Compute per sample, max (us)", "", "", "{:.1f}", 1, Better::kLower,
       [](const RunResult& r) { return r.metrics.step_time_us.max; }, true},
      {"real_time_factor", "Real-time factor (simulated / wall-clock time)", "{}x real time", "", "{:.0f}", 1, Better::kHigher,
       [](const RunResult& r) { return r.wall_time > 0 ? r.sim_time / r.wall_time : 0.0; }, true},
  };
  return columns;
}

const MetricColumn& metric_column(const std::string& key) {
  for (const MetricColumn& c : metric_columns())
    if (c.key == key) return c;
  throw std::logic_error("no metric column " + key);
}

std::string metric_json_pointer(const MetricColumn& column) { return "/" + replace_all(column.key, ".", "/"); }

std::string brief_value(const MetricColumn& column, const RunResult& r) {
  const std::string v = display_value(column, r);
  return fmt::format(fmt::runtime(column.brief), std::isfinite(column.value(r)) && !column.unit.empty() ? v + " " + column.unit : v);
}

std::string display_value(const MetricColumn& column, const RunResult& r) { return display_number(column, column.value(r)); }

std::string display_number(const MetricColumn& column, double v) {
  if (column.text) return column.text(v);
  return std::isfinite(v) ? fmt::format(fmt::runtime(column.format), v * column.display_scale) : std::string("n/a");
}

double compliance_value(Compliance c) { return c == Compliance::kNoLimit ? NAN : c == Compliance::kCompliant ? 1.0 : 0.0; }

Compliance compliance_of(double value) {
  return !std::isfinite(value) ? Compliance::kNoLimit : value > 0.5 ? Compliance::kCompliant : Compliance::kExceeded;
}

}  // namespace armsim
