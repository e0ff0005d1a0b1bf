// nmpc-rti: the condensed Gauss-Newton QP against finite differences of the least-squares cost
// through the roll-out (networks and MuJoCo oracle), the linearised speed rows against the
// roll-out, the shifted warm start, the voltage box, convergence of repeated iterations to the
// optimum NLopt finds, and the closed loop on the rectangle.
#include <gtest/gtest.h>

#include <nlopt.hpp>

#include <cmath>
#include <random>

#include <armsim/arm/model.h>
#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/controllers/nmpc/neuro_nmpc.h>
#include <armsim/controllers/nmpc/nmpc_rti.h>
#include <armsim/core/units.h>
#include <armsim/neural/neural_model.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

enum class Model { kNeural, kOracle };

struct Rig {
  Scene scene = test::shipped_scene("rectangle");
  ModelPtr nominal = copy_model(scene.model.get());
  ControllerSetup setup = make_controller_setup(scene, "nmpc-rti", nominal.get());
  std::unique_ptr<NmpcRtiController> rti;
  Rig(Model model, NmpcRtiSettings s) {
    std::unique_ptr<PredictionModel> p;
    if (model == Model::kNeural)
      p = std::make_unique<NeuralPrediction>(NeuralModel::load(default_weights_file(setup.model_file), 3),
                                             OnlineOptions{}, false);
    else
      p = std::make_unique<MujocoPrediction>(nominal.get(), s.sample_time, std::min(0.01, s.sample_time));
    rti = std::make_unique<NmpcRtiController>(setup, s, std::move(p));
  }
};

NmpcRtiSettings settings(double sample_time, double horizon, int blocks) {
  NmpcRtiSettings s;
  s.sample_time = sample_time, s.horizon = horizon, s.blocks = blocks;
  return s;
}

Eigen::VectorXd random_state(const Scene& scene, std::mt19937& rng) {
  std::uniform_real_distribution<double> small(-0.05, 0.05);
  Eigen::VectorXd x(6);
  x << scene.q0 + Eigen::Vector3d(small(rng), small(rng), small(rng)), small(rng), small(rng), small(rng);
  return x;
}

Eigen::VectorXd random_plan(int size, double volts, std::mt19937& rng) {
  std::uniform_real_distribution<double> v(-volts, volts);
  Eigen::VectorXd U(size);
  for (int i = 0; i < size; ++i) U[i] = v(rng);
  return U;
}

void check_gauss_newton(Model model, const NmpcRtiSettings& s) {
  Rig rig(model, s);
  NmpcRtiController& c = *rig.rti;
  std::mt19937 rng(7);
  const int nu = 3 * c.blocks();
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::VectorXd x0 = random_state(rig.scene, rng), U = random_plan(nu, 6, rng), last = random_plan(3, 6, rng);
    const double t0 = 1.0 + 0.3 * trial;
    const DenseQp qp = c.linearise(x0, t0, U, last);
    const Eigen::VectorXd r0 = c.residuals();
    // Central differences of the residuals and of the cost.
    const double h = 1e-5;
    Eigen::MatrixXd G(r0.size(), nu);
    Eigen::VectorXd gradient(nu);
    for (int i = 0; i < nu; ++i) {
      Eigen::VectorXd up = U, um = U;
      up[i] += h, um[i] -= h;
      const double cp = c.cost(x0, t0, up, last);
      const Eigen::VectorXd rp = c.residuals();
      const double cm = c.cost(x0, t0, um, last);
      G.col(i) = (rp - c.residuals()) / (2 * h);
      gradient[i] = (cp - cm) / (2 * h);
    }
    const Eigen::MatrixXd H = G.transpose() * G;
    const double scale_g = 1 + gradient.cwiseAbs().maxCoeff(), scale_h = 1 + H.cwiseAbs().maxCoeff();
    EXPECT_LT((qp.g.head(nu) - gradient).cwiseAbs().maxCoeff(), 1e-5 * scale_g) << "trial " << trial;
    EXPECT_LT((qp.H.topLeftCorner(nu, nu) - H).cwiseAbs().maxCoeff(), 1e-5 * scale_h) << "trial " << trial;
    EXPECT_GT(gradient.norm(), 1e-3);
  }
}

