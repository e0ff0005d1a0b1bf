#include <armsim/report/outputs.h>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/core/units.h>
#include <armsim/core/version.h>
#include <armsim/report/metric_table.h>

namespace armsim {
namespace fs = std::filesystem;

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json summary_json(const RunResult& r) {
  const Metrics& m = r.metrics;
  nlohmann::json j;
  j["scene"] = r.scene;
  j["controller"] = r.controller;
  if (!r.controller_plugin.empty()) j["controller_plugin"] = r.controller_plugin;
  // A run that ended early says so here and in an INCOMPLETE file beside it.
  j["complete"] = r.complete;
  j["incomplete_reason"] = r.complete ? nlohmann::json() : nlohmann::json(r.incomplete_reason);
  j["warnings"] = r.warnings;
  // The files as they were read, and what --set changed from the scene file (absent when nothing did).
  j["scene_file"] = r.scene_file;
  j["scene_sha256"] = r.scene_sha256;
  j["model_sha256"] = r.model_sha256;
  if (!r.overrides.empty()) j["overrides"] = r.overrides;
  // Every value the run used, defaults included (the file's keys, --set's, the controller's).
  j["parameters"] = nlohmann::json::object();
  for (const auto& [key, value] : r.parameters) j["parameters"][key] = nlohmann::json::parse(value);
  for (const MetricColumn& c : metric_columns())
    j[nlohmann::json::json_pointer(metric_json_pointer(c))] = number_or_null(c.value(r));
  // The verdict in words beside its number (speed_limit_compliant), and the rule it follows.
  j["compliance_verdict"] = compliance_name(speed_compliance(m));
  j["compliance_rule"] = compliance_rule();
  j["max_joint_speed_deg_s"] = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.max_joint_speed.size(); ++i) j["max_joint_speed_deg_s"].push_back(to_degrees(m.max_joint_speed[i]));
  j["sample_time_s"] = r.sample_time;
  j["sim_time_s"] = r.sim_time;
  j["wall_time_s"] = r.wall_time;
  for (const auto& [name, value] : r.controller_metrics) j["controller_metrics"][name] = number_or_null(value);
  j["physics_steps"] = r.physics_steps;
  j["controller_samples"] = r.controller_samples;
  // What produced these numbers.
  j["armsim"] = {{"version", version()}, {"git_revision", git_revision()}, {"mujoco", mj_versionString()}};
  return j;
}

void write_run(const RunResult& r, const std::string& dir) {
  // Inside a staged directory that armsim just made: failing here is a run-time failure (a full disk).
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create directory ({})", dir, ec.message()));
  const TimeSeries& ts = r.series;
  fmt::memory_buffer csv;
  for (size_t c = 0; c < ts.columns.size(); ++c) fmt::format_to(std::back_inserter(csv), "{}{}", c ? "," : "", ts.columns[c]);
  csv.push_back('\n');
  // {} prints the shortest text that reads back to the same double: bit-exact and compact.
  for (size_t row = 0; row < ts.rows(); ++row) {
    for (size_t c = 0; c < ts.columns.size(); ++c) fmt::format_to(std::back_inserter(csv), "{}{}", c ? "," : "", ts.at(row, c));
    csv.push_back('\n');
  }
  write_file(dir + "/timeseries.csv", fmt::to_string(csv));
  write_file(dir + "/timeseries.columns.csv", column_docs_csv(ts.columns, ts.docs));

  fmt::memory_buffer timing;
  fmt::format_to(std::back_inserter(timing), "t,compute_us");
  for (const std::string& c : r.timing_columns) fmt::format_to(std::back_inserter(timing), ",{}", c);
  timing.push_back('\n');
  const size_t extra = r.timing_columns.size();
  for (size_t i = 0; i < r.compute_us.size(); ++i) {
    fmt::format_to(std::back_inserter(timing), "{},{:.3f}", r.sample_times[i], r.compute_us[i]);
    for (size_t c = 0; c < extra; ++c) fmt::format_to(std::back_inserter(timing), ",{:.3f}", r.timing_values[i * extra + c]);
    timing.push_back('\n');
  }
  write_file(dir + "/timing.csv", fmt::to_string(timing));
  std::vector<std::string> timing_columns{"t", "compute_us"};
  std::vector<ColumnDoc> timing_docs{{"s", "simulated time of the controller sample"},
                                     {"us", "wall-clock time the controller took for the sample"}};
  for (const std::string& c : r.timing_columns) {
    timing_columns.push_back(c);
    timing_docs.push_back({"us", "wall-clock time of the controller's own part " + c});
  }
  write_file(dir + "/timing.columns.csv", column_docs_csv(timing_columns, timing_docs));
  write_file(dir + "/summary.json", summary_json(r).dump(2) + "\n");
  if (!r.complete) write_file(dir + "/" + kIncompleteName, r.incomplete_reason + "\n");
}

std::string column_docs_csv(const std::vector<std::string>& columns, const std::vector<ColumnDoc>& docs) {
  std::string out = "column,unit,meaning\n";
  for (size_t c = 0; c < columns.size(); ++c) {
    const ColumnDoc doc = c < docs.size() ? docs[c] : ColumnDoc{};
    out += csv_field(columns[c]) + "," + csv_field(doc.unit) + "," + csv_field(doc.meaning) + "\n";
  }
  return out;
}

std::string one_line_summary(const RunResult& r) {
  std::string line = fmt::format("{} / {}:", r.scene, r.controller);
  for (const MetricColumn& c : metric_columns())
    if (!c.brief.empty()) line += (line.back() == ':' ? " " : ", ") + brief_value(c, r);
  return line;
}

TimeSeries read_series_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot read", path));
  TimeSeries ts;
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw InputError(fmt::format("{}: empty file (no header line)", path));
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) ts.columns.push_back(name);
  for (long row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    size_t n = 0;
    const char* p = line.c_str();
    while (true) {
      char* end = nullptr;
      ts.values.push_back(std::strtod(p, &end));
      if (end == p) throw InputError(fmt::format("{}:{}: not a number in column {}", path, row, n + 1));
      ++n;
      if (*end != ',') break;
      p = end + 1;
    }
    if (n != ts.columns.size())
      throw InputError(fmt::format("{}:{}: {} values for {} columns", path, row, n, ts.columns.size()));
  }
  return ts;
}

SavedRun read_saved_run(const std::string& dir) {
  SavedRun r;
  r.dir = dir;
  const fs::path base(dir);
  const std::string summary_file = (base / "summary.json").string(), series_file = (base / "timeseries.csv").string();
  for (const std::string& f : {summary_file, series_file})
    if (!fs::is_regular_file(f)) throw InputError(fmt::format("{}: missing (is {} a run directory?)", f, dir));
  try {
    std::ifstream in(summary_file);
    const nlohmann::json j = nlohmann::json::parse(in);
    r.controller = j.at("controller").get<std::string>();
    r.scene = j.at("scene").get<std::string>();
    r.scene_file = j.at("scene_file").get<std::string>();
    r.scene_sha256 = j.at("scene_sha256").get<std::string>();
    r.complete = j.at("complete").get<bool>();
    if (j.contains("overrides")) r.overrides = j.at("overrides").get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: {} (written by another armsim version?)", summary_file, e.what()));
  }
  r.series = read_series_csv(series_file);
  return r;
}

}  // namespace armsim
