// The metric table (src/report/metric_table.h) drives summary.json, the comparison table and the
// one-line summary: every column appears in each with the same value, and the values agree with
// what they are derived from.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include <armsim/core/text.h>
#include <armsim/report/comparison.h>
#include <armsim/report/metric_table.h>
#include <armsim/report/outputs.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

std::vector<RunResult> short_runs(const Scene& s) {
  RunOptions o;
  o.duration = 3;  // ctc reaches the rectangle at 1.6 s: every metric has a value
  return {run_scene(s, "ctc", o), run_scene(s, "constant", o)};
}

TEST(MetricTable, EveryColumnReachesEveryOutputWithOneValue) {
  const Scene s = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  const std::vector<RunResult> runs = short_runs(s);
  const std::string table = comparison_table_markdown(s, runs);
  const nlohmann::json compared = comparison_json(s, runs);
  for (size_t k = 0; k < runs.size(); ++k) {
    const RunResult& r = runs[k];
    const nlohmann::json j = summary_json(r);
    const std::string line = one_line_summary(r);
    for (const MetricColumn& c : metric_columns()) {
      SCOPED_TRACE(c.key);
      const nlohmann::json::json_pointer at("/" + replace_all(c.key, ".", "/"));
      ASSERT_TRUE(j.contains(at));
      const double v = c.value(r);
      if (std::isfinite(v)) {
        EXPECT_EQ(j[at].get<double>(), v);
      } else {
        EXPECT_TRUE(j[at].is_null());
      }
      EXPECT_EQ(compared["runs"][k][at], j[at]);
      EXPECT_NE(table.find("| " + c.label + " |"), std::string::npos);
      if (!c.brief.empty()) {
        EXPECT_NE(line.find(brief_value(c, r)), std::string::npos) << line;
      }
    }
  }
}

TEST(MetricTable, ValuesAgreeWithWhatTheyComeFrom) {
  const Scene s = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  const std::vector<RunResult> runs = short_runs(s);
  const nlohmann::json ctc = summary_json(runs[0]), constant = summary_json(runs[1]);
  // RMS and MSE are one figure; the fastest joint is the largest of the per-joint speeds.
  EXPECT_NEAR(std::pow(ctc["rmse_after_reach_mm"].get<double>(), 2), ctc["mse_after_reach_mm2"].get<double>(), 1e-12);
  double fastest = 0;
  for (const auto& v : ctc["max_joint_speed_deg_s"]) fastest = std::max(fastest, v.get<double>());
  EXPECT_EQ(ctc["max_any_joint_speed_deg_s"].get<double>(), fastest);
  EXPECT_LE(ctc["step_time_us"]["median"].get<double>(), ctc["step_time_us"]["p99"].get<double>());
  EXPECT_LE(ctc["step_time_us"]["p99"].get<double>(), ctc["step_time_us"]["max"].get<double>());
  EXPECT_NEAR(ctc["real_time_factor"].get<double>(), ctc["sim_time_s"].get<double>() / ctc["wall_time_s"].get<double>(), 1e-9);
  // Zero volts never reaches the path: no transition, no error after it, "n/a" in the line.
  EXPECT_TRUE(constant["transition_time_s"].is_null());
  EXPECT_TRUE(constant["mse_after_reach_mm2"].is_null());
  EXPECT_NE(one_line_summary(runs[1]).find("reached path at n/a"), std::string::npos);
  // The comparison's ratio column is first / second: n/a where the second has no value.
  const std::string table = comparison_table_markdown(s, runs);
  EXPECT_NE(table.find("| Mean of squared errors after reaching the path (mm^2) | " +
                       fmt::format("{:.4g}", ctc["mse_after_reach_mm2"].get<double>()) + " | n/a | n/a |"),
            std::string::npos) << table;
  // ... but the whole-run figures it has; after the settling time (5 s) these 3 s runs have none.
  for (const char* key : {"rmse_whole_run_mm", "max_error_whole_run_mm"}) {
    EXPECT_TRUE(constant[key].is_number()) << key;
    EXPECT_GE(constant[key].get<double>(), ctc[key].get<double>()) << key;
  }
  for (const char* key : {"rmse_after_settle_mm", "max_error_after_settle_mm"}) EXPECT_TRUE(constant[key].is_null()) << key;
  // --baseline: each other controller over the one named.
  const std::string over_constant = comparison_table_markdown(s, runs, "constant");
  EXPECT_NE(over_constant.find("| ctc | constant | ctc/constant |"), std::string::npos) << over_constant;
  const std::string over_ctc = comparison_table_markdown(s, runs, "ctc");
  EXPECT_NE(over_ctc.find("| ctc | constant | constant/ctc |"), std::string::npos) << over_ctc;
  const double q = constant["rmse_whole_run_mm"].get<double>() / ctc["rmse_whole_run_mm"].get<double>();
  EXPECT_NE(over_ctc.find(fmt::format("| {:.3g} |\n", q)), std::string::npos) << over_ctc;
  EXPECT_NE(test::input_error_of([&] { comparison_table_markdown(s, runs, "pid"); }).find("--baseline pid"), std::string::npos);
}