TEST(NmpcRti, GaussNewtonModelMatchesFiniteDifferencesNeural) { check_gauss_newton(Model::kNeural, settings(0.2, 1.0, 2)); }
TEST(NmpcRti, GaussNewtonModelMatchesFiniteDifferencesOracle) { check_gauss_newton(Model::kOracle, settings(0.02, 0.3, 4)); }

TEST(NmpcRti, PostureTermMatchesFiniteDifferences) {
  NmpcRtiSettings s = settings(0.2, 1.0, 3);
  s.posture_weight = 50;
  check_gauss_newton(Model::kNeural, s);
}

TEST(NmpcRti, SpeedRowsAreTheRolloutLinearised) {
  Rig rig(Model::kNeural, settings(0.2, 1.0, 2));
  NmpcRtiController& c = *rig.rti;
  std::mt19937 rng(11);
  const int nu = 3 * c.blocks(), rows = 3 * c.steps();
  // Before the first transition the margin is full: half the limit (nmpc_rti.h).
  const Eigen::VectorXd limits = c.speed_limits();
  EXPECT_EQ(limits, Eigen::VectorXd::Constant(3, 0.5 * c.settings().qdot_max));
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd x0 = random_state(rig.scene, rng), U = random_plan(nu, 6, rng), last = Eigen::VectorXd::Zero(3);
    const DenseQp qp = c.linearise(x0, 1.0, U, last);
    const Eigen::VectorXd base = c.predicted_speeds(x0, U);
    const Eigen::VectorXd dU = random_plan(nu, 0.01, rng);
    const Eigen::VectorXd moved = c.predicted_speeds(x0, U + dU);
    for (int j = 0; j < c.steps(); ++j)
      for (int i = 0; i < 3; ++i) {
        const int speed = 3 * j + i, upper = 6 * j + i, lower = 6 * j + 3 + i;
        // Upper row: qdot + S dU - s <= limit, so qdot = limit - its bound; lower: -limit - bound.
        EXPECT_NEAR(limits[i] - qp.constraint_upper[upper], base[speed], 1e-12);
        EXPECT_NEAR(-limits[i] - qp.constraint_lower[lower], base[speed], 1e-12);
        const double predicted = base[speed] + qp.A.row(upper).head(nu).dot(dU);
        EXPECT_NEAR(predicted, moved[speed], 1e-3 * std::abs(moved[speed] - base[speed]) + 1e-9) << speed;
        EXPECT_EQ(qp.A.row(upper).head(nu), qp.A.row(lower).head(nu));
        EXPECT_EQ(qp.A(upper, nu), -1);
        EXPECT_EQ(qp.A(lower, nu), 1);
      }
    EXPECT_GT((moved - base).norm(), 1e-6);
    EXPECT_EQ(qp.A.rows(), 2 * rows);
  }
}

// Expands a block plan to one input per step, shifts it by one step and takes each block's first
// step: the reference the controller's shift is checked against.
Eigen::VectorXd shifted_by_steps(const NmpcRtiController& c, const Eigen::VectorXd& U) {
  std::vector<Eigen::VectorXd> per_step;
  for (int j = 0; j < c.steps(); ++j) per_step.push_back(U.segment(3 * c.block_of_step(j), 3));
  per_step.erase(per_step.begin());
  per_step.push_back(per_step.back());
  Eigen::VectorXd out(U.size());
  for (int j = c.steps() - 1; j >= 0; --j) out.segment(3 * c.block_of_step(j), 3) = per_step[j];
  return out;
}

