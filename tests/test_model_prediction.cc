// nmpc-model's prediction (MujocoPrediction): x_next is the roll-out of mj_step calls on the
// nominal model with built-in affine motors and the implicit integrator (rebuilt here from the
// motor equations, bit for bit), and A = dx_next/dx, B = dx_next/du, chained from the substeps'
// linearisations, agree with central differences of that roll-out, on the paper's arm and the
// PUMA, at states with nonzero velocity, through the cache as well.
#include <gtest/gtest.h>

#include <cmath>

#include <armsim/arm/model.h>
#include <armsim/arm/motor.h>
#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

// The reference: the motors of eq. (5) as MuJoCo's built-in affine actuators, mj_step roll-out.
class Rollout {
 public:
  Rollout(const mjModel* nominal, double sample_time, double timestep) : model_(copy_model(nominal)) {
    mjModel* m = model_.get();
    for (int i = 0; i < m->nu; ++i) {
      const MotorParams p = motor_params(m, i);
      m->actuator_gaintype[i] = mjGAIN_FIXED;
      m->actuator_biastype[i] = mjBIAS_AFFINE;
      std::fill(m->actuator_gainprm + i * mjNGAIN, m->actuator_gainprm + (i + 1) * mjNGAIN, 0.0);
      std::fill(m->actuator_biasprm + i * mjNBIAS, m->actuator_biasprm + (i + 1) * mjNBIAS, 0.0);
      m->actuator_gainprm[i * mjNGAIN] = p.KT / p.Ra;
      m->actuator_biasprm[i * mjNBIAS + 2] = -(p.Bm + p.KE * p.KT / p.Ra);
      m->actuator_ctrllimited[i] = 0;
    }
    m->opt.integrator = mjINT_IMPLICIT;
    substeps_ = std::max(1L, std::lround(sample_time / timestep));
    m->opt.timestep = sample_time / substeps_;
    data_ = make_data(m);
  }
  Eigen::VectorXd operator()(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    const int n = model_->nv;
    mjData* d = data_.get();
    mj_resetData(model_.get(), d);
    Eigen::Map<Eigen::VectorXd>(d->qpos, n) = x.head(n);
    Eigen::Map<Eigen::VectorXd>(d->qvel, n) = x.tail(n);
    Eigen::Map<Eigen::VectorXd>(d->ctrl, model_->nu) = u;
    for (int k = 0; k < substeps_; ++k) mj_step(model_.get(), d);
    Eigen::VectorXd out(2 * n);
    out << Eigen::Map<const Eigen::VectorXd>(d->qpos, n), Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
    return out;
  }

 private:
  ModelPtr model_;
  DataPtr data_;
  int substeps_ = 1;
};

struct Case {
  const char* scene;
  double speed;  // rad/s scale of the start velocities
};

// Tolerance on |analytic - central difference| per entry, relative to 1 + |entry|. The central
// differences (steps 1e-6 rad, rad/s and 1e-5 V) carry truncation ~1e-12 and rounding ~1e-16 / 1e-6;
// the analytic side's position part has forward-difference errors ~1e-7 relative per substep on
// terms of size dt^2 / M. Measured worst: 1.3e-8 (arm3), 6.6e-9 (PUMA); 1e-7 leaves a margin of 8x
// and is 1e-4 of the entries that matter (~1e-3 .. 1).
constexpr double kTolerance = 1e-7;

class ModelPrediction : public ::testing::TestWithParam<Case> {};

TEST_P(ModelPrediction, MatchesTheRolloutAndItsCentralDifferences) {
  const Scene scene = load_validated_scene(test::source_path(std::string("models/scenes/") + GetParam().scene + ".toml"));
  ModelPtr nominal = copy_model(scene.model.get());
  const ControllerSetup setup = make_controller_setup(scene, "nmpc-model", nominal.get());
  const NmpcSettings settings = read_nmpc_settings(setup.params, nominal->nu);
  MujocoPrediction prediction(nominal.get(), settings.sample_time, settings.prediction_timestep);
  Rollout reference(nominal.get(), settings.sample_time, settings.prediction_timestep);
  const int n = nominal->nu;
  ASSERT_EQ(prediction.joints(), n);

  int compared = 0;
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd x(2 * n), u(n);
    for (int i = 0; i < n; ++i) {
      x[i] = scene.q0[i] + 0.05 * std::sin(1.0 + i + 3 * trial);
      // Trial 0 starts at rest: the joints' dry friction then holds in its quadratic zone.
      x[n + i] = trial == 0 ? 0.0 : GetParam().speed * std::cos(0.7 * i + trial);
      u[i] = (trial == 0 ? 0.05 : 0.5) * setup.voltage_limit * std::sin(2.0 * i + trial);
    }
    Eigen::VectorXd x_next(2 * n), again(2 * n);
    Eigen::MatrixXd A(2 * n, 2 * n), B(2 * n, n);
    prediction.step(x, u, x_next, &A, &B);
    const Eigen::VectorXd expected = reference(x, u);
    for (int i = 0; i < 2 * n; ++i) EXPECT_EQ(x_next[i], expected[i]) << "trial " << trial << " entry " << i;
    prediction.step(x, u, again, nullptr, nullptr);  // from the cache: the same bits
    EXPECT_EQ(again, x_next);

    const double hx = 1e-6, hu = 1e-5;
    for (int j = 0; j < 3 * n; ++j) {
      Eigen::VectorXd xp = x, xm = x, up = u, um = u;
      const double h = j < 2 * n ? hx : hu;
      if (j < 2 * n) xp[j] += h, xm[j] -= h;
      else up[j - 2 * n] += h, um[j - 2 * n] -= h;
      const Eigen::VectorXd fd = (reference(xp, up) - reference(xm, um)) / (2 * h);
      const auto analytic = j < 2 * n ? A.col(j) : B.col(j - 2 * n);
      for (int i = 0; i < 2 * n; ++i) {
        EXPECT_NEAR(analytic[i], fd[i], kTolerance * (1 + std::abs(fd[i])))
            << GetParam().scene << " trial " << trial << (j < 2 * n ? " A(" : " B(") << i << ", " << (j < 2 * n ? j : j - 2 * n) << ")";
        ++compared;
      }
    }
    // A request with Jacobians after one without (the solver's line search, then its gradient)
    // derives them from the kept roll-out: the same bits as a fresh model's.
    Eigen::VectorXd x2 = x;
    x2[0] += 1e-3;
    Eigen::MatrixXd A2(2 * n, 2 * n), B2(2 * n, n), A3(2 * n, 2 * n), B3(2 * n, n);
    prediction.step(x2, u, again, nullptr, nullptr);
    prediction.step(x2, u, again, &A2, &B2);
    MujocoPrediction fresh(nominal.get(), settings.sample_time, settings.prediction_timestep);
    Eigen::VectorXd x3(2 * n);
    fresh.step(x2, u, x3, &A3, &B3);
    EXPECT_EQ(again, x3);
    EXPECT_EQ(again, reference(x2, u));
    EXPECT_EQ(A2, A3);
    EXPECT_EQ(B2, B3);
  }
  EXPECT_EQ(compared, 4 * 3 * n * 2 * n);
}

INSTANTIATE_TEST_SUITE_P(Arms, ModelPrediction,
                         ::testing::Values(Case{"circle", 0.3}, Case{"puma_circle", 0.15}),
                         [](const auto& info) { return std::string(info.param.scene); });

}  // namespace
}  // namespace armsim
