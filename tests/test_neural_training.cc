#include <armsim/neural/neural_training.h>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include <armsim/training/excitation.h>

namespace armsim {
namespace {

// A stand-in for the arm (no MuJoCo here): three motor-driven joints, each a first-order velocity
// response to its voltage (0.34 rad/s at 12 V, time constant 0.3 s) with smooth coupling terms,
// integrated by RK4 at 10 ms and sampled every 0.2 s. `gain` scales the motors (a "payload").
struct ToyArm {
  double gain = 1.0;
  Eigen::Matrix<double, 6, 1> derivative(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Vector3d& u) const {
    const Eigen::Vector3d q = x.head<3>(), qd = x.tail<3>();
    Eigen::Vector3d qdd;
    qdd(0) = (gain * 0.0283 * u(0) - qd(0)) / 0.3;
    qdd(1) = (gain * 0.0283 * u(1) - qd(1)) / 0.3 - 0.3 * std::tanh(q(1) - 1.0) - 0.05 * std::sin(q(2));
    qdd(2) = (gain * 0.0283 * u(2) - qd(2)) / 0.3 - 0.2 * std::tanh(q(1) + q(2)) - 0.5 * qd(0) * qd(1);
    Eigen::Matrix<double, 6, 1> d;
    d << qd, qdd;
    return d;
  }
  Eigen::VectorXd step(const Eigen::VectorXd& x0, const Eigen::Vector3d& u, double dt = 0.2) const {
    Eigen::Matrix<double, 6, 1> x = x0;
    const double h = 0.01;
    for (int k = 0; k < static_cast<int>(std::lround(dt / h)); ++k) {
      const auto k1 = derivative(x, u), k2 = derivative(x + 0.5 * h * k1, u),
                 k3 = derivative(x + 0.5 * h * k2, u), k4 = derivative(x + h * k3, u);
      x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return x;
  }
  // The paper's experiment: eq. (13) for 220 s at 0.2 s (1100 transitions).
  TransitionData excite(double duration = 220.0, double dt = 0.2) const {
    const int K = static_cast<int>(std::lround(duration / dt));
    Eigen::MatrixXd states(6, K + 1), volts(3, K);
    states.col(0).setZero();
    for (int k = 0; k < K; ++k) {
      volts.col(k) = paper_excitation_voltage(k * dt);
      states.col(k + 1) = step(states.col(k), volts.col(k), dt);
    }
    return transitions_from_trajectory(states, volts);
  }
};

// Variance of each state's one-sample change: the MSE of always predicting the mean change.
Eigen::VectorXd change_variance(const TransitionData& d) {
  const Eigen::MatrixXd delta = d.x_next - d.x;
  return (delta.colwise() - delta.rowwise().mean()).array().square().rowwise().mean();
}

TEST(TransitionData, FromTrajectory) {
  Eigen::MatrixXd states(2, 4), volts(1, 3);
  states << 0, 1, 2, 3, 10, 11, 12, 13;
  volts << 5, 6, 7;
  const TransitionData d = transitions_from_trajectory(states, volts);
  ASSERT_EQ(d.size(), 3);
  EXPECT_EQ(d.x.col(1), states.col(1));
  EXPECT_EQ(d.x_next.col(1), states.col(2));
  EXPECT_EQ(d.u(0, 2), 7);
  EXPECT_THROW(transitions_from_trajectory(states, Eigen::MatrixXd(1, 2)), std::invalid_argument);
}

TEST(FitScaling, MeanAndStandardDeviation) {
  TransitionData d{Eigen::MatrixXd(2, 3), Eigen::MatrixXd(1, 3), Eigen::MatrixXd(2, 3)};
  d.x << 1, 2, 3, 5, 5, 5;
  d.u << -1, 0, 1;
  d.x_next << 2, 4, 6, 5, 5, 5;
  const ModelScaling s = fit_scaling(d);
  EXPECT_DOUBLE_EQ(s.state_offset(0), 2.0);
  EXPECT_DOUBLE_EQ(s.state_scale(0), 1.0);  // sample std of 1, 2, 3
  EXPECT_DOUBLE_EQ(s.state_scale(1), 1.0);  // constant: 1, not 0
  EXPECT_DOUBLE_EQ(s.voltage_scale(0), 1.0);
  EXPECT_DOUBLE_EQ(s.delta_offset(0), 2.0);  // changes 1, 2, 3
  EXPECT_DOUBLE_EQ(s.delta_offset(1), 0.0);
}

class OfflineTraining : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new TransitionData(ToyArm{}.excite());
    model_ = new NeuralModel(3, 3);
    report_ = new OfflineReport(train_offline(*model_, *data_));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete model_;
    delete data_;
  }
  static TransitionData* data_;
  static NeuralModel* model_;
  static OfflineReport* report_;
};
TransitionData* OfflineTraining::data_ = nullptr;
NeuralModel* OfflineTraining::model_ = nullptr;
OfflineReport* OfflineTraining::report_ = nullptr;

TEST_F(OfflineTraining, LearnsTheOneStepDynamics) {
  ASSERT_EQ(data_->size(), 1100);
  ASSERT_EQ(report_->networks.size(), 6u);
  const Eigen::VectorXd variance = change_variance(*data_);
  for (int i = 0; i < 6; ++i) {
    const NetworkTrainingReport& r = report_->networks[i];
    // Explains > 99% of the variance of the state change, on held-out samples too.
    EXPECT_LT(r.test_mse, 0.01 * variance(i)) << "network " << i << " stop: " << to_string(r.lm.stop);
    EXPECT_LT(r.train_mse, 0.01 * variance(i)) << "network " << i;
    // The report is in the state's units and agrees with the model's own predictions.
    EXPECT_NEAR(r.test_mse, network_mse(*model_, i, *data_, report_->split.test), 1e-12 * variance(i));
    EXPECT_GT(r.lm.history.size(), 2u);
  }
}

TEST_F(OfflineTraining, HistoryFollowsTheMuRule) {
  for (const NetworkTrainingReport& r : report_->networks) {
    EXPECT_EQ(r.lm.history.front().mu, 1e-3);
    for (std::size_t k = 1; k < r.lm.history.size(); ++k) {
      const LmEpoch& e = r.lm.history[k];
      if (r.lm.stop == LmStop::kMuMax && k + 1 == r.lm.history.size()) continue;
      EXPECT_NEAR(e.mu, r.lm.history[k - 1].mu * std::pow(10.0, e.rejected_steps - 1), 1e-9 * e.mu);
    }
  }
}

TEST_F(OfflineTraining, ProgressSeesEveryEpochInStateUnitsAndChangesNothing) {
  NeuralModel again(3, 3);
  OfflineOptions o;
  std::vector<std::vector<LmEpoch>> seen(6);
  int raw_calls = 0;
  o.lm.on_epoch = [&](const LmEpoch&) { ++raw_calls; };  // standardised units, still called
  o.progress = [&](int network, const LmEpoch& e) { seen.at(network).push_back(e); };
  const OfflineReport r = train_offline(again, *data_, o);
  std::size_t total = 0;
  for (int i = 0; i < 6; ++i) {
    const std::vector<LmEpoch>& history = report_->networks[i].lm.history;
    ASSERT_EQ(seen[i].size(), history.size()) << "network " << i;
    total += history.size();
    for (std::size_t k = 0; k < history.size(); ++k) {
      EXPECT_EQ(seen[i][k].epoch, history[k].epoch);
      EXPECT_EQ(seen[i][k].mu, history[k].mu);
      EXPECT_DOUBLE_EQ(seen[i][k].train_mse, history[k].train_mse);
      EXPECT_DOUBLE_EQ(seen[i][k].validation_mse, history[k].validation_mse);
    }
    EXPECT_EQ(again.weights(i), model_->weights(i));
  }
  EXPECT_EQ(static_cast<std::size_t>(raw_calls), total);
}

TEST_F(OfflineTraining, IsDeterministic) {
  NeuralModel again(3, 3);
  const OfflineReport r = train_offline(again, *data_);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(again.weights(i), model_->weights(i));
    EXPECT_EQ(r.networks[i].test_mse, report_->networks[i].test_mse);
  }
}

