// nmpc-model's prediction (MujocoPrediction): x_next is the roll-out of mj_step calls on the
// nominal model with built-in affine motors and the implicit integrator (rebuilt here from the
// motor equations, bit for bit), and A = dx_next/dx, B = dx_next/du, chained from the substeps'
// linearisations, agree with central differences of that roll-out, on the paper's arm and the
// PUMA, at states with nonzero velocity, through the cache as well.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <armsim/arm/model.h>
#include <armsim/arm/motor.h>
#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

// How a roll-out integrates the motors of eq. (5) (MuJoCo's built-in actuators, mj_step calls).
enum class Scheme {
  kEulerDamping,   // nmpc-model's: back-EMF and shaft damping as joint damping, mjINT_EULER
  kImplicitAffine, // the previous one: affine actuator bias, mjINT_IMPLICIT
  kRk4Affine,      // affine actuator bias, mjINT_RK4 (the fine reference)
};

class Rollout {
 public:
  Rollout(const mjModel* nominal, double sample_time, double timestep, Scheme scheme = Scheme::kEulerDamping)
      : model_(copy_model(nominal)) {
    mjModel* m = model_.get();
    for (int i = 0; i < m->nu; ++i) {
      const MotorParams p = motor_params(m, i);
      const double damping = p.Bm + p.KE * p.KT / p.Ra;  // per unit of shaft speed
      m->actuator_gaintype[i] = mjGAIN_FIXED;
      std::fill(m->actuator_gainprm + i * mjNGAIN, m->actuator_gainprm + (i + 1) * mjNGAIN, 0.0);
      std::fill(m->actuator_biasprm + i * mjNBIAS, m->actuator_biasprm + (i + 1) * mjNBIAS, 0.0);
      m->actuator_gainprm[i * mjNGAIN] = p.KT / p.Ra;
      if (scheme == Scheme::kEulerDamping) {
        m->actuator_biastype[i] = mjBIAS_NONE;
        const double gear = m->actuator_gear[i * 6];
        m->dof_damping[m->jnt_dofadr[m->actuator_trnid[2 * i]]] += gear * gear * damping;
      } else {
        m->actuator_biastype[i] = mjBIAS_AFFINE;
        m->actuator_biasprm[i * mjNBIAS + 2] = -damping;
      }
      m->actuator_ctrllimited[i] = 0;
    }
    m->opt.integrator = scheme == Scheme::kEulerDamping ? mjINT_EULER : scheme == Scheme::kImplicitAffine ? mjINT_IMPLICIT : mjINT_RK4;
    substeps_ = std::max(1L, std::lround(sample_time / timestep));
    m->opt.timestep = sample_time / substeps_;
    data_ = make_data(m);
  }
  Eigen::VectorXd operator()(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    const int n = model_->nv;
    mjData* d = data_.get();
    set(x, u);
    for (int k = 0; k < substeps_; ++k) mj_step(model_.get(), d);
    Eigen::VectorXd out(2 * n);
    out << Eigen::Map<const Eigen::VectorXd>(d->qpos, n), Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
    return out;
  }
  // The continuous-time acceleration at (x, u) (mj_forward's qacc).
  Eigen::VectorXd acceleration(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    set(x, u);
    mj_forward(model_.get(), data_.get());
    return Eigen::Map<const Eigen::VectorXd>(data_->qacc, model_->nv);
  }

 private:
  void set(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    const int n = model_->nv;
    mjData* d = data_.get();
    mj_resetData(model_.get(), d);
    Eigen::Map<Eigen::VectorXd>(d->qpos, n) = x.head(n);
    Eigen::Map<Eigen::VectorXd>(d->qvel, n) = x.tail(n);
    Eigen::Map<Eigen::VectorXd>(d->ctrl, model_->nu) = u;
  }
  ModelPtr model_;
  DataPtr data_;
  int substeps_ = 1;
};

struct PredictionCase {
  const char* scene;
  double speed;  // rad/s scale of the start velocities
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> run_states;  // (x, u) from nmpc-model runs
};

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<int>(v.size()));
  int i = 0;
  for (double e : v) out[i++] = e;
  return out;
}

// States (x, u) from nmpc-model runs at t = 0.6, 2 and 5 s.
#define CIRCLE_STATES \
  {{vec({-0.11209326334794414, 0.4094068564000496, -1.6631285892717889, -0.32232852224148884, 0.2501976637208706, -0.07576068015574841}), vec({0.7380829571437816, 3.9981109565204074, 0.9122480529408356})}, \
   {vec({-0.07597828595759841, 0.3813070823284712, -1.5444749200222354, 0.033371688948871235, -0.02437645171279869, 0.07376509997183132}), vec({1.2814734726461883, 2.3985367823136596, 1.1420720708938605})}, \
   {vec({0.04502300051993582, 0.36436813678950164, -1.494994915714245, 0.04015723689660202, 0.014846034856804784, -0.04415525240057647}), vec({1.4021720367440256, 3.8785886700217937, 0.6829160580140398})}}
