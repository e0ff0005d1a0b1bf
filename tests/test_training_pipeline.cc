// The training pipeline end to end: `armsim train` (files, determinism, bad input), the training
// excitations, the shipped default weights near the scenes' operating region, and on-line training
// recovering the one-step prediction after the circle scene's payload is added to the plant.
#include <gtest/gtest.h>

#include <tuple>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include <armsim/neural/neural_model.h>
#include <armsim/neural/neural_training.h>
#include <armsim/arm/plant.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"
#include <armsim/training/training_data.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

const char* const kOutputs[] = {"training_trajectory.csv", "test_predictions.csv", "mu_history.csv", "table1.csv",
                                "table1.json"};

// The circle scene with its model path made absolute and `training` as its [training] table.
std::string circle_copy(const std::string& file, const std::string& training) {
  const std::string text = test::shipped_scene_text("circle");
  return test::write_temp_file(file, text + "\n[training]\n" + training + "\n");
}

TEST(TrainingPipeline, TrainWritesEveryFileAndIsByteIdenticalForTheSameSeed) {
  const std::string scene = circle_copy("short.toml", "duration_s = 40\nmax_epochs = 30");
  const std::string a = test::temp_dir("a"), b = test::temp_dir("b"), c = test::temp_dir("c");
  const test::CommandResult ra = test::run_armsim(fmt::format("train {} --out {}/w.json --seed 3 --csv-dir {}", scene, a, a));
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  // Table 1 with units and the paper's values beside ours; progress on stderr.
  EXPECT_NE(ra.output.find("rad^2"), std::string::npos);
  EXPECT_NE(ra.output.find("(rad/s)^2"), std::string::npos);
  EXPECT_NE(ra.output.find("0.1106"), std::string::npos);
  EXPECT_NE(ra.output.find("epoch"), std::string::npos);
  const test::CommandResult rb = test::run_armsim(fmt::format("train {} --out {}/w.json --seed 3 -q --csv-dir {}", scene, b, b));
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  EXPECT_EQ(rb.output.find("epoch "), std::string::npos) << "--quiet prints no progress";

  const std::string weights = test::read_file(a + "/w.json");
  EXPECT_FALSE(weights.empty());
  EXPECT_EQ(weights, test::read_file(b + "/w.json"));
  for (const char* f : kOutputs) {
    EXPECT_TRUE(fs::is_regular_file(a + "/" + f)) << f;
    EXPECT_EQ(test::read_file(a + "/" + f), test::read_file(b + "/" + f)) << f;
  }
  for (const auto& entry : fs::directory_iterator(a))
    EXPECT_NE(entry.path().extension(), ".partial") << "left behind: " << entry.path();

  // 40 s at 0.2 s: 200 transitions, 201 trajectory rows; 30 test samples (15 %); 6 networks.
  const NeuralModel m = NeuralModel::load(a + "/w.json", 3);
  EXPECT_EQ(m.hidden(), 3);
  const auto lines = [](const std::string& s) { return std::count(s.begin(), s.end(), '\n'); };
  EXPECT_EQ(lines(test::read_file(a + "/training_trajectory.csv")), 1 + 201);
  EXPECT_EQ(lines(test::read_file(a + "/test_predictions.csv")), 1 + 30);
  EXPECT_EQ(lines(test::read_file(a + "/table1.csv")), 1 + 6);
  EXPECT_LE(lines(test::read_file(a + "/mu_history.csv")), 1 + 31);
  const auto table = nlohmann::json::parse(test::read_file(a + "/table1.json"));
  EXPECT_EQ(table["seed"], 3);
  EXPECT_EQ(table["networks"].size(), 6u);
  EXPECT_EQ(table["networks"][3]["unit"], "(rad/s)^2");

  // Another seed, another split and initialisation; --csv-dir puts the figure data elsewhere.
  const test::CommandResult rc =
      test::run_armsim(fmt::format("train {} --out {}/w.json --seed 4 --epochs 5 --csv-dir {}/csv -q", scene, c, c));
  ASSERT_EQ(rc.exit_code, 0) << rc.output;
  EXPECT_NE(test::read_file(c + "/w.json"), weights);
  for (const char* f : kOutputs) EXPECT_TRUE(fs::is_regular_file(c + "/csv/" + f)) << f;
  EXPECT_FALSE(fs::exists(c + "/table1.csv"));
  // Without --csv-dir: the weights alone (the figure data is a megabyte for the PUMA).
  const std::string d = test::temp_dir("d");
  const test::CommandResult rd = test::run_armsim(fmt::format("train {} --out {}/w.json --seed 4 --epochs 2 -q", scene, d));
  ASSERT_EQ(rd.exit_code, 0) << rd.output;
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator{}), 1) << "more than w.json in " << d;
  EXPECT_EQ(rd.output.find("figure data"), std::string::npos) << rd.output;
}