TEST_F(OfflineTraining, OnlineAdaptationTracksAPayloadChange) {
  // The plant's motors lose 30% of their gain; the on-line LM (mu = 20) should cut the one-step
  // prediction error far below that of the frozen off-line model.
  const TransitionData changed = ToyArm{0.7}.excite(120.0);
  NeuralModel adaptive = *model_;
  OnlineTrainer trainer(adaptive);
  double frozen_error = 0, adaptive_error = 0;
  for (Eigen::Index k = 0; k < changed.size(); ++k) {
    const Eigen::VectorXd x = changed.x.col(k), u = changed.u.col(k), x_next = changed.x_next.col(k);
    if (k >= changed.size() / 2) {  // score the second half, after some adaptation
      frozen_error += (model_->predict(x, u) - x_next).tail(3).squaredNorm();
      adaptive_error += (adaptive.predict(x, u) - x_next).tail(3).squaredNorm();
    }
    ASSERT_EQ(trainer.update(adaptive, x, u, x_next), 0);
  }
  EXPECT_LT(adaptive_error, 0.1 * frozen_error) << adaptive_error << " vs " << frozen_error;
}

// ---- on-line LM -------------------------------------------------------------------------------

NeuralModel seeded_model() {
  NeuralModel m(3, 3);
  m.set_scaling(fit_scaling(ToyArm{}.excite(40.0)));
  m.initialize_weights(4);
  return m;
}