#define PUMA_STATES \
  {{vec({-0.12417892790872646, 0.4180747814187301, -2.874542425791112, 0.07147658193114285, 0.7534651613884856, 3.3911470833733586e-08, 0.036865497684138826, -0.09689245015496481, 0.14880456894122085, 0.11483633143413757, -0.012442597816570831, -5.960242054500954e-08}), vec({4.460241553696979, 0.9810855009135531, 3.635400180085304, 2.518721319697667, -2.341666318349113, 8.809577890449622e-05})}, \
   {vec({-0.024408827981131982, 0.33362747163061923, -2.7223511279965127, 0.5980293769684015, 0.67253577866958, -1.121944846396208e-06, 0.07949410617534312, -0.03924858387185512, 0.07506643084782288, 0.37838221198775546, -0.004007635869520444, -8.906840591785766e-07}), vec({4.848503291714088, 1.6583008558035741, 2.8255408629473067, 2.9876590089452377, -0.6249386756992351, -0.00015683291590124938})}, \
   {vec({0.22765022194185716, 0.2857850491349274, -2.7298454033696666, 1.072067732388035, 1.4811688040800324, 1.2959377818014195e-06, 0.05738237168412841, -0.015531807349955275, -0.028599984001399265, 0.0054166828990957275, 0.48149390699087424, 1.926470452170239e-06}), vec({4.488773112178674, 2.0786201059940925, -0.5123376883998362, 0.7137412992331998, 3.399252616785971, 0.0002580340288888596})}}

// Tolerance on |analytic - central difference| per entry, relative to 1 + |entry|. The central
// differences (steps 1e-6 rad, rad/s and 1e-5 V) carry truncation ~1e-12 and rounding ~1e-16 / 1e-6;
// the analytic side's position part has forward-difference errors ~1e-7 relative per substep on
// terms of size dt^2 / M. Measured worst: 1.3e-8 (arm3), 6.6e-9 (PUMA); 1e-7 leaves a margin of 8x
// and is 1e-4 of the entries that matter (~1e-3 .. 1).
constexpr double kTolerance = 1e-7;

class ModelPrediction : public ::testing::TestWithParam<PredictionCase> {};

// The test's states (x, u): at rest with small voltages (trial 0), then moving.
void test_state(const Scene& scene, double speed, double voltage_limit, int trial, Eigen::VectorXd& x, Eigen::VectorXd& u) {
  const int n = static_cast<int>(u.size());
  for (int i = 0; i < n; ++i) {
    x[i] = scene.q0[i] + 0.05 * std::sin(1.0 + i + 3 * trial);
    // Trial 0 starts at rest: the joints' dry friction then holds in its quadratic zone.
    x[n + i] = trial == 0 ? 0.0 : speed * std::cos(0.7 * i + trial);
    u[i] = (trial == 0 ? 0.05 : 0.5) * voltage_limit * std::sin(2.0 * i + trial);
  }
}

TEST_P(ModelPrediction, MatchesTheRolloutAndItsCentralDifferences) {
  const Scene scene = load_validated_scene(test::source_path(std::string("models/scenes/") + GetParam().scene + ".toml"));
  ModelPtr nominal = copy_model(scene.model.get());
  const ControllerSetup setup = make_controller_setup(scene, "nmpc-model", nominal.get());
  const NmpcSettings settings = read_nmpc_settings(setup.params, nominal->nu);
  const double timestep = read_mujoco_prediction_settings(setup.params, settings.sample_time).timestep;
  MujocoPrediction prediction(nominal.get(), settings.sample_time, timestep);
  Rollout reference(nominal.get(), settings.sample_time, timestep);
  const int n = nominal->nu;
  ASSERT_EQ(prediction.joints(), n);

  int compared = 0;
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd x(2 * n), u(n);
    test_state(scene, GetParam().speed, setup.voltage_limit, trial, x, u);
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
    MujocoPrediction fresh(nominal.get(), settings.sample_time, timestep);
    Eigen::VectorXd x3(2 * n);
    fresh.step(x2, u, x3, &A3, &B3);
    EXPECT_EQ(again, x3);
    EXPECT_EQ(again, reference(x2, u));
    EXPECT_EQ(A2, A3);
    EXPECT_EQ(B2, B3);
  }
  EXPECT_EQ(compared, 4 * 3 * n * 2 * n);
}