TEST(MetricTable, CompareBaselineNamesTheRatioColumns) {
  const std::string dir = test::temp_dir("baseline");
  test::CommandResult r = test::run_armsim("compare rectangle --controllers ctc,pid,constant --baseline pid --duration 1 -q "
                                           "--no-figures --out " + dir + "/ok");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| ctc | pid | constant | ctc/pid | constant/pid |"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(test::read_file(dir + "/ok/comparison.md")), std::string::npos) << "the table printed is comparison.md";
  r = test::run_armsim("compare rectangle --controllers ctc,pid --baseline nmpc --duration 1 -q --no-figures --out " + dir + "/bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--baseline nmpc: not one of --controllers (ctc, pid)"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad"));
}

// The speed constraint as the plant kept it, recomputed from the logged series: the fastest joint
// after the first second, and the share of rows with any joint above the scene's limit. The
// circle's payload at 25 s drives computed torque's elbow far past 35 deg/s, so both are > 0.
TEST(MetricTable, SpeedLimitFiguresAreThoseOfTheLoggedSeries) {
  const Scene s = load_validated_scene(test::source_path("models/scenes/circle.toml"));
  ASSERT_GT(s.joint_speed_limit, 0);
  RunOptions o;
  o.duration = 28;
  const RunResult r = run_scene(s, "ctc", o);
  const int joints = s.kinematics->joints();
  const auto col = [&](const std::string& name) { return static_cast<size_t>(r.series.column(name)); };
  double fastest_after = 0;
  long above = 0;
  for (size_t row = 0; row < r.series.rows(); ++row) {
    double fastest = 0;
    for (int j = 1; j <= joints; ++j) fastest = std::max(fastest, std::abs(r.series.at(row, col("qd" + std::to_string(j)))));
    if (r.series.at(row, col("t")) >= 1.0) fastest_after = std::max(fastest_after, fastest);
    above += fastest > s.joint_speed_limit;
  }
  EXPECT_GT(above, 0);
  EXPECT_DOUBLE_EQ(r.metrics.max_any_joint_speed_after_settle, fastest_after);
  EXPECT_DOUBLE_EQ(r.metrics.fraction_above_speed_limit, static_cast<double>(above) / static_cast<double>(r.series.rows()));
  // A scene without a limit has no share to report.
  Scene unlimited = load_validated_scene(test::source_path("models/scenes/circle.toml"));
  unlimited.joint_speed_limit = 0;
  o.duration = 2;
  EXPECT_TRUE(std::isnan(run_scene(unlimited, "ctc", o).metrics.fraction_above_speed_limit));
}

}  // namespace
}  // namespace armsim
