// Compliance with the scene's speed limit (sim/metrics.h: the figures and the rule), as every
// report shows it (the metric table, summary.json, the comparison, the bench's regressions) and
// as the league ranks it (compliant runs first). Synthetic series with closed-form answers.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include <armsim/core/units.h>
#include <armsim/report/bench.h>
#include <armsim/report/comparison.h>
#include <armsim/report/league.h>
#include <armsim/report/metric_table.h>
#include <armsim/report/outputs.h>
#include <armsim/sim/metrics.h>

namespace armsim {
namespace {

constexpr double kLogInterval = 0.01;  // s between logged instants

// The fastest joint's speed at logged instant i (t = i * kLogInterval), for a limit of 1 rad/s: 0.5 to
// 2 s, 1 at 2 s rising linearly to 2 at 3 s, 2 to 4 s, falling linearly to 1 at 5 s, then 0.5
// but for one instant at 0.9 (8 s). The excess over 1 rad/s is a trapezoid of area
// 0.5 + 1 + 0.5 = 2 rad, above the limit strictly inside (2 s, 5 s): instants 201..499.
double profile(int i) {
  if (i < 200) return 0.5;
  if (i <= 300) return 1.0 + (i - 200) / 100.0;
  if (i <= 400) return 2.0;
  if (i <= 500) return 2.0 - (i - 400) / 100.0;
  return i == 800 ? 0.9 : 0.5;
}

// 10 s logged at kLogInterval (1001 instants), three joints: the profile on the second joint, negated on
// the third one's side of it (|qdot| counts), a slow first joint. The path is within tolerance
// from `reach_at` on (never when negative).
Metrics run_metrics(double limit, double reach_at, double (*speed)(int) = profile, int instants = 1001) {
  MetricSettings settings;
  settings.sample_time = 0.2;
  settings.voltage_limit = 12;
  settings.reach_tolerance = 0.002;
  settings.reach_hold = 1.0;
  settings.joint_speed_limit = limit;
  MetricsAccumulator acc(settings, 3);
  for (int i = 0; i < instants; ++i) {
    const double t = i * kLogInterval;
    const bool inside = reach_at >= 0 && t >= reach_at - 1e-9;
    acc.log({t, inside ? 0.001 : 0.01, 0.0, inside ? 0.001 : 0.01},
            Eigen::Vector3d(0.3, i % 2 ? speed(i) : 0.0, i % 2 ? 0.0 : -speed(i)));
  }
  return acc.metrics((instants - 1) * kLogInterval);
}

RunResult run_with(const Metrics& m, const std::string& controller = "c", bool complete = true) {
  RunResult r;
  r.scene = "s";
  r.controller = controller;
  r.metrics = m;
  r.complete = complete;
  return r;
}

double compliance_column(const std::string& key, const Metrics& m) { return metric_column(key).value(run_with(m)); }

TEST(Compliance, FiguresMatchTheClosedForms) {
  const Metrics m = run_metrics(1.0, 6.0);
  ASSERT_TRUE(m.transition_time);
  EXPECT_NEAR(*m.transition_time, 6.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.max_any_joint_speed, 2.0);
  EXPECT_DOUBLE_EQ(m.max_any_joint_speed_after_reach, 0.9);  // the bump at 8 s, after reaching at 6 s
  EXPECT_NEAR(m.speed_excess_integral, 2.0, 1e-9);
  EXPECT_NEAR(m.fraction_above_speed_limit, 299.0 / 1001.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.max_speed_ratio, 2.0);
  EXPECT_EQ(speed_compliance(m), Compliance::kExceeded);
  // The metric table's figures, in the reports' units (deg, deg/s).
  EXPECT_NEAR(compliance_column("speed_excess_integral_deg", m), to_degrees(2.0), 1e-9);
  EXPECT_NEAR(compliance_column("max_any_joint_speed_deg_s", m), to_degrees(2.0), 1e-9);
  EXPECT_NEAR(compliance_column("max_any_joint_speed_after_reach_deg_s", m), to_degrees(0.9), 1e-9);
  EXPECT_EQ(compliance_column("speed_limit_compliant", m), 0.0);
  // A limit of 1.5 rad/s: the excess is the top of the trapezoid, 0.5 * (2 - 1.5) * (1 + 2) = 0.75 rad.
  const Metrics higher = run_metrics(1.5, 6.0);
  EXPECT_NEAR(higher.speed_excess_integral, 0.75, 1e-9);
  EXPECT_DOUBLE_EQ(higher.max_speed_ratio, 2.0 / 1.5);
}

TEST(Compliance, ARunThatNeverReachesThePathHasNoSpeedAfterReaching) {
  const Metrics m = run_metrics(1.0, -1);
  EXPECT_FALSE(m.transition_time);
  EXPECT_TRUE(std::isnan(m.max_any_joint_speed_after_reach));
  EXPECT_TRUE(std::isnan(compliance_column("max_any_joint_speed_after_reach_deg_s", m)));
  // The whole-run figures do not need the path.
  EXPECT_DOUBLE_EQ(m.max_any_joint_speed, 2.0);
  EXPECT_NEAR(m.speed_excess_integral, 2.0, 1e-9);
  EXPECT_EQ(speed_compliance(m), Compliance::kExceeded);
}

TEST(Compliance, NoLimitGivesNoVerdict) {
  const Metrics m = run_metrics(0, 6.0);
  EXPECT_DOUBLE_EQ(m.max_any_joint_speed, 2.0);
  EXPECT_TRUE(std::isnan(m.joint_speed_limit));
  EXPECT_TRUE(std::isnan(m.max_speed_ratio));
  EXPECT_TRUE(std::isnan(m.speed_excess_integral));
  EXPECT_TRUE(std::isnan(m.fraction_above_speed_limit));
  EXPECT_EQ(speed_compliance(m), Compliance::kNoLimit);
  EXPECT_STREQ(compliance_name(speed_compliance(m)), "no limit");
  EXPECT_EQ(display_value(metric_column("speed_limit_compliant"), run_with(m)), "no limit");
  const nlohmann::json j = summary_json(run_with(m));
  EXPECT_EQ(j["compliance_verdict"], "no limit");
  EXPECT_TRUE(j["speed_limit_compliant"].is_null());
  EXPECT_TRUE(j["max_speed_ratio"].is_null());
}

// A constant speed over a limit of 2 rad/s: 2.1 rad/s is 1.05 times it exactly (in binary too).
double exactly_at_rule(int) { return 2.0 * kComplianceSpeedFactor; }
double just_above_rule(int) { return std::nextafter(2.0 * kComplianceSpeedFactor, 3.0); }
double at_limit(int) { return 2.0; }

TEST(Compliance, VerdictAtTheBoundary) {
  EXPECT_EQ(speed_compliance(run_metrics(2.0, 1.0, exactly_at_rule)), Compliance::kCompliant);
  EXPECT_EQ(speed_compliance(run_metrics(2.0, 1.0, just_above_rule)), Compliance::kExceeded);
  const Metrics at = run_metrics(2.0, 1.0, at_limit);
  EXPECT_EQ(speed_compliance(at), Compliance::kCompliant);
  EXPECT_EQ(at.speed_excess_integral, 0.0);  // at the limit is not above it
  EXPECT_EQ(at.fraction_above_speed_limit, 0.0);
  // 5 % over the limit for the whole 10 s: 0.1 rad/s x 10 s.
  EXPECT_NEAR(run_metrics(2.0, 1.0, exactly_at_rule).speed_excess_integral, 1.0, 1e-9);
}

TEST(Compliance, SummaryComparisonAndBriefCarryTheFigures) {
  const RunResult r = run_with(run_metrics(1.0, 6.0), "fast");
  const nlohmann::json j = summary_json(r);
  EXPECT_EQ(j["compliance_verdict"], "non-compliant");
  EXPECT_NE(j["compliance_rule"].get<std::string>().find("1.05"), std::string::npos);
  EXPECT_NEAR(j["speed_excess_integral_deg"].get<double>(), to_degrees(2.0), 1e-9);
  EXPECT_NEAR(j["max_any_joint_speed_after_reach_deg_s"].get<double>(), to_degrees(0.9), 1e-9);
  EXPECT_DOUBLE_EQ(j["max_speed_ratio"].get<double>(), 2.0);
  EXPECT_EQ(j["speed_limit_compliant"], 0.0);
  EXPECT_NE(one_line_summary(r).find("speed verdict non-compliant"), std::string::npos) << one_line_summary(r);

  Scene scene;
  scene.name = "s";
  const RunResult kept = run_with(run_metrics(2.0, 1.0, at_limit), "slow");
  const ComparisonTable t = comparison_table(scene, {r, kept});
  bool verdict_row = false, excess_row = false;
  for (const auto& row : t.rows) {
    if (row[0] == metric_column("speed_limit_compliant").label) {
      verdict_row = true;
      EXPECT_EQ(row[1], "non-compliant");
      EXPECT_EQ(row[2], "compliant");
    }
    if (row[0] == metric_column("speed_excess_integral_deg").label) {
      excess_row = true;
      EXPECT_EQ(row[1], fmt::format("{:.3g}", to_degrees(2.0)));
      EXPECT_EQ(row[2], "0");
    }
  }
  EXPECT_TRUE(verdict_row && excess_row);
}

TEST(Compliance, BenchFlagsARunThatNoLongerKeepsTheLimit) {
  const auto bench_of = [](double compliant) {
    Bench b;
    BenchRun r;
    r.scene = "s", r.controller = "c", r.complete = true;
    r.metrics[kBenchComplianceKey] = compliant;
    b.runs.push_back(r);
    return b;
  };
  const BenchComparison worse = compare_benches(bench_of(1), bench_of(0), BenchThresholds{});
  ASSERT_EQ(worse.runs.size(), 1u);
  ASSERT_EQ(worse.runs[0].changes.size(), 1u);
  EXPECT_TRUE(worse.runs[0].changes[0].regression);
  const BenchComparison better = compare_benches(bench_of(0), bench_of(1), BenchThresholds{});
  ASSERT_EQ(better.runs[0].changes.size(), 1u);
  EXPECT_FALSE(better.runs[0].changes[0].regression);
  EXPECT_EQ(display_number(metric_column(kBenchComplianceKey), 0), "non-compliant");
}

// Scene "limited" (1 rad/s): `fast` tracks best but runs at six times the limit; `mid` and `slow`
// keep it. Scene "free" states no limit: the values alone rank, as before.
Metrics league_metrics(double mse, double fastest, double limit) {
  Metrics m;
  m.mse_after_reach_mm2 = mse;
  m.max_any_joint_speed = fastest;
  if (limit > 0) {
    m.joint_speed_limit = limit;
    m.max_speed_ratio = fastest / limit;
  }
  m.step_time_us.median = fastest * 10;  // any distinct figures
  return m;
}

League fast_tracker_breaks_the_limit() {
  League l;
  l.scenes = {{"limited", "", ""}, {"free", "", ""}};
  l.controllers = {"fast", "mid", "slow"};
  l.runs = {run_with(league_metrics(0.001, 6.0, 1.0), "fast"), run_with(league_metrics(0.05, 1.0, 1.0), "mid"),
            run_with(league_metrics(0.1, 0.5, 1.0), "slow"),
            run_with(league_metrics(0.001, 6.0, 0), "fast"), run_with(league_metrics(0.05, 1.0, 0), "mid"),
            run_with(league_metrics(0.1, 0.5, 0), "slow")};
  for (size_t i = 0; i < l.runs.size(); ++i) l.runs[i].scene = l.scenes[i / 3].name;
  return l;
}

TEST(Compliance, LeagueRanksCompliantRunsFirst) {
  const League l = fast_tracker_breaks_the_limit();
  const MetricColumn& mse = metric_column("mse_after_reach_mm2");
  EXPECT_EQ(league_ranks(l, 0, mse), (std::vector<int>{3, 1, 2})) << "the non-compliant best tracker ranks last";
  EXPECT_EQ(league_ranks(l, 1, mse), (std::vector<int>{1, 2, 3})) << "no limit: by value";
  // Whatever the metric: compute time favours `slow`, but only among the compliant.
  EXPECT_EQ(league_ranks(l, 0, metric_column("step_time_us.median")), (std::vector<int>{3, 2, 1}));
  const std::vector<LeagueCompliance> c = league_compliance(l);
  EXPECT_EQ(c[0].kept, 0);
  EXPECT_EQ(c[0].scenes_with_limit, 1);
  EXPECT_DOUBLE_EQ(c[0].largest_speed_ratio, 6.0);
  EXPECT_EQ(c[1].kept, 1);
  EXPECT_DOUBLE_EQ(c[2].largest_speed_ratio, 0.5);
  EXPECT_DOUBLE_EQ(c[0].median_compute_us, 60.0);

  const std::string md = league_markdown(l);
  EXPECT_NE(md.find("Compliance rule: " + compliance_rule()), std::string::npos) << md;
  EXPECT_NE(md.find("| Scenes where the speed limit was kept | 0/1 | 1/1 | 1/1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| Largest excess, fastest joint / limit | 6 | 1 | 0.5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| limited (57.3 deg/s) | **NO** (343.8) | yes (57.3) | yes (28.6) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| free (no limit) | - (343.8) |"), std::string::npos) << md;
  // In the per-scene MSE table the best tracker is not bold on the limited scene.
  EXPECT_NE(md.find("| limited | 0.001 | **0.05** | 0.1 |"), std::string::npos) << md;

  const nlohmann::json j = league_json(l);
  EXPECT_EQ(j["compliance"]["controllers"]["fast"]["scenes_kept"], 0);
  EXPECT_EQ(j["compliance"]["controllers"]["fast"]["largest_speed_ratio"], 6.0);
  EXPECT_EQ(j["compliance"]["controllers"]["fast"]["step_time_us"]["median_over_scenes"], 60.0);
  EXPECT_EQ(j["compliance"]["scenes"]["limited"]["fast"]["verdict"], "non-compliant");
  EXPECT_EQ(j["compliance"]["scenes"]["free"]["fast"]["verdict"], "no limit");
  EXPECT_EQ(j["metrics"]["mse_after_reach_mm2"]["ranks"]["limited"]["mid"], 1);
  EXPECT_EQ(j["compliance"]["rule"], compliance_rule());
}

}  // namespace
}  // namespace armsim
