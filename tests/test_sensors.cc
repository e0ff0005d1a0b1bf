// The scene's [sensors] (issue 10, item 3): each key changes what it should and nothing else, a
// controller sees only the measurement, and an ideal table leaves the paper's runs as they were.
// Most runs use the open-loop `constant` controller, whose truth cannot depend on what it measures,
// and log every physics step (1 ms), so that measured and true series line up step by step.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <set>

#include <armsim/controllers/computed_torque.h>
#include <armsim/core/units.h>
#include <armsim/report/outputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/measurement.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

constexpr double kDt = 0.001;  // arm3.xml's timestep
constexpr int kJoints = 3;

// The rectangle scene logged every step, with `constant` driving all three motors, and the given
// [sensors] table (none if empty).
Scene scene_with(const std::string& sensors, bool log_every_step = true) {
  std::string text = test::shipped_scene_text("rectangle");
  if (log_every_step) text.insert(text.find("\n[path]"), "\nlog_interval_s = 0.001\n");
  text += "\n[controllers.constant]\nvolts = [1.5, -1.0, 0.5]\n";
  if (!sensors.empty()) text += "\n[sensors]\n" + sensors + "\n";
  return load_validated_scene(test::write_temp_file("sensors_scene.toml", text));
}

RunResult run_for(const Scene& s, const std::string& controller, double duration) {
  RunOptions o;
  o.duration = duration;
  return run_scene(s, controller, o);
}

std::vector<double> column(const RunResult& r, const std::string& name) {
  const int c = r.series.column(name);
  EXPECT_GE(c, 0) << "no column " << name;
  std::vector<double> out;
  for (size_t i = 0; c >= 0 && i < r.series.rows(); ++i) out.push_back(r.series.at(i, c));
  return out;
}

std::vector<double> column(const RunResult& r, const char* prefix, int joint) {
  return column(r, prefix + std::to_string(joint + 1));
}

// Every column an ideal run has (the truth, the reference, the voltages), row by row.
void expect_same_truth(const RunResult& ideal, const RunResult& other) {
  ASSERT_EQ(ideal.series.rows(), other.series.rows());
  for (size_t c = 0; c < ideal.series.columns.size(); ++c) {
    ASSERT_EQ(ideal.series.columns[c], other.series.columns[c]);
    EXPECT_EQ(column(ideal, ideal.series.columns[c]), column(other, ideal.series.columns[c])) << ideal.series.columns[c];
  }
}

struct Moments {
  double mean = 0, sd = 0;
};
Moments moments(const std::vector<double>& measured, const std::vector<double>& truth) {
  Moments m;
  const double n = static_cast<double>(measured.size());
  for (size_t i = 0; i < measured.size(); ++i) m.mean += (measured[i] - truth[i]) / n;
  for (size_t i = 0; i < measured.size(); ++i) m.sd += std::pow(measured[i] - truth[i] - m.mean, 2) / (n - 1);
  m.sd = std::sqrt(m.sd);
  return m;
}

TEST(Sensors, AnIdealTableLeavesThePaperScenesSeriesUnchanged) {
  for (const char* name : {"rectangle", "circle"}) {
    const std::string text = test::shipped_scene_text(name);
    const Scene plain = load_validated_scene(test::write_temp_file("plain.toml", text));
    const Scene ideal = load_validated_scene(test::write_temp_file(
        "ideal.toml", text + "\n[sensors]\nq_noise_deg = [0.0, 0.0, 0.0]\nencoder_counts_per_rev = [0, 0, 0]\n"
                             "velocity = \"measured\"\nmeasurement_delay_s = 0.0\nactuation_delay_s = 0\npwm_bits = 0\nseed = 7\n"));
    EXPECT_TRUE(ideal.sensors.ideal());
    const RunResult a = run_for(plain, "ctc", 3), b = run_for(ideal, "ctc", 3);
    EXPECT_EQ(a.series.columns, b.series.columns);
    EXPECT_EQ(a.series.column("qm1"), -1) << "an ideal scene logs no measured columns";
    ASSERT_EQ(a.series.values.size(), b.series.values.size());
    EXPECT_EQ(0, std::memcmp(a.series.values.data(), b.series.values.data(), a.series.values.size() * sizeof(double))) << name;
  }
}

