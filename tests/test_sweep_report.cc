// The sweep report (src/report/sweep_report.h): its statistics against references computed here,
// the grouping of cases per swept variable, the paired comparisons, and the files it writes.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include <armsim/report/metric_table.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>
#include <armsim/report/sweep_report.h>
#include "support.h"

namespace armsim {
namespace {

constexpr const char* kMse = "mse_after_reach_mm2";

// A run's summary.json with only the metrics given (the others absent: no value); NaN -> null.
nlohmann::json run_json(std::vector<std::pair<std::string, double>> metrics, bool complete = true) {
  nlohmann::json s = {{"complete", complete}};
  for (const auto& [key, v] : metrics)
    s[nlohmann::json::json_pointer(metric_json_pointer(metric_column(key)))] =
        std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  return s;
}
nlohmann::json mse(double v, bool complete = true) { return run_json({{kMse, v}}, complete); }

// One case: each variable's value (number and text) and each controller's summary.
void add_case(SweepTable& t, const std::vector<std::pair<double, std::string>>& values,
              const std::vector<nlohmann::json>& runs) {
  ASSERT_EQ(values.size(), t.variables.size());
  ASSERT_EQ(runs.size(), t.controllers.size());
  for (const auto& [number, text] : values) t.numbers.push_back(number), t.texts.push_back(text);
  for (const nlohmann::json& r : runs) t.summaries.push_back(r);
  ++t.cases;
}
std::pair<double, std::string> num(double v) { return {v, fmt::format("{}", v)}; }
std::pair<double, std::string> text(const std::string& s) { return {NAN, "\"" + s + "\""}; }

// Two-pass mean and sample sd: the textbook formulas, independent of the report's.
std::pair<double, double> mean_sd(const std::vector<double>& x) {
  double sum = 0;
  for (double v : x) sum += v;
  const double mean = sum / static_cast<double>(x.size());
  double squares = 0;
  for (double v : x) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / static_cast<double>(x.size() - 1))};
}

TEST(SweepReport, MeanSdMedianAndStudentInterval) {
  SweepTable t;
  t.controllers = {"a"};
  const std::vector<double> x = {2, 4, 4, 4, 5, 5, 7, 9.5};
  for (double v : x) add_case(t, {}, {mse(v)});
  const nlohmann::json s = sweep_statistics(t)["overall"]["a"][kMse];
  const auto [mean, sd] = mean_sd(x);
  EXPECT_EQ(s["n"], 8);
  EXPECT_EQ(s["n_missing"], 0);
  EXPECT_EQ(s["n_failed"], 0);
  EXPECT_NEAR(s["mean"].get<double>(), mean, 1e-12);
  EXPECT_NEAR(s["sd"].get<double>(), sd, 1e-12);
  EXPECT_EQ(s["median"], 4.5);  // between the 4th and 5th of the sorted values
  EXPECT_EQ(s["min"], 2.0);
  EXPECT_EQ(s["max"], 9.5);
  // t(0.975, 7 degrees of freedom) = 2.365 (the textbook table).
  const double half = 2.365 * sd / std::sqrt(8.0);
  EXPECT_NEAR(s["ci_low"].get<double>(), mean - half, 1e-3);
  EXPECT_NEAR(s["ci_high"].get<double>(), mean + half, 1e-3);
}

TEST(SweepReport, IntervalUsesTheTQuantileOfNMinusOneDegrees) {
  // Textbook table of Student's t at 0.975 (two-sided 95 %), 1 to 4 degrees of freedom.
  const std::vector<double> table = {12.706, 4.303, 3.182, 2.776};
  for (std::size_t n = 2; n <= 5; ++n) {
    SweepTable t;
    t.controllers = {"a"};
    std::vector<double> x;
    for (std::size_t i = 0; i < n; ++i) x.push_back(1.0 + static_cast<double>(i * i));
    for (double v : x) add_case(t, {}, {mse(v)});
    const nlohmann::json s = sweep_statistics(t)["overall"]["a"][kMse];
    const auto [mean, sd] = mean_sd(x);
    const double factor = (s["ci_high"].get<double>() - mean) / (sd / std::sqrt(static_cast<double>(n)));
    EXPECT_NEAR(factor, table[n - 2], 5e-4) << "n = " << n;
    EXPECT_NEAR(mean - s["ci_low"].get<double>(), s["ci_high"].get<double>() - mean, 1e-9) << "symmetric";
  }
}

