// The bench (src/report/bench.h, `armsim bench`): the regression check on hand-made benches, and
// the command end to end (each run a child `armsim run`, its figures those of its summary.json).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/report/bench.h>
#include <armsim/report/metric_table.h>
#include "support.h"
#include "runtime.h"

namespace armsim {
namespace {

// A complete run with every metric at 1 (compute 10 us every statistic, sample time 1 ms).
BenchRun bench_run(const std::string& scene, const std::string& controller) {
  BenchRun r;
  r.scene = scene;
  r.controller = controller;
  r.complete = true;
  for (const MetricColumn& c : metric_columns()) r.metrics[c.key] = 1;
  for (const char* k : {"step_time_us.median", "step_time_us.p99", "step_time_us.max"}) r.metrics[k] = 10;
  r.sample_time_s = 1e-3;
  r.peak_rss_mib = 40;
  r.wall_s = 0.5;
  return r;
}

Bench bench_of(std::vector<BenchRun> runs) {
  Bench b;
  b.host = "h";
  b.runs = std::move(runs);
  return b;
}

const MetricChange* change_of(const RunComparison& rc, const std::string& key) {
  for (const MetricChange& c : rc.changes)
    if (c.key == key) return &c;
  return nullptr;
}

// The value `pct` per cent worse than `old` for a lower-is-better metric.
double worse_by(double old, double pct) { return old * (1 + pct / 100); }

TEST(Bench, TrackingKeysAreMetricsOfTheTable) {
  for (const std::string& k : bench_tracking_keys()) EXPECT_NO_THROW(metric_column(k)) << k;
  EXPECT_NO_THROW(metric_column(kBenchComputeKey));
}

TEST(Bench, TrackingRegressionPastTheThresholdIsFlaggedWithinIsNot) {
  const BenchThresholds t;  // the defaults
  const Bench old_bench = bench_of({bench_run("a", "x"), bench_run("a", "y")});
  Bench new_bench = old_bench;
  const double old_mse = old_bench.runs[0].metrics.at("mse_after_reach_mm2");
  new_bench.runs[0].metrics["mse_after_reach_mm2"] = worse_by(old_mse, t.tracking_pct + 1);  // past
  new_bench.runs[1].metrics["mse_after_reach_mm2"] = worse_by(old_mse, t.tracking_pct - 1);  // within
  const BenchComparison cmp = compare_benches(old_bench, new_bench, t);
  ASSERT_EQ(cmp.runs.size(), 2u);
  const MetricChange* past = change_of(cmp.runs[0], "mse_after_reach_mm2");
  const MetricChange* within = change_of(cmp.runs[1], "mse_after_reach_mm2");
  ASSERT_TRUE(past && within);
  EXPECT_NEAR(past->change_pct, t.tracking_pct + 1, 1e-9);
  EXPECT_NEAR(within->change_pct, t.tracking_pct - 1, 1e-9);
  EXPECT_TRUE(past->regression);
  EXPECT_FALSE(within->regression);
  EXPECT_TRUE(cmp.runs[0].regression());
  EXPECT_FALSE(cmp.runs[1].regression());
  EXPECT_TRUE(cmp.regression());
  // Only what changed is listed: one metric per run.
  EXPECT_EQ(cmp.runs[0].changes.size(), 1u);
  // A stricter threshold catches the smaller change as well; a looser one neither.
  EXPECT_TRUE(compare_benches(old_bench, new_bench, {t.tracking_pct - 2, t.compute_pct}).runs[1].regression());
  EXPECT_FALSE(compare_benches(old_bench, new_bench, {t.tracking_pct + 2, t.compute_pct}).regression());
  const std::string md = bench_comparison_markdown(cmp, old_bench, new_bench, "old.json");
  EXPECT_NE(md.find(fmt::format("| a | x | {} |", metric_column("mse_after_reach_mm2").label)), std::string::npos) << md;
  EXPECT_NE(md.find(fmt::format("+{:.1f} %", t.tracking_pct + 1)), std::string::npos) << md;
  EXPECT_NE(md.find("**1 regression**"), std::string::npos) << md;
}

TEST(Bench, ImprovementsAndUngatedMetricsNeverFail) {
  const BenchThresholds t;
  const Bench old_bench = bench_of({bench_run("a", "x")});
  Bench new_bench = old_bench;
  BenchRun& r = new_bench.runs[0];
  r.metrics["rmse_after_reach_mm"] = old_bench.runs[0].metrics.at("rmse_after_reach_mm") / 2;  // better
  r.metrics["control_effort_v2s"] = worse_by(1, 10 * t.tracking_pct);  // not a tracking metric
  r.metrics["real_time_factor"] /= 10;  // slower runs show in compute, judged there
  r.peak_rss_mib *= 3;
  const BenchComparison cmp = compare_benches(old_bench, new_bench, t);
  ASSERT_EQ(cmp.runs.size(), 1u);
  EXPECT_EQ(cmp.runs[0].changes.size(), 4u);
  EXPECT_FALSE(cmp.regression());
  EXPECT_NEAR(change_of(cmp.runs[0], "rmse_after_reach_mm")->change_pct, -50, 1e-9);
}

TEST(Bench, ComputeHasItsOwnThreshold) {
  const BenchThresholds t;
  ASSERT_GT(t.compute_pct, t.tracking_pct + 2);
  const Bench old_bench = bench_of({bench_run("a", "x"), bench_run("a", "y")});
  Bench new_bench = old_bench;
  const double median = old_bench.runs[0].metrics.at(kBenchComputeKey);
  // Past the tracking threshold but within the compute one: not a regression.
  new_bench.runs[0].metrics[kBenchComputeKey] = worse_by(median, t.tracking_pct + 1);
  new_bench.runs[1].metrics[kBenchComputeKey] = worse_by(median, t.compute_pct + 1);
  // The tails are shown, not judged (one slow sample is noise).
  new_bench.runs[0].metrics["step_time_us.max"] *= 100;
  const BenchComparison cmp = compare_benches(old_bench, new_bench, t);
  EXPECT_FALSE(cmp.runs[0].regression());
  EXPECT_TRUE(cmp.runs[1].regression());
  EXPECT_NE(change_of(cmp.runs[1], kBenchComputeKey)->why.find("slower"), std::string::npos);
}

// A slowdown must pass the absolute floor too: two benches of the same code can see ctc's median go
// from 1.6 to 2.2 us (+39 %), which is noise, while 10 -> 12.6 us (+26 %) passes both.
TEST(Bench, ComputeSlowdownsBelowTheFloorAreNoise) {
  const BenchThresholds t;
  Bench old_bench = bench_of({bench_run("a", "x"), bench_run("a", "y")});
  old_bench.runs[0].metrics[kBenchComputeKey] = 1.6;
  Bench new_bench = old_bench;
  new_bench.runs[0].metrics[kBenchComputeKey] = 2.2;
  new_bench.runs[1].metrics[kBenchComputeKey] = 12.6;
  const BenchComparison cmp = compare_benches(old_bench, new_bench, t);
  EXPECT_FALSE(cmp.runs[0].regression()) << change_of(cmp.runs[0], kBenchComputeKey)->why;
  EXPECT_TRUE(cmp.runs[1].regression());
  BenchThresholds no_floor = t;
  no_floor.compute_floor_us = 0;
  EXPECT_TRUE(compare_benches(old_bench, new_bench, no_floor).runs[0].regression());
}

TEST(Bench, RunsInOneBenchOnlyAreListedNotFailures) {
  const Bench old_bench = bench_of({bench_run("a", "x"), bench_run("a", "gone")});
  const Bench new_bench = bench_of({bench_run("b", "x"), bench_run("a", "x")});
  const BenchComparison cmp = compare_benches(old_bench, new_bench, {});
  ASSERT_EQ(cmp.runs.size(), 1u);
  EXPECT_EQ(cmp.runs[0].scene, "a");
  EXPECT_EQ(cmp.runs[0].controller, "x");
  EXPECT_TRUE(cmp.runs[0].changes.empty());
  EXPECT_EQ(cmp.only_old, (std::vector<std::pair<std::string, std::string>>{{"a", "gone"}}));
  EXPECT_EQ(cmp.only_new, (std::vector<std::pair<std::string, std::string>>{{"b", "x"}}));
  EXPECT_FALSE(cmp.regression());
  const std::string md = bench_comparison_markdown(cmp, old_bench, new_bench, "old.json");
  EXPECT_NE(md.find("Only in the old bench (old.json) (not compared): a / gone"), std::string::npos) << md;
  EXPECT_NE(md.find("Only in this bench (not compared): b / x"), std::string::npos) << md;
  EXPECT_NE(md.find("No regression"), std::string::npos) << md;
}

TEST(Bench, LosingAValueOrCompletionIsARegression) {
  const Bench old_bench = bench_of({bench_run("a", "x"), bench_run("a", "y"), bench_run("a", "z")});
  Bench new_bench = old_bench;
  new_bench.runs[0].metrics["transition_time_s"] = NAN;  // no longer reaches the path
  new_bench.runs[1].complete = false;
  new_bench.runs[1].failure = "unstable";
  Bench reached = old_bench;  // the other way round: a value gained is no regression
  reached.runs[2].metrics["transition_time_s"] = NAN;
  const BenchComparison cmp = compare_benches(old_bench, new_bench, {});
  EXPECT_TRUE(change_of(cmp.runs[0], "transition_time_s")->regression);
  EXPECT_TRUE(std::isnan(change_of(cmp.runs[0], "transition_time_s")->change_pct));
  EXPECT_TRUE(cmp.runs[1].regression());
  EXPECT_FALSE(cmp.runs[2].regression());
  EXPECT_FALSE(compare_benches(reached, old_bench, {}).regression());
}

TEST(Bench, JsonRoundTripsAndMalformedFilesNameTheField) {
  Bench b = bench_of({bench_run("a", "x"), bench_run("b", "y")});
  b.runs[1].metrics["transition_time_s"] = NAN;
  b.runs[1].complete = false;
  b.runs[1].failure = "stopped";
  const nlohmann::json j = bench_json(b);
  // Nested like summary.json; the fraction is derived from the inputs.
  EXPECT_EQ(j["runs"][0]["step_time_us"]["median"], 10.0);
  EXPECT_DOUBLE_EQ(j["runs"][0]["compute_fraction_of_sample_time"]["median"].get<double>(),
                   b.runs[0].metrics.at("step_time_us.median") * 1e-6 / b.runs[0].sample_time_s);
  EXPECT_TRUE(j["runs"][1]["transition_time_s"].is_null());
  const Bench back = bench_from_json(j, "f.json");
  ASSERT_EQ(back.runs.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.runs[i].complete, b.runs[i].complete);
    EXPECT_EQ(back.runs[i].failure, b.runs[i].failure);
    EXPECT_EQ(back.runs[i].peak_rss_mib, b.runs[i].peak_rss_mib);
    for (const MetricColumn& c : metric_columns()) {
      const double want = b.runs[i].metrics.at(c.key), got = back.runs[i].metrics.at(c.key);
      EXPECT_TRUE(want == got || (std::isnan(want) && std::isnan(got))) << c.key;
    }
  }
  EXPECT_TRUE(compare_benches(back, b, {}).runs[0].changes.empty());

