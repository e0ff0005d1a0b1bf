// The run loop: reproducibility, zero-order hold, events, and computed torque on the shipped scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <armsim/sim/metrics.h>
#include <armsim/report/outputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

TEST(Simulation, ARunTwiceGivesTheSameNumbersBitForBit) {
  const Scene s = test::shipped_scene("circle");
  RunOptions o;
  o.duration = 3;
  const RunResult a = run_scene(s, "ctc", o), b = run_scene(s, "ctc", o);
  ASSERT_EQ(a.series.values.size(), b.series.values.size());
  EXPECT_EQ(0, std::memcmp(a.series.values.data(), b.series.values.data(), a.series.values.size() * sizeof(double)));
  // And so do the files written from them.
  const std::string da = test::temp_dir("a"), db = test::temp_dir("b");
  write_run(a, da);
  write_run(b, db);
  EXPECT_EQ(test::read_file(da + "/timeseries.csv"), test::read_file(db + "/timeseries.csv"));
}

TEST(Simulation, ObserverDoesNotChangeTheRun) {
  const Scene s = test::shipped_scene("rectangle");
  RunOptions plain, observed;
  plain.duration = observed.duration = 1;
  int calls = 0;
  observed.observer = [&](const Plant& p, const PathSample&) { calls += p.time() >= 0; };
  const RunResult a = run_scene(s, "ctc", plain), b = run_scene(s, "ctc", observed);
  EXPECT_EQ(calls, static_cast<int>(b.series.rows()));
  EXPECT_EQ(a.series.values, b.series.values);
}

TEST(Simulation, ControllerOutputIsHeldBetweenSamples) {
  // A 0.2 s sample time on top of the 1 ms physics: logged voltages change only at multiples of 0.2 s.
  Scene s = test::shipped_scene("rectangle");
  auto doc = std::make_shared<toml::table>(*s.document);
  doc->insert_or_assign("controllers", toml::table{{"ctc", toml::table{{"sample_time_s", 0.2}}}});
  s.document = doc;
  RunOptions o;
  o.duration = 2;
  const RunResult r = run_scene(s, "ctc", o);
  EXPECT_EQ(r.controller_samples, 10);
  const int t = r.series.column("t"), v1 = r.series.column("v1");
  int changes = 0;
  for (size_t i = 1; i < r.series.rows(); ++i)
    if (r.series.at(i, v1) != r.series.at(i - 1, v1)) {
      ++changes;
      const double time = r.series.at(i, t);
      EXPECT_NEAR(std::remainder(time, 0.2), 0.0, 1e-9) << "voltage changed at t = " << time;
    }
  EXPECT_GE(changes, 5);
}

TEST(Simulation, PayloadArrivesAtItsTimeAndTheStateStaysContinuous) {
  const Scene s = test::shipped_scene("circle");
  RunOptions o;
  o.duration = 25.5;
  const RunResult r = run_scene(s, "ctc", o);
  const int t = r.series.column("t"), m = r.series.column("payload_kg"), q2 = r.series.column("q2");
  for (size_t i = 1; i < r.series.rows(); ++i) {
    const double time = r.series.at(i, t);
    EXPECT_EQ(r.series.at(i, m), time >= 25.0 - 1e-9 ? 8.0 : 0.0) << time;
    // Joints move at most ~0.6 rad/s: 10 ms apart they differ by far less than 0.05 rad.
    EXPECT_LT(std::abs(r.series.at(i, q2) - r.series.at(i - 1, q2)), 0.05) << time;
  }
}

TEST(Simulation, ComputedTorqueTracksTheRectangleAndLosesTheCircleWhenThePayloadArrives) {
  const RunResult rect = run_scene(test::shipped_scene("rectangle"), "ctc");
  ASSERT_TRUE(rect.metrics.transition_time);
  EXPECT_LT(*rect.metrics.transition_time, 5.0);
  EXPECT_LT(rect.metrics.rmse_after_reach_mm, 1.0);  // exact nominal model, no payload
  const RunResult circle = run_scene(test::shipped_scene("circle"), "ctc");
  const int t = circle.series.column("t"), dp = circle.series.column("dp");
  double worst_before = 0, worst_after = 0;
  for (size_t i = 0; i < circle.series.rows(); ++i) {
    const double time = circle.series.at(i, t), e = circle.series.at(i, dp);
    if (time > 5 && time < 25) worst_before = std::max(worst_before, e);
    if (time > 30) worst_after = std::max(worst_after, e);
  }
  EXPECT_LT(worst_before, 0.001);
  EXPECT_GT(worst_after, 0.05);  // the unknown 8 kg drags the arm off the path (paper, fig. 20)
}

// The metrics of logged samples and controller samples, through the run's accumulator.
Metrics metrics_of(const std::vector<TrackingSample>& samples, const std::vector<Eigen::VectorXd>& volts,
                   double sample_time, double voltage_limit, const std::vector<double>& compute_us, double tolerance,
                   double hold, double settle = 5.0) {
  MetricSettings settings;
  settings.sample_time = sample_time;
  settings.voltage_limit = voltage_limit;
  settings.reach_tolerance = tolerance;
  settings.reach_hold = hold;
  settings.settle_time = settle;
  MetricsAccumulator metrics(settings, 3);
  for (const TrackingSample& s : samples) metrics.log(s, Eigen::Vector3d::Zero());
  for (size_t i = 0; i < volts.size(); ++i) metrics.control(volts[i], compute_us[i]);
  return metrics.metrics(samples.empty() ? 0 : samples.back().time);
}