TEST(SweepReport, NoValueFailedAndSingleValuesAreNull) {
  SweepTable t;
  t.controllers = {"one", "none", "failing"};
  // "one" has a single value; "none" never reaches the path; "failing" ends early on two cases,
  // with figures that must not count (1000).
  add_case(t, {}, {mse(3), mse(NAN), mse(1000, false)});
  add_case(t, {}, {mse(NAN), mse(NAN), mse(1000, false)});
  add_case(t, {}, {mse(NAN), mse(NAN), mse(2)});
  add_case(t, {}, {nlohmann::json(), mse(NAN), mse(4)});  // no summary at all: failed
  const nlohmann::json j = sweep_statistics(t);
  const nlohmann::json& one = j["overall"]["one"][kMse];
  EXPECT_EQ(one["n"], 1);
  EXPECT_EQ(one["n_missing"], 2);
  EXPECT_EQ(one["n_failed"], 1);
  EXPECT_EQ(one["mean"], 3.0);
  EXPECT_EQ(one["median"], 3.0);
  EXPECT_TRUE(one["sd"].is_null());
  EXPECT_TRUE(one["ci_low"].is_null());
  EXPECT_TRUE(one["ci_high"].is_null());
  const nlohmann::json& none = j["overall"]["none"][kMse];
  EXPECT_EQ(none["n"], 0);
  EXPECT_EQ(none["n_missing"], 4);
  for (const char* k : {"mean", "sd", "ci_low", "ci_high", "min", "median", "max"}) EXPECT_TRUE(none[k].is_null()) << k;
  const nlohmann::json& failing = j["overall"]["failing"][kMse];
  EXPECT_EQ(failing["n_failed"], 2);
  EXPECT_EQ(failing["n"], 2);
  EXPECT_EQ(failing["mean"], 3.0) << "the failed runs' figures are left out";
  EXPECT_EQ(failing["max"], 4.0);
  // The serialised document has no NaN (JSON has none): it parses back.
  EXPECT_EQ(nlohmann::json::parse(j.dump()), j);
}

TEST(SweepReport, MachineDependentMetricsAreLeftOut) {
  SweepTable t;
  t.controllers = {"a"};
  add_case(t, {}, {run_json({{kMse, 1}, {"real_time_factor", 50}, {"step_time_us.median", 3}})});
  const nlohmann::json j = sweep_statistics(t);
  EXPECT_FALSE(j["overall"]["a"].contains("real_time_factor"));
  EXPECT_FALSE(j["overall"]["a"].contains("step_time_us.median"));
  EXPECT_TRUE(j["overall"]["a"].contains("control_effort_v2s"));
  const std::vector<std::string> excluded = j["excluded_metrics"];
  EXPECT_EQ(excluded, (std::vector<std::string>{"step_time_us.median", "step_time_us.p99", "step_time_us.max",
                                                "real_time_factor"}));
  // Every other metric of the table is in the statistics.
  EXPECT_EQ(j["metrics"].size() + excluded.size(), metric_columns().size());
  const std::string md = sweep_markdown(t);
  EXPECT_NE(md.find("real_time_factor"), std::string::npos) << md;
  EXPECT_NE(md.find("machine"), std::string::npos) << md;
}