// `key` = sigmas on the measured column `noisy` (truth `truth`): the noise has that sigma and no
// bias, the other measured column `untouched` stays the truth `untouched_truth`.
void expect_noise(const std::string& key, const double (&sigma_deg)[kJoints], const char* noisy, const char* truth,
                  const char* untouched, const char* untouched_truth) {
  const RunResult ideal = run_for(scene_with(""), "constant", 10);
  const RunResult run_noisy = run_for(scene_with(fmt::format("{} = [{}]", key, fmt::join(sigma_deg, ", "))), "constant", 10);
  expect_same_truth(ideal, run_noisy);
  for (int j = 0; j < kJoints; ++j) {
    const Moments m = moments(column(run_noisy, noisy, j), column(run_noisy, truth, j));
    const double n = static_cast<double>(run_noisy.series.rows()), sigma = sigma_deg[j] * kDegree;
    std::cout << key << ", joint " << j + 1 << ": sigma " << sigma_deg[j] << ", measured " << to_degrees(m.sd)
              << " (mean " << to_degrees(m.mean) << ", " << n << " samples)\n";
    EXPECT_NEAR(m.sd, sigma, 0.03 * sigma) << key;  // standard error 1/sqrt(2n) = 0.7 %
    EXPECT_NEAR(m.mean, 0, 4 * sigma / std::sqrt(n) + 1e-300) << key;
    EXPECT_EQ(column(run_noisy, untouched, j), column(run_noisy, untouched_truth, j)) << key << " changed " << untouched;
  }
}

TEST(Sensors, AngleNoiseHasItsSigmaAndTouchesNothingElse) {
  expect_noise("q_noise_deg", {0.1, 0.05, 0.2}, "qm", "q", "qdm", "qd");
}

TEST(Sensors, SpeedNoiseHasItsSigmaAndTouchesNothingElse) {
  expect_noise("qdot_noise_deg_s", {0.5, 1.0, 0.0}, "qdm", "qd", "qm", "q");
}

TEST(Sensors, TheSameSeedGivesTheSameBytesAnotherSeedOthers) {
  const std::string noise = "q_noise_deg = [0.05, 0.05, 0.05]\nqdot_noise_deg_s = [0.2, 0.2, 0.2]\n";
  const RunResult a = run_for(scene_with(noise + "seed = 3", false), "ctc", 2);
  const RunResult b = run_for(scene_with(noise + "seed = 3", false), "ctc", 2);
  const RunResult c = run_for(scene_with(noise + "seed = 4", false), "ctc", 2);
  const std::string da = test::temp_dir("seed_a"), db = test::temp_dir("seed_b"), dc = test::temp_dir("seed_c");
  write_run(a, da);
  write_run(b, db);
  write_run(c, dc);
  const std::string csv = test::read_file(da + "/timeseries.csv");
  EXPECT_NE(csv.find(",qm1,"), std::string::npos) << "the measured columns are written";
  EXPECT_EQ(csv, test::read_file(db + "/timeseries.csv"));
  EXPECT_NE(csv, test::read_file(dc + "/timeseries.csv"));
}