TEST(OnlineTrainer, OneStepReducesTheErrorOfThatSample) {
  NeuralModel m = seeded_model();
  const ToyArm arm;
  Eigen::VectorXd x(6);
  x << 0.1, -0.2, 0.3, 0.05, -0.1, 0.02;
  const Eigen::Vector3d u(6, -3, 9);
  const Eigen::VectorXd x_next = arm.step(x, u);
  const Eigen::VectorXd before = (m.predict(x, u) - x_next).cwiseAbs();
  OnlineTrainer trainer(m);  // mu = 20, window 1
  EXPECT_EQ(trainer.update(m, x, u, x_next), 0);
  const Eigen::VectorXd after = (m.predict(x, u) - x_next).cwiseAbs();
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(trainer.status(i), OnlineStatus::kUpdated);
    EXPECT_LT(after(i), before(i)) << "network " << i;
  }
}

TEST(OnlineTrainer, SingleSampleClosedFormIsTheLmStep) {
  // dw = (J^T J + mu I)^-1 J^T e, in the network's standardised units.
  NeuralModel m = seeded_model();
  Eigen::VectorXd x(6);
  x << 0.1, -0.2, 0.3, 0.05, -0.1, 0.02;
  const Eigen::Vector3d u(6, -3, 9);
  const Eigen::VectorXd x_next = ToyArm{}.step(x, u);
  const int i = 4, p = m.weights_per_network();
  Eigen::VectorXd J(p);
  const double e = (x_next(i) - m.weight_jacobian(i, x, u, J)) / m.scaling().delta_scale(i);
  J /= m.scaling().delta_scale(i);
  const Eigen::VectorXd dw = (J * J.transpose() + 20.0 * Eigen::MatrixXd::Identity(p, p)).ldlt().solve(J * e);
  const Eigen::VectorXd expected = m.weights(i) + dw;
  OnlineTrainer trainer(m);
  trainer.add_transition(x, u, x_next);
  ASSERT_EQ(trainer.update_network(m, i), OnlineStatus::kUpdated);
  EXPECT_LT((m.weights(i) - expected).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(OnlineTrainer, WindowStepIsTheLmStepOnTheNewestSamples) {
  NeuralModel m = seeded_model();
  const TransitionData d = ToyArm{}.excite(4.0);  // 20 transitions
  const int window = 4, i = 1, p = m.weights_per_network();
  OnlineTrainer trainer(m, {5.0, window});
  for (Eigen::Index k = 0; k < d.size(); ++k) trainer.add_transition(d.x.col(k), d.u.col(k), d.x_next.col(k));
  EXPECT_EQ(trainer.window_fill(), window);
  // Reference: the p x p form on the last `window` transitions.
  Eigen::MatrixXd J(window, p);
  Eigen::VectorXd e(window), g(p);
  for (int r = 0; r < window; ++r) {
    const Eigen::Index k = d.size() - window + r;
    e(r) = (d.x_next(i, k) - m.weight_jacobian(i, d.x.col(k), d.u.col(k), g)) / m.scaling().delta_scale(i);
    J.row(r) = g.transpose() / m.scaling().delta_scale(i);
  }
  const Eigen::VectorXd expected =
      m.weights(i) + (J.transpose() * J + 5.0 * Eigen::MatrixXd::Identity(p, p)).ldlt().solve(J.transpose() * e);
  ASSERT_EQ(trainer.update_network(m, i), OnlineStatus::kUpdated);
  EXPECT_LT((m.weights(i) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(OnlineTrainer, NonFiniteStepIsRejectedAndWeightsKept) {
  NeuralModel m = seeded_model();
  const NeuralModel before = m;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(6), x_next = Eigen::VectorXd::Zero(6);
  x_next(2) = std::nan("");
  OnlineTrainer trainer(m);
  EXPECT_EQ(trainer.update(m, x, Eigen::Vector3d(1, 2, 3), x_next), 1);
  EXPECT_EQ(trainer.status(2), OnlineStatus::kRejected);
  EXPECT_EQ(trainer.status(1), OnlineStatus::kUpdated);
  EXPECT_EQ(m.weights(2), before.weights(2));
  // An infinite input poisons every network.
  NeuralModel m2 = seeded_model();
  OnlineTrainer t2(m2);
  x(0) = INFINITY;
  EXPECT_EQ(t2.update(m2, x, Eigen::Vector3d(1, 2, 3), Eigen::VectorXd::Zero(6)), 6);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(m2.weights(i), before.weights(i));
}

TEST(OnlineTrainer, SingularSystemWithZeroMuIsRejected) {
  // mu = 0 and the same transition twice: J J^T is singular.
  NeuralModel m = seeded_model();
  const NeuralModel before = m;
  OnlineTrainer trainer(m, {0.0, 2});
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(6, 0.1), x_next = Eigen::VectorXd::Constant(6, 0.12);
  trainer.add_transition(x, Eigen::Vector3d(1, 2, 3), x_next);
  trainer.add_transition(x, Eigen::Vector3d(1, 2, 3), x_next);
  EXPECT_EQ(trainer.update(m), 6);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(m.weights(i), before.weights(i));
  EXPECT_EQ(OnlineTrainer(m).update_network(m, 0), OnlineStatus::kNoData);
}

}  // namespace
}  // namespace armsim