TEST(SweepReport, GridValuesAreGroupsSortedByNumberTextByText) {
  SweepTable t;
  t.variables = {"task.speed", "arm.name"};
  t.controllers = {"a"};
  // 9 < 10 < 100 as numbers (as text "10" < "100" < "9").
  const std::vector<double> speeds = {100, 9, 10};
  const std::vector<std::string> names = {"zeta", "alpha", "mid"};
  for (int rep = 0; rep < 4; ++rep)
    for (std::size_t i = 0; i < 3; ++i) add_case(t, {num(speeds[i]), text(names[i])}, {mse(speeds[i] + rep)});
  const nlohmann::json j = sweep_statistics(t);
  const nlohmann::json& speed = j["by_variable"][0];
  EXPECT_EQ(speed["variable"], "task.speed");
  EXPECT_EQ(speed["grouping"], "values");
  ASSERT_EQ(speed["groups"].size(), 3u);
  const std::vector<double> order = {9, 10, 100};
  for (std::size_t g = 0; g < 3; ++g) {
    const nlohmann::json& group = speed["groups"][g];
    EXPECT_EQ(group["value"], order[g]);
    EXPECT_EQ(group["label"], fmt::format("{}", order[g]));
    EXPECT_EQ(group["cases"], 4);
    EXPECT_EQ(group["statistics"]["a"][kMse]["n"], 4);
    EXPECT_DOUBLE_EQ(group["statistics"]["a"][kMse]["mean"].get<double>(), order[g] + 1.5);  // + (0+1+2+3)/4
  }
  const nlohmann::json& name = j["by_variable"][1];
  EXPECT_EQ(name["grouping"], "values");
  EXPECT_FALSE(name["numeric"].get<bool>());
  ASSERT_EQ(name["groups"].size(), 3u);
  EXPECT_EQ(name["groups"][0]["label"], "\"alpha\"");
  EXPECT_EQ(name["groups"][2]["label"], "\"zeta\"");
  EXPECT_TRUE(name["groups"][0]["value"].is_null());
}

TEST(SweepReport, ManyValuesFallInFiveQuantileBinsManyTextsAreSkipped) {
  SweepTable t;
  t.variables = {"arm.payload", "scene.label"};
  t.controllers = {"a"};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  std::vector<double> values;
  for (int c = 0; c < 100; ++c) {
    values.push_back(u(rng));
    add_case(t, {num(values.back()), text(fmt::format("case{}", c))}, {mse(values.back())});
  }
  std::sort(values.begin(), values.end());
  const nlohmann::json j = sweep_statistics(t);
  const nlohmann::json& payload = j["by_variable"][0];
  EXPECT_EQ(payload["grouping"], "quantile_bins");
  EXPECT_EQ(payload["distinct_values"], 100);
  ASSERT_EQ(payload["groups"].size(), 5u);
  for (std::size_t b = 0; b < 5; ++b) {
    const nlohmann::json& g = payload["groups"][b];
    EXPECT_EQ(g["cases"], 20) << b;
    const double lo = values[20 * b], hi = values[20 * b + 19];
    EXPECT_EQ(g["low"], lo);
    EXPECT_EQ(g["high"], hi);
    EXPECT_DOUBLE_EQ(g["value"].get<double>(), (lo + hi) / 2) << "drawn at the bin centre";
    EXPECT_EQ(g["label"], fmt::format("[{:.4g}, {:.4g}]", lo, hi));
    EXPECT_EQ(g["statistics"]["a"][kMse]["min"], lo);
    EXPECT_EQ(g["statistics"]["a"][kMse]["max"], hi);
  }
  const nlohmann::json& label = j["by_variable"][1];
  EXPECT_EQ(label["grouping"], "skipped");
  EXPECT_TRUE(label["groups"].empty());
  const std::string md = sweep_markdown(t);
  EXPECT_NE(md.find("Not grouped: 100 distinct non-numeric values"), std::string::npos) << md;
}

TEST(SweepReport, EqualValuesStayInOneBin) {
  SweepTable t;
  t.variables = {"x"};
  t.controllers = {"a"};
  // 13 distinct values, one of them 8 times: bins by rank would split it.
  for (int c = 0; c < 12; ++c) add_case(t, {num(c)}, {mse(1)});
  for (int c = 0; c < 8; ++c) add_case(t, {num(5.5)}, {mse(1)});
  const nlohmann::json groups = sweep_statistics(t)["by_variable"][0]["groups"];
  std::size_t total = 0;
  for (const nlohmann::json& g : groups) {
    total += g["cases"].get<std::size_t>();
    if (g["low"].get<double>() <= 5.5 && 5.5 <= g["high"].get<double>()) {
      EXPECT_GE(g["cases"].get<int>(), 8);
    }
  }
  EXPECT_EQ(total, 20u);
  for (std::size_t g = 1; g < groups.size(); ++g) EXPECT_LT(groups[g - 1]["high"], groups[g]["low"]);
}