TEST(Sensors, EncoderAnglesAreWholeCountsOfTwoPiOverCountsTimesGear) {
  // arm3.xml's gears are 100, 100 and 10.
  const double counts[kJoints] = {1000, 500, 2000}, gear[kJoints] = {100, 100, 10};
  const Scene s = scene_with("encoder_counts_per_rev = [1000, 500, 2000]");
  const RunResult r = run_for(s, "constant", 5);
  for (int j = 0; j < kJoints; ++j) {
    const double step = 2 * kPi / (counts[j] * gear[j]);
    EXPECT_DOUBLE_EQ(s.sensors.encoder_step_rad[j], step);
    const std::vector<double> qm = column(r, "qm", j), q = column(r, "q", j);
    std::set<double> levels(qm.begin(), qm.end());
    double smallest = INFINITY;
    for (auto it = levels.begin(); std::next(it) != levels.end(); ++it) smallest = std::min(smallest, *std::next(it) - *it);
    std::cout << "joint " << j + 1 << ": count " << step << " rad, smallest measured step " << smallest << " rad over "
              << levels.size() << " levels\n";
    ASSERT_GT(levels.size(), 20u) << "the joint must move across many counts";
    EXPECT_NEAR(smallest, step, 1e-9 * step);
    for (size_t i = 0; i < qm.size(); ++i) {
      EXPECT_NEAR(qm[i] / step, std::round(qm[i] / step), 1e-6) << "not a whole count at row " << i;
      EXPECT_LE(std::abs(qm[i] - q[i]), 0.5 * step * (1 + 1e-9)) << "not the nearest count at row " << i;
    }
    EXPECT_EQ(column(r, "qdm", j), column(r, "qd", j)) << "a measured speed is not quantised";
  }
}

TEST(Sensors, DifferentiatedSpeedOnARampIsTheStatedLowPass) {
  SensorSettings s;
  s.velocity = VelocitySource::kDifferentiated;
  s.velocity_cutoff_hz = 20;
  const double w = 0.3, alpha = kDt / (kDt + 1 / (2 * kPi * 20));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  SensorModel m(s, kDt, zero, zero);
  EXPECT_EQ(m.qdot()[0], 0.0) << "the filter starts at rest";
  for (int k = 1; k <= 200; ++k) {
    m.observe(Eigen::VectorXd::Constant(1, w * k * kDt), Eigen::VectorXd::Constant(1, w));
    EXPECT_NEAR(m.qdot()[0], w * (1 - std::pow(1 - alpha, k)), 1e-9) << "step " << k;
  }
}

TEST(Sensors, DifferentiatedSpeedFollowsTheFilterOfTheQuantisedAngleInARun) {
  const Scene s = scene_with("encoder_counts_per_rev = [1000, 1000, 1000]\nvelocity = \"differentiated\"\nvelocity_cutoff_hz = 30");
  const RunResult r = run_for(s, "constant", 3);
  const double tau = 1 / (2 * kPi * 30), alpha = kDt / (kDt + tau);
  for (int j = 0; j < kJoints; ++j) {
    const std::vector<double> qm = column(r, "qm", j), qdm = column(r, "qdm", j), qd = column(r, "qd", j);
    double y = 0, worst = 0, max_accel = 0;
    EXPECT_EQ(qdm[0], 0.0);
    for (size_t i = 1; i < qm.size(); ++i) {
      y += alpha * ((qm[i] - qm[i - 1]) / kDt - y);
      EXPECT_NEAR(qdm[i], y, 1e-9) << "row " << i;
      max_accel = std::max(max_accel, std::abs(qd[i] - qd[i - 1]) / kDt);
      if (i > 100) worst = std::max(worst, std::abs(qdm[i] - qd[i]));  // after the filter's start from rest
    }
    // Off the truth by the filter's lag (tau times the acceleration) plus the counts' ripple: each
    // sample's rounding error (half a count) enters the difference twice, through gain alpha / dt.
    const double step = s.sensors.encoder_step_rad[j], bound = tau * max_accel + alpha * step / kDt;
    std::cout << "joint " << j + 1 << ": differentiated speed within " << worst << " rad/s of the truth (bound "
              << bound << " rad/s: lag " << tau * max_accel << " + ripple " << alpha * step / kDt << ")\n";
    EXPECT_LT(worst, bound);
  }
}

TEST(Sensors, MeasurementDelayShiftsTheTruthByWholeSteps) {
  const RunResult r = run_for(scene_with("measurement_delay_s = 0.005"), "ctc", 2);
  for (int j = 0; j < kJoints; ++j)
    for (const auto& [measured, truth] : {std::pair{"qm", "q"}, std::pair{"qdm", "qd"}}) {
      const std::vector<double> m = column(r, measured, j), t = column(r, truth, j);
      for (size_t i = 0; i < m.size(); ++i) EXPECT_EQ(m[i], t[i < 5 ? 0 : i - 5]) << measured << j + 1 << " row " << i;
    }
}