// The shipped weights against what docs/neural.md's commands make here, within a tolerance:
// tests/test_cross_machine.cc (CrossMachine.*ShippedWeights*).

TEST(TrainingPipeline, BadInputExitsWithCode2NamingTheProblem) {
  const std::string dir = test::temp_dir("bad");
  const std::string scene = circle_copy("ok.toml", "duration_s = 10\nmax_epochs = 2");
  const std::string blocker = test::write_temp_file("a_file", "x");
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {"train no_such_scene --out " + dir + "/w.json", "no_such_scene"},
      {"train " + scene + " --out " + blocker + "/w.json", blocker},
      {"train " + scene + " --out " + dir + "/w.json --csv-dir " + blocker + "/csv", blocker},
      {"train " + scene + " --out " + dir + "/w.json --epochs 0", "--epochs"},
      {"train " + scene + " --out " + dir + "/w.json --excitation chirp", "--excitation"},
      {"train " + scene, "--out"},  // no --out and no [training] weights
      {"train " + circle_copy("zero.toml", "max_epochs = 0") + " --out " + dir + "/w.json", "max_epochs"},
      {"train " + circle_copy("typo.toml", "max_epoch = 3") + " --out " + dir + "/w.json", "max_epoch"},
      {"train " + circle_copy("exc.toml", "excitation = \"pulse\"") + " --out " + dir + "/w.json", "excitation"},
  };
  for (const Case& c : cases) {
    const test::CommandResult r = test::run_armsim(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(dir + "/w.json"));
}

TEST(TrainingPipeline, PaperExcitationLeavesThePathRegionAndOperatingPointStaysNearIt) {
  // Why the default weights use the operating-point excitation: eq. (13) open loop drives the arm
  // into its stops for most of the 220 s; the path-holding loop keeps it near the circle.
  const Scene scene = test::shipped_scene("circle");
  TrainingSettings s = read_training_settings(scene);
  const auto near_path = [](const TrainingTrajectory& tr) {
    int n = 0;
    for (Eigen::Index k = 0; k < tr.states.cols(); ++k) {
      const auto q = tr.states.col(k);
      n += std::abs(q[0]) < 0.3 && q[1] > 0.2 && q[1] < 0.7 && q[2] > -2.4 && q[2] < -1.0;
    }
    return static_cast<double>(n) / tr.states.cols();
  };
  const TrainingTrajectory paper = generate_training_trajectory(scene, s);
  s.excitation = TrainingSettings::Excitation::kOperatingPoint;
  const TrainingTrajectory op = generate_training_trajectory(scene, s);
  EXPECT_LT(near_path(paper), 0.05);
  EXPECT_GT(near_path(op), 0.9);
  // ... and never within 0.1 rad of a stop (shoulder -0.785..2.094, elbow -2.793..1.047 rad).
  EXPECT_GT(op.states.row(1).minCoeff(), -0.785 + 0.1);
  EXPECT_LT(op.states.row(1).maxCoeff(), 2.094 - 0.1);
  EXPECT_GT(op.states.row(2).minCoeff(), -2.793 + 0.1);
  EXPECT_LT(op.states.row(2).maxCoeff(), 1.047 - 0.1);
  // It still excites: the voltages vary over several volts on every motor.
  for (int i = 0; i < 3; ++i) {
    const auto v = op.volts.row(i).array();
    EXPECT_GT(std::sqrt((v - v.mean()).square().mean()), 1.5) << "motor " << i;
  }
}