TEST(Metrics, TransitionTimeIsTheStartOfTheFirstRunThatHolds) {
  std::vector<TrackingSample> s;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i * 0.01;
    // In tolerance briefly at 1.0-1.2 s (too short), then from 3.0 s on except a blip at 6.0-6.1 s.
    const bool inside = (t >= 1.0 && t < 1.2) || (t >= 3.0 && !(t >= 6.0 && t < 6.1));
    s.push_back({t, inside ? 0.001 : 0.01, 0.0, inside ? 0.001 : 0.01});
  }
  const Metrics m = metrics_of(s, {}, 0.2, 12, {}, 0.002, 1.0);
  ASSERT_TRUE(m.transition_time);
  EXPECT_NEAR(*m.transition_time, 3.0, 1e-9);
  // After 3.0 s: 10 of 701 samples at 10 mm, the rest at 1 mm.
  EXPECT_NEAR(m.mse_after_reach_mm2, (10 * 100.0 + 691 * 1.0) / 701, 1e-9);
  EXPECT_NEAR(m.max_error_after_reach_mm, 10.0, 1e-9);
  const Metrics never = metrics_of(s, {}, 0.2, 12, {}, 0.0005, 1.0);
  EXPECT_FALSE(never.transition_time);
  // Whole run (1001 samples): 20 + 691 at 1 mm, 290 at 10 mm; from 5 s (501): 10 at 10 mm.
  // The run that never reaches the path gets the same whole-run and after-settling figures.
  for (const Metrics* r : {&m, &never}) {
    EXPECT_NEAR(r->rmse_whole_run_mm, std::sqrt((290 * 100.0 + 711 * 1.0) / 1001), 1e-9);
    EXPECT_NEAR(r->max_error_whole_run_mm, 10.0, 1e-9);
    EXPECT_NEAR(r->rmse_after_settle_mm, std::sqrt((10 * 100.0 + 491 * 1.0) / 501), 1e-9);
    EXPECT_NEAR(r->max_error_after_settle_mm, 10.0, 1e-9);
  }
  const Metrics late = metrics_of(s, {}, 0.2, 12, {}, 0.002, 1.0, 7.0);  // settled after the blip
  EXPECT_NEAR(late.max_error_after_settle_mm, 1.0, 1e-9);
  EXPECT_TRUE(std::isnan(metrics_of(s, {}, 0.2, 12, {}, 0.002, 1.0, 11.0).rmse_after_settle_mm));
}

TEST(Metrics, EffortAndSaturation) {
  const std::vector<Eigen::VectorXd> v = {Eigen::Vector3d(12, 0, 0), Eigen::Vector3d(1, 2, 2), Eigen::Vector3d(0, -12, 0),
                                          Eigen::Vector3d(0, 0, 0)};
  const Metrics m = metrics_of({}, v, 0.5, 12, {3, 1, 2, 2}, 0.002, 1.0);
  EXPECT_DOUBLE_EQ(m.fraction_at_voltage_limit, 0.5);
  EXPECT_DOUBLE_EQ(m.control_effort_v2s, (144 + 9 + 144) * 0.5);
  EXPECT_DOUBLE_EQ(m.step_time_us.median, 2);
  EXPECT_DOUBLE_EQ(m.step_time_us.max, 3);
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

TEST(Simulation, DisturbanceTorqueActsForItsDurationOnly) {
  std::string text = test::shipped_scene_text("rectangle");
  const Scene plain = load_validated_scene(test::write_temp_file("plain.toml", text));
  text += "\n[[events]]\ntime_s = 2.0\ndisturbance_nm = [0.0, 20.0, 0.0]\nduration_s = 0.5\n";
  const Scene disturbed = load_validated_scene(test::write_temp_file("disturbed.toml", text));
  ASSERT_EQ(disturbed.events.size(), 1u);
  RunOptions o;
  o.duration = 4;
  std::vector<double> applied;  // qfrc_applied on the shoulder at each logged instant
  RunOptions observed = o;
  observed.observer = [&](const Plant& p, const PathSample&) { applied.push_back(p.data()->qfrc_applied[1]); };
  const RunResult a = run_scene(plain, "ctc", o), b = run_scene(disturbed, "ctc", observed);
  const int t = a.series.column("t"), dp = a.series.column("dp");
  double worst_difference_during = 0;
  for (size_t row = 0; row < a.series.rows(); ++row) {
    const double time = a.series.at(row, t);
    if (time < 2.0 - 1e-9) {
      EXPECT_EQ(a.series.at(row, dp), b.series.at(row, dp)) << time;  // identical until it starts
    } else if (time < 2.5) {
      worst_difference_during = std::max(worst_difference_during, std::abs(a.series.at(row, dp) - b.series.at(row, dp)));
    }
    EXPECT_EQ(applied[row], time >= 2.0 - 1e-9 && time < 2.5 - 1e-9 ? 20.0 : 0.0) << time;
  }
  EXPECT_GT(worst_difference_during, 1e-4);  // 20 N m on the shoulder moves the hand measurably
}

}  // namespace
}  // namespace armsim