TEST(Sensors, ActuationDelayAppliesTheComputedVoltageWholeStepsLater) {
  const RunResult r = run_for(scene_with("actuation_delay_s = 0.003"), "ctc", 2);
  for (int j = 0; j < kJoints; ++j) {
    const std::vector<double> applied = column(r, "v", j), computed = column(r, "vc", j);
    for (size_t i = 0; i < applied.size(); ++i) EXPECT_EQ(applied[i], i < 3 ? 0.0 : computed[i - 3]) << "row " << i;
    EXPECT_EQ(column(r, "qm", j), column(r, "q", j)) << "an actuation delay is not a measurement one";
  }
}

TEST(Sensors, PwmVoltagesLieOnTheGridOfTwoToTheBitsLevels) {
  for (const int bits : {1, 4, 8}) {
    const RunResult r = run_for(scene_with("pwm_bits = " + std::to_string(bits)), "ctc", 2);
    const double levels = std::ldexp(1.0, bits) - 1, limit = 12;
    std::set<double> used;
    for (int j = 0; j < kJoints; ++j)
      for (const char* prefix : {"v", "vc"})
        for (const double v : column(r, prefix, j)) {
          const double level = (v / limit + 1) * levels / 2;  // v = -L + level · 2L/levels
          EXPECT_NEAR(level, std::round(level), 1e-9) << bits << " bits: " << v << " V is off the grid";
          EXPECT_LE(std::abs(v), limit);
          used.insert(v);
        }
    std::cout << bits << " bits: resolution " << 2 * limit / levels << " V, " << used.size() << " levels used\n";
    if (bits == 1) {
      EXPECT_EQ(used, (std::set<double>{-12.0, 12.0}));
    }
  }
  // Nearest level: at most half a step away.
  SensorSettings s;
  s.pwm_bits = 8;
  const ActuatorModel drive(s, 12);
  for (double v = -12; v <= 12; v += 0.01) EXPECT_LE(std::abs(drive.quantise(Eigen::VectorXd::Constant(1, v))[0] - v), 12.0 / 255 + 1e-12);
}

TEST(Sensors, TheControllerSeesTheMeasurementNeverTheTruth) {
  const Scene s = scene_with("q_noise_deg = [0.2, 0.2, 0.2]\nqdot_noise_deg_s = [1.0, 1.0, 1.0]", false);
  SceneStepper stepper(s, "ctc");
  // The same controller fed by hand: with the stepper's measurement it must give the stepper's voltages.
  const ModelPtr nominal = copy_model(s.model.get());
  ComputedTorqueController twin(make_controller_setup(s, "ctc", nominal.get()));
  ComputedTorqueController fed_truth(make_controller_setup(s, "ctc", nominal.get()));
  Eigen::VectorXd q, qdot;
  int samples = 0, truth_would_differ = 0;
  for (int k = 0; k < 300; ++k) {
    stepper.read_sensors(q, qdot);
    const Eigen::VectorXd true_q = stepper.plant().q(), true_qdot = stepper.plant().qdot();
    if (stepper.prepare()) {
      ++samples;
      const MeasuredState& got = stepper.measured();
      EXPECT_EQ(got.q, q);
      EXPECT_EQ(got.qdot, qdot);
      for (int j = 0; j < kJoints; ++j) {
        EXPECT_NE(got.q[j], true_q[j]);
        EXPECT_NE(got.qdot[j], true_qdot[j]);
      }
      EXPECT_EQ(twin.compute(got), stepper.applied_voltages());
      truth_would_differ += fed_truth.compute(MeasuredState{got.time, true_q, true_qdot}) != stepper.applied_voltages();
    }
    stepper.advance();
  }
  EXPECT_EQ(samples, 300);
  EXPECT_EQ(truth_would_differ, samples);
}

}  // namespace
}  // namespace armsim