// One-step prediction RMS per state over (x, u) samples against `truth`; printed beside the
// persistence guess x_next = x and the approximate model (a perfect fit of the training data).
Eigen::VectorXd report_rms(const char* what, const NeuralModel& nn, const Eigen::MatrixXd& x,
                           const Eigen::MatrixXd& u, const Eigen::MatrixXd& truth, const Eigen::MatrixXd& approx,
                           Eigen::VectorXd* persistence_rms = nullptr, Eigen::VectorXd* approx_rms = nullptr) {
  Eigen::MatrixXd pred(6, x.cols());
  for (Eigen::Index k = 0; k < x.cols(); ++k) pred.col(k) = nn.predict(x.col(k), u.col(k));
  const auto rms = [](const Eigen::MatrixXd& e) -> Eigen::VectorXd {
    return (e.array().square().rowwise().mean()).sqrt();
  };
  const Eigen::VectorXd r = rms(pred - truth), p = rms(x - truth), a = rms(approx - truth);
  fmt::print("{} ({} samples): one-step RMS error, rad and rad/s\n  {:<6} {:>10} {:>12} {:>12}\n", what, x.cols(),
             "state", "network", "x_next = x", "approximate");
  const char* names[] = {"q1", "q2", "q3", "qdot1", "qdot2", "qdot3"};
  for (int i = 0; i < 6; ++i) fmt::print("  {:<6} {:>10.2e} {:>12.2e} {:>12.2e}\n", names[i], r[i], p[i], a[i]);
  if (persistence_rms) *persistence_rms = p;
  if (approx_rms) *approx_rms = a;
  return r;
}

TEST(TrainingPipeline, DefaultWeightsPredictTheOperatingRegion) {
  // Truth: the nominal arm rolled out over 0.2 s by MuJoCo. Samples: (1) uniform in the region of
  // the circle and rectangle paths, q in [+-0.15, 0.3..0.55, -2.05..-1.25] rad, |qdot| < 0.1 rad/s,
  // u in [0, 9] V; (2) the states and voltages of computed torque on both scenes, every 0.2 s,
  // wherever they are in that region.
  const NeuralModel nn = NeuralModel::load(test::source_path("models/arm3.neural.json"), 3);
  const Scene circle = test::shipped_scene("circle");
  const ModelPtr approx = approximate_model(circle, read_training_settings(circle));
  std::mt19937_64 rng(7);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1p-53; };
  const int K = 400;
  Eigen::MatrixXd x(6, K), u(3, K);
  for (int k = 0; k < K; ++k) {
    x.col(k) << uniform(-0.15, 0.15), uniform(0.3, 0.55), uniform(-2.05, -1.25), uniform(-0.1, 0.1),
        uniform(-0.1, 0.1), uniform(-0.1, 0.1);
    u.col(k) << uniform(0, 9), uniform(0, 9), uniform(0, 9);
  }
  Eigen::VectorXd persistence, floor;
  const Eigen::VectorXd box = report_rms("operating region, uniform", nn, x, u, one_step_rollouts(circle.model.get(), x, u, 0.2),
                                         one_step_rollouts(approx.get(), x, u, 0.2), &persistence, &floor);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LT(box[i], 0.2 * persistence[i]) << "state " << i;
    EXPECT_LT(box[i], 2.0 * floor[i]) << "state " << i;  // as good as the data's own model errors allow
  }

  for (const char* name : {"circle", "rectangle"}) {
    const Scene scene = test::shipped_scene(name);
    const RunResult run = run_scene(scene, "ctc");
    const TimeSeries& ts = run.series;
    const auto every = static_cast<size_t>(std::lround(0.2 / scene.log_interval));
    std::vector<size_t> rows;
    for (size_t i = 0; i < ts.rows(); i += every) {
      const double q1 = ts.at(i, 1), q2 = ts.at(i, 2), q3 = ts.at(i, 3);
      bool in = std::abs(q1) <= 0.15 && q2 >= 0.3 && q2 <= 0.55 && q3 >= -2.05 && q3 <= -1.25;
      for (int j = 0; j < 3; ++j) in = in && std::abs(ts.at(i, 4 + j)) < 0.1;
      if (in) rows.push_back(i);
    }
    ASSERT_GT(rows.size(), 50u) << name;
    Eigen::MatrixXd xs(6, rows.size()), us(3, rows.size());
    for (size_t k = 0; k < rows.size(); ++k) {
      for (int j = 0; j < 6; ++j) xs(j, k) = ts.at(rows[k], 1 + j);
      for (int j = 0; j < 3; ++j) us(j, k) = ts.at(rows[k], 7 + j);
    }
    const Eigen::VectorXd r =
        report_rms(fmt::format("{} path under computed torque", name).c_str(), nn, xs, us,
                   one_step_rollouts(scene.model.get(), xs, us, 0.2), one_step_rollouts(approx.get(), xs, us, 0.2));
    EXPECT_LT(r.head(3).maxCoeff(), 0.01) << name << ": angles within 10 mrad";
    EXPECT_LT(r.tail(3).maxCoeff(), 0.05) << name << ": speeds within 0.05 rad/s";
  }
}