TEST(NmpcRti, WarmStartIsThePlanShiftedBySample) {
  for (const auto& [horizon, blocks] : {std::pair{1.0, 2}, std::pair{0.5, 4}}) {
    Rig rig(Model::kOracle, settings(0.02, horizon, blocks));
    NmpcRtiController& c = *rig.rti;
    std::mt19937 rng(5);
    const Eigen::VectorXd U = random_plan(3 * blocks, 6, rng);
    EXPECT_EQ(c.shifted(U), shifted_by_steps(c, U));
    EXPECT_NE(c.shifted(U), U);
    // compute() linearises around the shifted plan of the sample before (the QP's box on dU is the
    // voltage box less the linearisation point).
    MeasuredState x{0.5, rig.scene.q0, Eigen::Vector3d::Zero()};
    c.compute(x);
    const Eigen::VectorXd plan = c.plan();
    x.time += 0.02;
    c.compute(x);
    // Its QP's box on dU is the voltage box less the linearisation point.
    const Eigen::VectorXd point = -rig.setup.voltage_limit - c.qp().lower.head(3 * blocks).array();
    EXPECT_LT((point - shifted_by_steps(c, plan)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// From states far off the path and fast, every applied voltage is within the box.
TEST(NmpcRti, AppliedVoltagesStayInTheBox) {
  Rig rig(Model::kNeural, settings(0.02, 0.5, 4));
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> angle(-0.6, 0.6), speed(-3, 3);
  double largest = 0;
  for (int k = 0; k < 40; ++k) {
    MeasuredState x{0.02 * k, rig.scene.q0 + Eigen::Vector3d(angle(rng), angle(rng), angle(rng)),
                    Eigen::Vector3d(speed(rng), speed(rng), speed(rng))};
    const Eigen::VectorXd v = rig.rti->compute(x);
    ASSERT_TRUE(v.allFinite());
    largest = std::max(largest, v.cwiseAbs().maxCoeff());
  }
  EXPECT_LE(largest, rig.setup.voltage_limit);
  EXPECT_GE(largest, 0.99 * rig.setup.voltage_limit) << "the box binds: the test sees it hold";
}

// x_{k+1} = F x_k + G u_k: each joint a damped double integrator driven by its voltage.
class LinearToy : public PredictionModel {
 public:
  explicit LinearToy(double dt) : F_(Eigen::MatrixXd::Identity(6, 6)), G_(Eigen::MatrixXd::Zero(6, 3)) {
    F_.topRightCorner(3, 3) = dt * Eigen::Matrix3d::Identity();
    F_.bottomRightCorner(3, 3) = (1 - 2 * dt) * Eigen::Matrix3d::Identity();
    G_.bottomRows(3) = 0.5 * dt * Eigen::Matrix3d::Identity();
  }
  int joints() const override { return 3; }
  void step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) override {
    x_next = F_ * x + G_ * u;
    if (A) *A = F_;
    if (B) *B = G_;
  }

 private:
  Eigen::MatrixXd F_, G_;
};

struct ToyProblem {
  NmpcRtiController* c;
  Eigen::VectorXd x0, last;
  double t0;
};

double toy_cost(unsigned n, const double* u, double* grad, void* data) {
  auto* p = static_cast<ToyProblem*>(data);
  const Eigen::VectorXd U = Eigen::Map<const Eigen::VectorXd>(u, n);
  if (grad)  // central differences: independent of the controller's own gradient
    for (unsigned i = 0; i < n; ++i) {
      const double h = 1e-6;
      Eigen::VectorXd up = U, um = U;
      up[i] += h, um[i] -= h;
      grad[i] = (p->c->cost(p->x0, p->t0, up, p->last) - p->c->cost(p->x0, p->t0, um, p->last)) / (2 * h);
    }
  return p->c->cost(p->x0, p->t0, U, p->last);
}

// Repeated iterations from one state (no shift) are Gauss-Newton's iterations on the MPC problem:
// they reach the optimum NLopt finds with the cost's gradient, the voltage box active on some inputs.
TEST(NmpcRti, IterationsFromAFixedStateConvergeToTheOptimum) {
  const Scene scene = test::shipped_scene("rectangle");
  ModelPtr nominal = copy_model(scene.model.get());
  const ControllerSetup setup = make_controller_setup(scene, "nmpc-rti", nominal.get());
  NmpcRtiSettings s = settings(0.05, 0.5, 3);
  s.qdot_max = 100;  // rad/s: no speed row binds, the optimum is the box-constrained one
  s.position_weight = 1;  // a well-conditioned problem, so that NLopt's optimum is sharp to 1e-5 V
  NmpcRtiController c(setup, s, std::make_unique<LinearToy>(s.sample_time));
  std::mt19937 rng(2);
  ToyProblem p{&c, random_state(scene, rng), Eigen::VectorXd::Zero(3), 2.0};
  p.x0.tail(3) << 0.6, -0.5, 0.4;  // fast enough that the box binds
  c.set_plan(Eigen::VectorXd::Zero(9), p.last);
  for (int k = 0; k < 60; ++k) c.iterate(p.x0, p.t0);
  nlopt::opt opt(nlopt::LD_SLSQP, 9);
  opt.set_lower_bounds(std::vector<double>(9, -12.0));
  opt.set_upper_bounds(std::vector<double>(9, 12.0));
  opt.set_min_objective(&toy_cost, &p);
  opt.set_xtol_rel(1e-14);
  opt.set_ftol_rel(1e-15);
  opt.set_maxeval(5000);
  std::vector<double> u(9, 0.0);
  double best = 0;
  opt.optimize(u, best);
  const Eigen::VectorXd reference = Eigen::Map<const Eigen::VectorXd>(u.data(), 9);
  EXPECT_LT((c.plan() - reference).cwiseAbs().maxCoeff(), 1e-5) << c.plan().transpose() << "\n" << reference.transpose();
  EXPECT_LE(c.cost(p.x0, p.t0, c.plan(), p.last), best * (1 + 1e-9));
  EXPECT_EQ(c.fallbacks(), 0);
  EXPECT_GE(c.plan().cwiseAbs().maxCoeff(), 12.0 - 1e-9) << "the box binds somewhere";
  // One iteration from the start is not yet there: the test sees convergence, not a one-step solve.
  NmpcRtiController once(setup, s, std::make_unique<LinearToy>(s.sample_time));
  once.set_plan(Eigen::VectorXd::Zero(9), p.last);
  once.iterate(p.x0, p.t0);
  EXPECT_GT((once.plan() - reference).cwiseAbs().maxCoeff(), 1e-4);
}

// The closed loop on the rectangle with the oracle at 20 ms: every applied voltage in the box, the
// joint speeds under 1.05 x the scene's limit after the path is reached, and tracking.
TEST(NmpcRti, ClosedLoopOnTheRectangleHoldsTheLimitAndTracks) {
  const Scene scene = load_validated_scene(test::source_path("models/scenes/rectangle.toml"),
                                           {"controllers.nmpc-rti.sample_time_s=0.02", "controllers.nmpc-rti.horizon_s=0.5",
                                            "controllers.nmpc-rti.blocks=4"});
  const RunResult r = run_scene(scene, "nmpc-rti-model");
  ASSERT_TRUE(r.metrics.transition_time.has_value());
  const TimeSeries& ts = r.series;
  const double limit = 35 * kDegree;
  double fastest = 0;
  for (size_t row = 0; row < ts.rows(); ++row) {
    for (const char* v : {"v1", "v2", "v3"}) ASSERT_LE(std::abs(ts.at(row, ts.column(v))), 12.0);
    if (ts.at(row, ts.column("t")) < *r.metrics.transition_time) continue;
    for (const char* w : {"qd1", "qd2", "qd3"}) fastest = std::max(fastest, std::abs(ts.at(row, ts.column(w))));
  }
  EXPECT_LE(fastest, 1.05 * limit);
  // Measured 0.0016 mm^2 at the defaults (pid 0.0041): the bound leaves a margin of 3.
  EXPECT_LT(r.metrics.mse_after_reach_mm2, 0.005);
}

}  // namespace
}  // namespace armsim