TEST(SweepReport, PairedWinSharesTiesAndRunsWithoutAValue) {
  SweepTable t;
  t.controllers = {"a", "b", "c"};
  add_case(t, {}, {mse(1), mse(2), mse(5)});          // a wins (lower is better)
  add_case(t, {}, {mse(3), mse(1), mse(5)});          // b wins
  add_case(t, {}, {mse(2), mse(2), mse(5)});          // tie
  add_case(t, {}, {mse(4), mse(NAN), mse(5)});        // only a has a value
  add_case(t, {}, {mse(NAN), mse(1), mse(5)});        // only b
  add_case(t, {}, {mse(0.5, false), mse(1), mse(5)});  // a failed: only b
  const nlohmann::json j = sweep_statistics(t);
  ASSERT_EQ(j["paired"].size(), 3u);  // a-b, a-c, b-c, in the controllers' order
  EXPECT_EQ(j["paired"][0]["a"], "a");
  EXPECT_EQ(j["paired"][0]["b"], "b");
  EXPECT_EQ(j["paired"][1]["b"], "c");
  EXPECT_EQ(j["paired"][2]["a"], "b");
  const nlohmann::json& ab = j["paired"][0]["metrics"][kMse];
  EXPECT_EQ(ab["n"], 3);
  EXPECT_EQ(ab["a_only"], 1);
  EXPECT_EQ(ab["b_only"], 2);
  EXPECT_DOUBLE_EQ(ab["a_wins_share"].get<double>(), 1.0 / 3);
  EXPECT_DOUBLE_EQ(ab["b_wins_share"].get<double>(), 1.0 / 3);
  EXPECT_DOUBLE_EQ(ab["ties_share"].get<double>(), 1.0 / 3);
  // Differences a - b: -1, 2, 0.
  const auto [mean, sd] = mean_sd({-1, 2, 0});
  EXPECT_DOUBLE_EQ(ab["mean_difference"].get<double>(), mean);
  EXPECT_NEAR(ab["ci_high"].get<double>(), mean + 4.303 * sd / std::sqrt(3.0), 1e-3);
  const nlohmann::json& bc = j["paired"][2]["metrics"][kMse];
  EXPECT_EQ(bc["n"], 5);
  EXPECT_DOUBLE_EQ(bc["a_wins_share"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(bc["b_wins_share"].get<double>(), 0.0);
  // No case where both have a value: no shares, no difference.
  const nlohmann::json& effort = j["paired"][0]["metrics"]["control_effort_v2s"];
  EXPECT_EQ(effort["n"], 0);
  EXPECT_TRUE(effort["a_wins_share"].is_null());
  EXPECT_TRUE(effort["mean_difference"].is_null());
  const std::string md = sweep_markdown(t);
  EXPECT_NE(md.find("b vs c:"), std::string::npos) << md;
  EXPECT_NE(md.find("b better in 100 % of 5 cases (c 0 %, ties 0 %), mean difference -3.6"), std::string::npos) << md;
  EXPECT_NE(md.find("a better in 33 % of 3 cases (b 33 %, ties 33 %)"), std::string::npos) << md;
}

TEST(SweepReport, MarkdownBoldsTheBestMeanAndShowsTheDisplayScale) {
  SweepTable t;
  t.variables = {"task.speed"};
  t.controllers = {"slow", "fast"};
  for (double speed : {0.1, 0.2})
    for (int rep = 0; rep < 2; ++rep)
      add_case(t, {num(speed)},
               {run_json({{kMse, 2 + rep}, {"fraction_at_voltage_limit", 0.25}}),
                run_json({{kMse, 1 + rep}, {"fraction_at_voltage_limit", 0.5}}, rep == 0 || speed < 0.15)});
  const std::string md = sweep_markdown(t);
  // fast: mean of 1, 2, 1 (its last run failed); slow: 2.5.
  EXPECT_NE(md.find("| Mean of squared errors after reaching the path (mm^2) | 2.5 ± 0.5774 [1.581, 3.419] | **1.333** ± "
                    "0.5774 [-0.1009, 2.768] |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| runs failed | 0 of 4 | 1 of 4 |"), std::string::npos) << md;
  // Fractions shown in %: 0.25 -> 25.0, and the lower share is the better one.
  EXPECT_NE(md.find("| Samples at the voltage limit (%) | **25.0** ± 0.0 [25.0, 25.0] | 50.0 ± 0.0 [50.0, 50.0] |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("### By `task.speed`"), std::string::npos) << md;
  EXPECT_NE(md.find("| 0.2 | 2 | 2.5 [-3.853, 8.853] | **1** (0 no value, 1 failed) |"), std::string::npos) << md;
}

// RFC 4180 records (quoted fields may hold commas and doubled quotes).
std::vector<std::vector<std::string>> parse_csv(const std::string& s) {
  std::vector<std::vector<std::string>> rows(1, std::vector<std::string>(1));
  bool quoted = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char ch = s[i];
    if (quoted) {
      if (ch == '"' && i + 1 < s.size() && s[i + 1] == '"') rows.back().back() += '"', ++i;
      else if (ch == '"') quoted = false;
      else rows.back().back() += ch;
    } else if (ch == '"') quoted = true;
    else if (ch == ',') rows.back().emplace_back();
    else if (ch == '\n') rows.emplace_back(1);
    else rows.back().back() += ch;
  }
  if (rows.back() == std::vector<std::string>(1)) rows.pop_back();
  return rows;
}

const std::string kTool = "gripper, \"long\"";  // a comma and quotes: a quoted CSV field

SweepTable small_sweep() {
  SweepTable t;
  t.variables = {"task.speed", "arm.payload", "arm.tool"};
  t.controllers = {"ctc", "pid"};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int c = 0; c < 30; ++c) {
    const double speed = 0.1 * (1 + c % 3), payload = 0.05 + u(rng);
    // pid's error grows by decades with the speed (a log axis); ctc's stays within one.
    const double pid_mse = std::pow(10.0, 10 * speed) * (1 + u(rng)), ctc_mse = 0.2 + 0.1 * u(rng);
    add_case(t, {num(speed), num(payload), text(c % 2 ? kTool : "none")},
             {run_json({{kMse, ctc_mse}, {"max_error_after_reach_mm", 1 + u(rng)}, {"transition_time_s", 0.3 + u(rng)}}),
              run_json({{kMse, c == 4 ? NAN : pid_mse}, {"max_error_after_reach_mm", 2 + u(rng)}, {"transition_time_s", 0.5}},
                  c != 7)});
  }
  return t;
}

TEST(SweepReport, CsvParsesBackRowPerControllerMetricAndGroup) {
  const SweepTable t = small_sweep();
  const std::string dir = test::temp_dir("sweep_csv");
  EXPECT_TRUE(write_sweep_report(t, dir, "").empty()) << "no gnuplot: no figures";
  EXPECT_FALSE(std::filesystem::exists(dir + "/figures"));
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/report.json"));
  EXPECT_EQ(j, sweep_statistics(t));
  EXPECT_EQ(test::read_file(dir + "/report.md"), sweep_markdown(t));
  const std::vector<std::vector<std::string>> rows = parse_csv(test::read_file(dir + "/report.csv"));
  const std::size_t metrics = j["metrics"].size();
  std::size_t groups = 0;
  for (const nlohmann::json& v : j["by_variable"]) groups += v["groups"].size();
  EXPECT_EQ(groups, 3u + 5u + 2u);
  ASSERT_EQ(rows.size(), 1 + 2 * metrics * (1 + groups));
  EXPECT_EQ(rows[0][0], "controller");
  for (const auto& row : rows) ASSERT_EQ(row.size(), 14u) << fmt::format("{}", fmt::join(row, "|"));
  bool quoted_label = false, empty_cell = false;
  for (const auto& row : rows) {
    if (row[3] == text(kTool).second) quoted_label = true;
    if (row[0] == "pid" && row[1] == kMse && row[2].empty()) {
      EXPECT_EQ(row[4], "28");  // 30 cases: one without a value, one failed
      EXPECT_EQ(row[5], "1");
      EXPECT_EQ(row[6], "1");
      EXPECT_EQ(std::stod(row[7]), j["overall"]["pid"][kMse]["mean"].get<double>()) << "round trip";
    }
    if (row[0] == "pid" && row[1] == "control_effort_v2s" && row[2].empty()) empty_cell = row[7].empty();
  }
  EXPECT_TRUE(quoted_label);
  EXPECT_TRUE(empty_cell) << "no value: an empty cell";
}

TEST(SweepReport, FiguresPerNumericVariableAndMainMetric) {
  std::string gnuplot;
  try {
    gnuplot = find_plot_program();
  } catch (const std::exception& e) {
    ARMSIM_SKIP_WITHOUT(false, std::string(e.what()));
  }
  const SweepTable t = small_sweep();
  const std::string dir = test::temp_dir("sweep_figures");
  const std::vector<std::string> figures = write_sweep_report(t, dir, gnuplot);
  // 2 numeric variables x 3 metrics x (PNG, SVG, PDF); the text variable has none.
  ASSERT_EQ(figures.size(), 18u);
  for (const std::string& f : figures) {
    ASSERT_TRUE(std::filesystem::exists(f)) << f;
    EXPECT_GT(std::filesystem::file_size(f), 1000u) << f;
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/figures/mse_after_reach_mm2_vs_task.speed.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/figures/transition_time_s_vs_arm.payload.svg"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/figures/transition_time_s_vs_arm.payload.pdf"));
  const std::string script = test::read_file(dir + "/figures/sweep.gp");
  // pid's MSE spans decades (against the speed, and so in every payload bin): the MSE figures
  // have a log axis, the others (within a decade) do not.
  std::size_t sections = 0;
  for (std::size_t at = script.find("# ---- "); at != std::string::npos; ++sections) {
    const std::size_t next = script.find("# ---- ", at + 1);
    const std::string section = script.substr(at, next == std::string::npos ? next : next - at);
    const bool mse_figure = section.rfind("# ---- mse_after_reach_mm2_vs_", 0) == 0;
    EXPECT_EQ(section.find("set logscale y") != std::string::npos, mse_figure) << section;
    at = next;
  }
  EXPECT_EQ(sections, 6u);
  EXPECT_NE(script.find("'mse_after_reach_mm2_vs_task.speed.dat'"), std::string::npos) << "relative to the folder";
  EXPECT_EQ(script.find(dir), std::string::npos) << "no absolute path";
}

TEST(SweepReport, ReadsEveryMetricAsSummaryJsonWritesIt) {
  RunResult r;
  r.complete = true;
  r.metrics.mse_after_reach_mm2 = 0.5;
  r.metrics.transition_time = 1.25;
  r.metrics.control_effort_v2s = 60;
  r.metrics.fraction_at_voltage_limit = 0.125;
  r.metrics.max_joint_speed = Eigen::VectorXd::Constant(3, 0.5);
  SweepTable t;
  t.controllers = {"a"};
  add_case(t, {}, {summary_json(r)});
  const nlohmann::json j = sweep_statistics(t);
  for (const nlohmann::json& m : j["metrics"]) {
    const MetricColumn& c = metric_column(m["key"]);
    const nlohmann::json& mean = j["overall"]["a"][c.key]["mean"];
    if (std::isfinite(c.value(r)))
      EXPECT_EQ(mean.get<double>(), c.value(r)) << c.key;
    else
      EXPECT_TRUE(mean.is_null()) << c.key;
  }
  EXPECT_EQ(j["overall"]["a"]["transition_time_s"]["mean"], 1.25);
}

TEST(SweepReport, InconsistentTableIsRejected) {
  SweepTable t;
  t.controllers = {"a", "b"};
  t.cases = 1;
  t.summaries = {mse(1)};
  EXPECT_THROW(sweep_statistics(t), std::invalid_argument);
}

}  // namespace
}  // namespace armsim