// Mean of v over the samples whose time lies in [from, to).
double window_mean(const std::vector<double>& t, const std::vector<double>& v, double from, double to) {
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < t.size(); ++k)
    if (t[k] >= from && t[k] < to) sum += v[k], ++n;
  return n ? sum / n : NAN;
}

TEST(TrainingPipeline, OnlineTrainingRecoversThePredictionAfterThePayloadIsAdded) {
  // The circle scene's plant, driven every 0.2 s by the path-holding loop of the nominal model (no
  // payload compensation) with small random steps; 8 kg payload at 25 s as in the scene. Each
  // transition is first predicted (a priori error), then learnt (mu = 20, window 1: the paper's).
  // Error: RMS over the six networks of the prediction error in units of each state's one-sample
  // change in the training data (delta_scale), so all states count alike.
  const Scene scene = test::shipped_scene("circle");
  TrainingSettings s = read_training_settings(scene);
  s.wander_deg.setZero();
  s.dither_v = Eigen::Vector3d(1, 1, 0.5);
  PathHoldingExcitation controller(scene, s, scene.model.get());
  Plant plant(scene.plant_model.get());
  plant.reset(controller.reference(0), Eigen::Vector3d::Zero());
  const long per_sample = std::lround(0.2 / plant.timestep());

  NeuralModel adaptive = NeuralModel::load(test::source_path("models/arm3.neural.json"), 3);
  const NeuralModel frozen = adaptive;
  OnlineTrainer trainer(adaptive, OnlineOptions{20.0, 1});
  const Eigen::VectorXd unit = adaptive.scaling().delta_scale;
  std::vector<double> time, adaptive_error, frozen_error;
  for (int k = 0; k < 250; ++k) {
    const double t = 0.2 * k;
    if (t >= 25.0 && plant.payload_mass() == 0) plant.set_payload_mass(8.0);
    Eigen::VectorXd x(6), x_next(6);
    x << plant.q(), plant.qdot();
    const Eigen::Vector3d u = controller.voltages(t, plant.q());
    plant.set_voltages(u);
    for (long i = 0; i < per_sample; ++i) plant.step();
    x_next << plant.q(), plant.qdot();
    time.push_back(t);
    adaptive_error.push_back((adaptive.predict(x, u) - x_next).cwiseQuotient(unit).norm() / std::sqrt(6.0));
    frozen_error.push_back((frozen.predict(x, u) - x_next).cwiseQuotient(unit).norm() / std::sqrt(6.0));
    EXPECT_EQ(trainer.update(adaptive, x, u, x_next), 0) << "t = " << t;
  }
  // Windows: before = the 10 s before the change; just after = its first two transitions; later =
  // from 10 s after the change to the end.
  const double before = window_mean(time, adaptive_error, 15, 25), after = window_mean(time, adaptive_error, 25, 25.4),
               later = window_mean(time, adaptive_error, 35, 50), frozen_later = window_mean(time, frozen_error, 35, 50);
  fmt::print("a priori one-step error (standardised RMS): before {:.3f}, just after {:.3f}, later {:.3f}; "
             "without on-line training: before {:.3f}, just after {:.3f}, later {:.3f}\n", before, after, later,
             window_mean(time, frozen_error, 15, 25), window_mean(time, frozen_error, 25, 25.4), frozen_later);
  EXPECT_GT(after, 5 * before) << "the payload must show in the prediction error";
  EXPECT_LT(later, 0.2 * after) << "on-line training must bring it back down";
  EXPECT_LT(later, 0.2 * frozen_later) << "and do better than the networks left as trained";
}

}  // namespace
}  // namespace armsim