  const auto expect_refused = [](const nlohmann::json& doc, const std::string& field) {
    try {
      bench_from_json(doc, "old.json");
      ADD_FAILURE() << "accepted; expected an error naming " << field;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("old.json"), std::string::npos) << what;
      EXPECT_NE(what.find(field), std::string::npos) << what;
    }
  };
  expect_refused(nlohmann::json::array(), "top level");
  nlohmann::json bad = j;
  bad.erase("runs");
  expect_refused(bad, "runs");
  bad = j;
  bad["runs"][1]["mse_after_reach_mm2"] = "small";
  expect_refused(bad, "runs[1].mse_after_reach_mm2");
  bad = j;
  bad["runs"][0]["step_time_us"]["median"] = true;
  expect_refused(bad, "runs[0].step_time_us.median");
  bad = j;
  bad["runs"][0].erase("scene");
  expect_refused(bad, "runs[0].scene");
  bad = j;
  bad["runs"][0]["complete"] = "yes";
  expect_refused(bad, "runs[0].complete");
  bad = j;
  bad["runs"][1] = bad["runs"][0];
  expect_refused(bad, "runs[1].controller");
}

TEST(Bench, MarkdownHasATablePerSceneWithEveryMetric) {
  Bench b = bench_of({bench_run("a", "x"), bench_run("a", "y"), bench_run("b", "x")});
  b.runs[2].complete = false;
  b.runs[2].failure = "plant unstable | at 1 s";
  const std::string md = bench_markdown(b);
  EXPECT_NE(md.find("## Bench: 2 scenes x 2 controllers"), std::string::npos) << md;
  EXPECT_NE(md.find("### a\n\n| metric | x | y |"), std::string::npos) << md;
  EXPECT_NE(md.find("### b\n\n| metric | x | y |"), std::string::npos) << md;
  for (const MetricColumn& c : metric_columns()) EXPECT_NE(md.find("| " + c.label + " |"), std::string::npos) << c.label;
  EXPECT_NE(md.find("| Completed | **FAILED** | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("x FAILED: plant unstable \\| at 1 s"), std::string::npos) << md;
  // 10 us of a 1 ms sample: 1 %.
  EXPECT_NE(md.find("| Compute per sample / sample time, median (%) | 1 | 1 |"), std::string::npos) << md;
}

// The command end to end: two scenes, two cheap controllers, short runs.
TEST(Bench, CliMeasuresEachRunInItsOwnProcessAndChecksAgainstAnOldBench) {
  const std::string dir = test::temp_dir("bench_cli");
  const std::string common = "bench rectangle circle --controllers ctc,pid --duration 2 -j 2 -q";
  const test::CommandResult first = test::run_armsim(common + " --out " + dir + "/b1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("## Bench: 2 scenes x 2 controllers"), std::string::npos) << first.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/b1/bench.md"));
  const nlohmann::json bench = nlohmann::json::parse(test::read_file(dir + "/b1/bench.json"));
  EXPECT_GT(bench["host"]["cores"].get<int>(), 0);
  ASSERT_EQ(bench["runs"].size(), 4u);
  for (const nlohmann::json& r : bench["runs"]) {
    const std::string at = dir + "/b1/runs/" + r["scene"].get<std::string>() + "/" + r["controller"].get<std::string>();
    const nlohmann::json summary = nlohmann::json::parse(test::read_file(at + "/summary.json"));
    EXPECT_EQ(r["complete"], true) << at;
    EXPECT_GT(r["peak_rss_mib"].get<double>(), 0) << at;
    EXPECT_GT(r["wall_s"].get<double>(), 0) << at;
    EXPECT_EQ(summary["sim_time_s"], 2.0) << at;
    for (const MetricColumn& c : metric_columns()) {
      const nlohmann::json::json_pointer p("/" + replace_all(c.key, ".", "/"));  // summary.json's nesting
      EXPECT_EQ(r[p], summary[p]) << at << " " << c.key;
    }
    EXPECT_DOUBLE_EQ(r["compute_fraction_of_sample_time"]["p99"].get<double>(),
                     summary["step_time_us"]["p99"].get<double>() * 1e-6 / summary["sample_time_s"].get<double>());
  }

  // Against itself: the tracking metrics are deterministic (the compute threshold is opened wide:
  // the suite runs on a shared machine).
  const std::string wide = " --compute-threshold 100000";
  const test::CommandResult same = test::run_armsim(common + " --compare " + dir + "/b1/bench.json" + wide + " --out " + dir + "/b2");
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(test::read_file(dir + "/b2/compare.md").find("No regression"), std::string::npos);

  // An old bench whose first run had half the MSE: now 100 % worse, past the 10 % default.
  nlohmann::json doctored = bench;
  nlohmann::json& mse = doctored["runs"][0]["mse_after_reach_mm2"];
  ASSERT_TRUE(mse.is_number());
  mse = mse.get<double>() * 0.5;
  const std::string old_file = test::write_temp_file("bench_doctored.json", doctored.dump(2));
  const test::CommandResult worse = test::run_armsim(common + " --compare " + old_file + wide + " --out " + dir + "/b3");
  EXPECT_EQ(worse.exit_code, 1) << worse.output;
  const std::string md = test::read_file(dir + "/b3/compare.md");
  const std::string row = fmt::format("| {} | {} | {} |", doctored["runs"][0]["scene"].get<std::string>(),
                                      doctored["runs"][0]["controller"].get<std::string>(), metric_column("mse_after_reach_mm2").label);
  const size_t at = md.find(row);
  ASSERT_NE(at, std::string::npos) << md;
  EXPECT_NE(md.substr(at, md.find('\n', at) - at).find("+100.0 % | **REGRESSION**"), std::string::npos) << md;
  EXPECT_NE(md.find("**1 regression**"), std::string::npos) << md;
}

TEST(Bench, BadCompareFileExitsTwoBeforeAnyRun) {
  const std::string dir = test::temp_dir("bench_bad");
  nlohmann::json no_scene = {{"runs", {{{"controller", "ctc"}, {"complete", true}}}}};
  const std::string malformed = test::write_temp_file("bench_malformed.json", no_scene.dump());
  const std::string not_json = test::write_temp_file("bench_not_json.json", "{\"runs\": [");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {dir + "/nosuch.json", "nosuch.json"}, {malformed, "runs[0].scene"}, {not_json, "not JSON"}};
  for (const auto& [file, says] : cases) {
    const test::CommandResult r = test::run_armsim("bench rectangle --controllers ctc --duration 1 -q --compare " + file + " --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << file << "\n" << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/out")) << file;
  }
  // A threshold without --compare is refused too.
  EXPECT_EQ(test::run_armsim("bench rectangle --threshold 5 -q --out " + dir + "/out").exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/out"));
}

// SIGINT during a run: the child is passed the signal and marks its run INCOMPLETE; the bench
// keeps the runs so far, lists the others in INCOMPLETE, and writes no table.
TEST(Bench, InterruptedTheRunsSoFarAreKeptAndMarkedIncomplete) {
  const std::string dir = test::temp_dir("cwd");
  // Once ctc's run is written, the oracle nmpc-model (about 30 s) is running: the signal lands in it.
  const test::Outcome r = test::run_and_signal(
      dir, {"bench", "rectangle", "--controllers", "ctc,nmpc-model", "-j", "1", "-q", "--out", "b"}, SIGINT,
      dir + "/b.partial-{pid}/runs/rectangle/ctc/summary.json", 0.5);
  EXPECT_EQ(r.exit_code, 128 + SIGINT) << r.out << r.err;
  EXPECT_TRUE(test::partials(dir).empty());
  ASSERT_TRUE(std::filesystem::exists(dir + "/b/INCOMPLETE")) << r.err;
  const std::string why = test::read_file(dir + "/b/INCOMPLETE");
  EXPECT_NE(why.find("SIGINT"), std::string::npos) << why;
  EXPECT_NE(why.find("rectangle / nmpc-model"), std::string::npos) << why;
  EXPECT_EQ(why.find("rectangle / ctc"), std::string::npos) << why;
  EXPECT_FALSE(std::filesystem::exists(dir + "/b/bench.json"));
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/b/runs/rectangle/ctc/summary.json"))["complete"], true);
  EXPECT_TRUE(std::filesystem::exists(dir + "/b/runs/rectangle/nmpc-model/INCOMPLETE"));
}

}  // namespace
}  // namespace armsim