// The motors as joint damping are the same dynamics: mj_forward's accelerations agree with the
// affine actuators' at the test's states.
TEST_P(ModelPrediction, JointDampingIsTheAffineMotorsDynamics) {
  const Scene scene = load_validated_scene(test::source_path(std::string("models/scenes/") + GetParam().scene + ".toml"));
  ModelPtr nominal = copy_model(scene.model.get());
  const ControllerSetup setup = make_controller_setup(scene, "nmpc-model", nominal.get());
  const int n = nominal->nu;
  Rollout damping(nominal.get(), 0.01, 0.01, Scheme::kEulerDamping), affine(nominal.get(), 0.01, 0.01, Scheme::kImplicitAffine);
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd x(2 * n), u(n);
    test_state(scene, GetParam().speed, setup.voltage_limit, trial, x, u);
    const Eigen::VectorXd a = damping.acceleration(x, u), b = affine.acceleration(x, u);
    for (int i = 0; i < n; ++i) EXPECT_NEAR(a[i], b[i], 1e-12 * (1 + std::abs(b[i]))) << "trial " << trial << " joint " << i;
  }
}

// Leaving MuJoCo's implicit integrator (which also differentiates the Coriolis forces) for Euler
// with the motors' damping implicit changes the prediction by less than the implicit one's own
// integration error. In the joint positions and in the speeds (infinity norms) over the states
// (the test's and three from nmpc-model runs per arm): every change is at most kChangeFraction
// of the largest implicit error, and the new errors sum to at most kErrorFactor times the old.
// (Per state the change reaches 2x a small error where the speeds are highest: 5.7e-5 rad on the
// circle's 0.3 rad/s state, whose implicit error is 2.8e-5, against errors up to 8.5e-4.)
// x_exact: RK4 at 0.1 ms; it agrees with RK4 at 0.05 ms to < 1e-3 of the errors compared.
constexpr double kChangeFraction = 0.1, kErrorFactor = 1.05;

TEST_P(ModelPrediction, ChangesThePredictionByLessThanTheImplicitIntegratorsError) {
  const Scene scene = load_validated_scene(test::source_path(std::string("models/scenes/") + GetParam().scene + ".toml"));
  ModelPtr nominal = copy_model(scene.model.get());
  const ControllerSetup setup = make_controller_setup(scene, "nmpc-model", nominal.get());
  const NmpcSettings settings = read_nmpc_settings(setup.params, nominal->nu);
  const double timestep = read_mujoco_prediction_settings(setup.params, settings.sample_time).timestep;
  const int n = nominal->nu;
  MujocoPrediction prediction(nominal.get(), settings.sample_time, timestep);
  Rollout implicit(nominal.get(), settings.sample_time, timestep, Scheme::kImplicitAffine);
  Rollout exact(nominal.get(), settings.sample_time, 1e-4, Scheme::kRk4Affine);
  Rollout finer(nominal.get(), settings.sample_time, 5e-5, Scheme::kRk4Affine);
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> states;
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd x(2 * n), u(n);
    test_state(scene, GetParam().speed, setup.voltage_limit, trial, x, u);
    states.emplace_back(x, u);
  }
  for (const auto& [x, u] : GetParam().run_states) states.emplace_back(x, u);
  for (int part = 0; part < 2; ++part) {  // positions, speeds
    const char* what = part ? "speeds" : "positions";
    const auto norm = [&](const Eigen::VectorXd& e) { return e.segment(part * n, n).lpNorm<Eigen::Infinity>(); };
    double old_sum = 0, new_sum = 0, largest_old = 0, largest_change = 0;
    for (size_t k = 0; k < states.size(); ++k) {
      const auto& [x, u] = states[k];
      Eigen::VectorXd x_next(2 * n);
      prediction.step(x, u, x_next, nullptr, nullptr);
      const Eigen::VectorXd ref = exact(x, u), old = implicit(x, u);
      const double old_error = norm(old - ref);
      EXPECT_LT(norm(finer(x, u) - ref), 1e-3 * old_error) << "state " << k << " " << what;
      old_sum += old_error;
      new_sum += norm(x_next - ref);
      largest_old = std::max(largest_old, old_error);
      largest_change = std::max(largest_change, norm(x_next - old));
    }
    EXPECT_LE(largest_change, kChangeFraction * largest_old) << what;
    EXPECT_LE(new_sum, kErrorFactor * old_sum) << what;
    std::printf("%s %s: largest implicit error %.2e, largest change %.2e, summed errors new / old %.3f\n",
                GetParam().scene, what, largest_old, largest_change, new_sum / old_sum);
  }
}

INSTANTIATE_TEST_SUITE_P(Arms, ModelPrediction,
                         ::testing::Values(PredictionCase{"circle", 0.3, CIRCLE_STATES}, PredictionCase{"puma_circle", 0.15, PUMA_STATES}),
                         [](const auto& info) { return std::string(info.param.scene); });

}  // namespace
}  // namespace armsim
