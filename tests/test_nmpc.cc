// The NMPC: analytic gradients of the cost (12) and of the speed constraints through the neural
// roll-out against finite differences; bounds and constraints on every applied move. Then the same
// on arms of 2 and 4 joints without a scene (a planar arm, its kinematics in closed form here).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include <armsim/arm/model.h>
#include <armsim/arm/motor.h>
#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/controllers/nmpc/neuro_nmpc.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

struct Fixture {
  Scene scene = test::shipped_scene("rectangle");
  ModelPtr nominal = copy_model(scene.model.get());
  std::unique_ptr<Controller> controller = make_neuro_nmpc(make_controller_setup(scene, "nmpc", nominal.get()));
  NmpcController& nmpc = dynamic_cast<NmpcController&>(*controller);
};

TEST(Nmpc, CostGradientMatchesFiniteDifferences) {
  Fixture f;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> volts(-10, 10), small(-0.05, 0.05);
  const int n = 3 * f.nmpc.settings().control_horizon;
  ASSERT_EQ(f.nmpc.decision_variables(), n);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::VectorXd x0(6);
    x0 << f.scene.q0 + Eigen::Vector3d(small(rng), small(rng), small(rng)), small(rng), small(rng), small(rng);
    Eigen::VectorXd U(n);
    for (int i = 0; i < n; ++i) U[i] = volts(rng);
    f.nmpc.set_weights(trial % 3 == 0 ? 0.0 : 30.0, trial % 3 == 1 ? 0.0 : 30.0);
    Eigen::VectorXd analytic;
    const double cost = f.nmpc.plan_cost(x0, 1.0, U, &analytic);
    ASSERT_TRUE(std::isfinite(cost));
    const double h = 1e-6;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd up = U, um = U;
      up[i] += h;
      um[i] -= h;
      const double fd = (f.nmpc.plan_cost(x0, 1.0, up, nullptr) - f.nmpc.plan_cost(x0, 1.0, um, nullptr)) / (2 * h);
      EXPECT_NEAR(analytic[i], fd, 1e-5 * (1 + std::abs(fd))) << "trial " << trial << " component " << i;
    }
    checked += analytic.norm() > 0;
  }
  EXPECT_GT(checked, 30);  // the gradients compared were not all zero
}

TEST(Nmpc, SpeedConstraintJacobianMatchesFiniteDifferences) {
  Fixture f;
  Eigen::VectorXd x0(6);
  x0 << f.scene.q0, 0.01, -0.02, 0.03;
  const int n = 3 * f.nmpc.settings().control_horizon;
  Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(n, -6, 9);
  Eigen::MatrixXd jac;
  f.nmpc.predicted_speeds(x0, U, &jac);
  const double h = 1e-6;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd up = U, um = U;
    up[i] += h;
    um[i] -= h;
    const Eigen::VectorXd fd = (f.nmpc.predicted_speeds(x0, up, nullptr) - f.nmpc.predicted_speeds(x0, um, nullptr)) / (2 * h);
    EXPECT_LT((jac.col(i) - fd).norm(), 1e-6 * (1 + fd.norm())) << "column " << i;
  }
  EXPECT_GT(jac.norm(), 0);
}

TEST(Nmpc, EveryAppliedMoveRespectsTheVoltageBoundsAndTheSpeedConstraint) {
  for (const char* name : {"rectangle", "circle"}) {
    const Scene scene = test::shipped_scene(name);
    RunOptions o;
    o.duration = std::string(name) == "circle" ? 30 : 15;  // the circle past its payload
    const RunResult r = run_scene(scene, "nmpc", o);
    const TimeSeries& ts = r.series;
    int samples = 0, fallbacks = 0, infeasible = 0;
    for (size_t row = 0; row < ts.rows(); ++row) {
      for (const char* v : {"v1", "v2", "v3"}) EXPECT_LE(std::abs(ts.at(row, ts.column(v))), 12.0);
      // The constraint binds the *predicted* states; the plant's own speeds (reported in the
      // summary as max_joint_speed_deg_s) honour it only as far as the networks predict well.
      if (ts.at(row, ts.column("t")) > 0 && std::fmod(ts.at(row, ts.column("t")) + 1e-9, 0.2) < 0.005) {
        ++samples;
        fallbacks += ts.at(row, ts.column("diag_fallback")) > 0;
        // From a measured state already beyond the limit no move can satisfy the constraint at the
        // first predicted state: those samples are infeasible by construction and not checked.
        bool feasible_start = true;
        for (const char* qd : {"qd1", "qd2", "qd3"})
          feasible_start = feasible_start && std::abs(ts.at(row, ts.column(qd))) <= 35 * M_PI / 180;
        infeasible += !feasible_start;
        if (ts.at(row, ts.column("diag_fallback")) == 0 && feasible_start) {
          EXPECT_LE(ts.at(row, ts.column("diag_speed_violation")), 1e-5) << name << " t=" << ts.at(row, 0);
        }
      }
    }
    EXPECT_GT(samples, 50);
    EXPECT_LT(fallbacks, samples / 10) << name;
    EXPECT_LT(infeasible, samples / 10) << name;
  }
}

TEST(Nmpc, WeightsFollowTheAdaptationRule) {
  const Scene scene = test::shipped_scene("rectangle");
  RunOptions o;
  o.duration = 10;
  const RunResult r = run_scene(scene, "nmpc", o);
  const TimeSeries& ts = r.series;
  int far = 0, near = 0;
  for (size_t row = 0; row + 1 < ts.rows(); ++row) {
    const double t = ts.at(row, 0);
    if (std::fmod(t + 1e-9, 0.2) > 0.005) continue;  // only rows at a controller sample
    const double q = ts.at(row, ts.column("diag_q_weight")), rw = ts.at(row, ts.column("diag_r_weight"));
    if (ts.at(row, ts.column("dp")) >= 1.4e-3) {
      EXPECT_EQ(q, 30);
      EXPECT_EQ(rw, 0);
      ++far;
    } else {
      EXPECT_EQ(q, 0);
      EXPECT_EQ(rw, 30);
      ++near;
    }
  }
  EXPECT_GT(far, 0);
  EXPECT_GT(near, 0);
}

TEST(Nmpc, BadParametersAreInputErrors) {
  const std::string text = test::read_file(test::source_path("models/scenes/rectangle.toml"));
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"control_horizon = 2", "control_horizon = 7"},
           {"prediction_horizon = 5", "prediction_horizon = 5\nalgorithm = \"bfgs\""},
           {"prediction_horizon = 5", "prediction_horizon = 5\nweights = \"no_such_file.json\""},
           {"prediction_horizon = 5", "prediction_horizon = 5\nhorizon = 3"}}) {
    std::string variant = text;
    variant.replace(variant.find(from), from.size(), to);
    const std::string path = test::write_temp_file("nmpc_variant.toml", test::relocated_scene_text(variant));
    const test::CommandResult r = test::run_armsim("run " + path + " -c nmpc --duration 1 -q --out " + test::temp_dir("o"));
    EXPECT_EQ(r.exit_code, 2) << to << "\n" << r.output;
    // The field this variant breaks (the text it adds or changes, up to " = ").
    const std::string last_line = to.substr(to.find('\n') == std::string::npos ? 0 : to.rfind('\n') + 1);
    const std::string field = "controllers.nmpc." + last_line.substr(0, last_line.find(" = "));
    EXPECT_NE(r.output.find(field), std::string::npos) << field << "\n" << r.output;
  }
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

// A prediction model that breaks after a while: the controller must fall back, count it, go on.
class BrokenPrediction : public PredictionModel {
 public:
  explicit BrokenPrediction(const double* clock) : clock_(clock) {}
  int joints() const override { return 3; }
  void step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) override {
    x_next = x;
    x_next.tail<3>() += 0.01 * u;
    if (*clock_ >= 1.0) x_next[0] = NAN;
    if (A) A->setIdentity();
    if (B) {
      B->setZero();
      B->bottomRows<3>() = 0.01 * Eigen::Matrix3d::Identity();
    }
  }

 private:
  const double* clock_;
};

TEST(Nmpc, SolverFailureFallsBackToTheShiftedPlan) {
  const Scene scene = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  ModelPtr nominal = copy_model(scene.model.get());
  const ControllerSetup setup = make_controller_setup(scene, "nmpc", nominal.get());
  double clock = 0;
  NmpcController c(setup, NmpcSettings{}, std::make_unique<BrokenPrediction>(&clock));
  MeasuredState x{0, scene.q0, Eigen::Vector3d::Zero()};
  Eigen::VectorXd last;
  for (int k = 0; k < 10; ++k) {
    clock = x.time = 0.2 * k;
    const Eigen::VectorXd v = c.compute(x);
    ASSERT_TRUE(v.allFinite()) << "t = " << x.time;
    EXPECT_LE(v.cwiseAbs().maxCoeff(), 12.0);
    if (clock >= 1.0) {
      EXPECT_EQ(v, last.size() ? last : v) << "a fallback repeats the held move of the shifted plan";
    }
    last = v;
  }
  EXPECT_EQ(c.fallbacks(), 5);
}

TEST(Nmpc, DerivativeFreeCobylaIsSelectable) {
  std::string text = test::shipped_scene_text("rectangle");
  text.replace(text.find("prediction_horizon = 5"), 22, "prediction_horizon = 5\nalgorithm = \"cobyla\"");
  const Scene scene = load_validated_scene(test::write_temp_file("cobyla.toml", text));
  RunOptions o;
  o.duration = 3;
  const RunResult r = run_scene(scene, "nmpc", o);
  const TimeSeries& ts = r.series;
  double first = NAN, last = NAN;
  for (size_t row = 0; row < ts.rows(); ++row) {
    for (const char* v : {"v1", "v2", "v3"}) EXPECT_LE(std::abs(ts.at(row, ts.column(v))), 12.0);
    if (row == 0) first = ts.at(row, ts.column("dp"));
    last = ts.at(row, ts.column("dp"));
  }
  EXPECT_LT(last, 0.5 * first);  // it steers towards the path
}

}  // namespace
}  // namespace armsim

// ---- arms of other joint counts ---------------------------------------------------------------

namespace armsim {
namespace {

// A planar arm of hinges about -y in the x-z plane (as models/planar2.xml), written out here as an
// independent reference: with theta_k = q_1 + .. + q_k,
//   x = base_x + sum_k l_k cos theta_k,  z = base_z + sum_k l_k sin theta_k
// (for two links x = l1 c1 + l2 c12, z = base_z + l1 s1 + l2 s12).
class PlanarKinematics final : public ArmKinematics {
 public:
  PlanarKinematics(std::vector<double> lengths, Eigen::Vector3d base) : l_(std::move(lengths)), base_(base) {}
  int joints() const override { return static_cast<int>(l_.size()); }
  std::string kind() const override { return "planar test arm"; }
  Eigen::Vector3d position(const Eigen::Ref<const Eigen::VectorXd>& q) const override {
    check_size(q, "q");
    Eigen::Vector3d p = base_;
    double theta = 0;
    for (int k = 0; k < joints(); ++k) {
      theta += q[k];
      p.x() += l_[k] * std::cos(theta);
      p.z() += l_[k] * std::sin(theta);
    }
    return p;
  }
  // d p / d q_j = sum_{k >= j} l_k (-sin theta_k, 0, cos theta_k).
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> J) const override {
    check_size(q, "q");
    const int n = joints();
    const Eigen::VectorXd theta = cumulative(q);
    J.setZero();
    for (int j = 0; j < n; ++j)
      for (int k = j; k < n; ++k) J.col(j) += l_[k] * Eigen::Vector3d(-std::sin(theta[k]), 0, std::cos(theta[k]));
  }
  // d^2 p / dq_i dq_j = sum_{k >= max(i, j)} l_k (-cos theta_k, 0, -sin theta_k).
  void jacobian_partials(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> dJ) const override {
    check_size(q, "q");
    const int n = joints();
    const Eigen::VectorXd theta = cumulative(q);
    dJ.setZero();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = std::max(i, j); k < n; ++k)
          dJ.col(i * n + j) += l_[k] * Eigen::Vector3d(-std::cos(theta[k]), 0, -std::sin(theta[k]));
  }
  std::optional<Eigen::VectorXd> inverse(const Eigen::Vector3d&, const Eigen::VectorXd&) const override {
    return std::nullopt;  // not needed by the NMPC
  }

 private:
  Eigen::VectorXd cumulative(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    Eigen::VectorXd theta(q.size());
    double sum = 0;
    for (Eigen::Index k = 0; k < q.size(); ++k) theta[k] = sum += q[k];
    return theta;
  }
  std::vector<double> l_;
  Eigen::Vector3d base_;
};

// An MJCF of a planar arm of the given links, built as models/planar2.xml (hinges about -y, the
// paper's DC motors, a site "ee" and a massless body "payload" at the tip).
std::string planar_mjcf(const std::vector<double>& lengths) {
  std::string bodies, close, actuators;
  double parent_length = 0;
  for (size_t k = 0; k < lengths.size(); ++k) {
    const double l = lengths[k];
    bodies += fmt::format(
        "<body name=\"link{0}\" pos=\"{1} 0 {2}\">\n"
        "  <joint name=\"j{0}\" type=\"hinge\" axis=\"0 -1 0\" limited=\"true\" range=\"-2.8 2.8\" damping=\"0.1\""
        " armature=\"0.2\"/>\n"
        "  <inertial pos=\"{3} 0 0\" mass=\"1\" diaginertia=\"0.0005 {4} {4}\"/>\n"
        "  <geom type=\"capsule\" fromto=\"0 0 0 {5} 0 0\" size=\"0.02\"/>\n",
        k, k == 0 ? 0.0 : parent_length, k == 0 ? 0.5 : 0.0, l / 2, l * l / 12, l);
    actuators += fmt::format(
        "<general name=\"m{0}\" joint=\"j{0}\" gear=\"70\" ctrllimited=\"true\" ctrlrange=\"-12 12\" gaintype=\"user\""
        " biastype=\"user\" gainprm=\"5.3 0.28 0.48 64e-4 1\"/>\n",
        k);
    close += "</body>\n";
    parent_length = l;
  }
  bodies += fmt::format("<site name=\"ee\" pos=\"{0} 0 0\"/>\n<body name=\"payload\" pos=\"{0} 0 0\">"
                        "<inertial pos=\"0 0 0\" mass=\"0\" diaginertia=\"0 0 0\"/>"
                        "<geom name=\"payload\" type=\"sphere\" size=\"0.03\" rgba=\"1 0 0 0\"/></body>\n",
                        parent_length);
  return "<mujoco model=\"planar_test\">\n<compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>\n"
         "<option timestep=\"0.001\" integrator=\"Euler\" gravity=\"0 0 -9.81\"><flag contact=\"disable\"/></option>\n"
         "<default><geom contype=\"0\" conaffinity=\"0\"/></default>\n<worldbody>\n" +
         bodies + close + "</worldbody>\n<actuator>\n" + actuators + "</actuator>\n</mujoco>\n";
}

// An arm, its path and a ControllerSetup for the NMPC, without a scene.
struct PlanarArm {
  ModelPtr model;
  std::shared_ptr<const ArmKinematics> kinematics;
  std::unique_ptr<Path> path;
  Eigen::VectorXd rest;
  ControllerSetup setup;

  PlanarArm(ModelPtr m, std::vector<double> lengths, Eigen::VectorXd rest_q)
      : model(std::move(m)),
        kinematics(std::make_shared<PlanarKinematics>(std::move(lengths), Eigen::Vector3d(0, 0, 0.5))),
        path(circle_through(kinematics->position(rest_q))),
        rest(std::move(rest_q)),
        setup{"planar_test.toml", "", "", model.get(), path.get(), kinematics,
              motor_params(model.get()), rest, 12.0, 0, 0,
              TableReader(nullptr, "planar_test.toml", "controllers.nmpc")} {}

  // A circle in the arm's plane through the end-effector's rest position, at 2 cm/s.
  static std::unique_ptr<Path> circle_through(const Eigen::Vector3d& start) {
    return make_circle(start - Eigen::Vector3d(0.04, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(1, 0, 0), 0.04,
                       0.02);
  }
};

// (Loaded as plain MJCF with the motor callbacks: load_arm_model still asks for the paper arm's
// body names until the serial-chain kinematics lands.)
PlanarArm planar2() {
  return PlanarArm(test::load_model_text(test::read_file(test::source_path("models/planar2.xml"))), {0.30, 0.25},
                   Eigen::Vector2d(0.6, -1.2));
}
PlanarArm planar4() {
  const std::vector<double> lengths = {0.2, 0.15, 0.15, 0.1};
  Eigen::VectorXd rest(4);
  rest << 0.5, -0.6, -0.5, -0.4;
  return PlanarArm(test::load_model_text(planar_mjcf(lengths)), lengths, rest);
}

NmpcController& as_nmpc(const std::unique_ptr<Controller>& c) { return dynamic_cast<NmpcController&>(*c); }

// Central differences of plan_cost against its analytic gradient; returns how many were non-zero.
int check_cost_gradient(NmpcController& c, const Eigen::VectorXd& x0, const Eigen::VectorXd& U, double h,
                        double tolerance, const std::string& what) {
  Eigen::VectorXd analytic;
  const double cost = c.plan_cost(x0, 0.5, U, &analytic);
  EXPECT_TRUE(std::isfinite(cost)) << what;
  EXPECT_EQ(analytic.size(), U.size()) << what;
  for (Eigen::Index i = 0; i < U.size(); ++i) {
    Eigen::VectorXd up = U, um = U;
    up[i] += h;
    um[i] -= h;
    const double fd = (c.plan_cost(x0, 0.5, up, nullptr) - c.plan_cost(x0, 0.5, um, nullptr)) / (2 * h);
    EXPECT_NEAR(analytic[i], fd, tolerance * (1 + std::abs(fd))) << what << " component " << i;
  }
  return analytic.norm() > 0;
}

TEST(Nmpc2Joint, PlanarKinematicsMatchesMujoco) {
  PlanarArm arm = planar2();
  DataPtr d = make_data(arm.model.get());
  const int site = mj_name2id(arm.model.get(), mjOBJ_SITE, "ee");
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(0.6, -1.2), Eigen::Vector2d(-0.3, 0.9), Eigen::Vector2d(1.4, 0.2)}) {
    Eigen::Map<Eigen::Vector2d>(d->qpos) = q;
    mj_kinematics(arm.model.get(), d.get());
    const Eigen::Vector3d mujoco = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * site);
    EXPECT_LT((arm.kinematics->position(q) - mujoco).norm(), 1e-12) << q.transpose();
  }
}

TEST(Nmpc2Joint, SizesFollowTheJointCount) {
  PlanarArm arm = planar2();
  const std::unique_ptr<Controller> c = make_model_nmpc(arm.setup);
  NmpcController& nmpc = as_nmpc(c);
  const int np = nmpc.settings().prediction_horizon, nc = nmpc.settings().control_horizon;
  EXPECT_EQ(nmpc.joints(), 2);
  EXPECT_EQ(nmpc.decision_variables(), 2 * nc);
  EXPECT_EQ(nmpc.speed_constraints(), 2 * np);
  EXPECT_EQ(nmpc.settings().posture_weight, 0.0) << "no posture term for n <= 3: the paper's cost";
  Eigen::VectorXd x0(4);
  x0 << arm.rest, 0.01, -0.02;
  Eigen::MatrixXd jac;
  const Eigen::VectorXd speeds = nmpc.predicted_speeds(x0, Eigen::VectorXd::Constant(2 * nc, 3.0), &jac);
  EXPECT_EQ(speeds.size(), 2 * np);
  EXPECT_EQ(jac.rows(), 2 * np);
  EXPECT_EQ(jac.cols(), 2 * nc);
  EXPECT_THROW(nmpc.plan_cost(x0, 0, Eigen::VectorXd::Zero(3 * nc), nullptr), std::invalid_argument);
}

TEST(Nmpc2Joint, CostGradientMatchesFiniteDifferences) {
  PlanarArm arm = planar2();
  const std::unique_ptr<Controller> c = make_model_nmpc(arm.setup);
  NmpcController& nmpc = as_nmpc(c);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> volts(-8, 8), small(-0.05, 0.05);
  int nonzero = 0;
  for (int trial = 0; trial < 9; ++trial) {
    Eigen::VectorXd x0(4);
    x0 << arm.rest + Eigen::Vector2d(small(rng), small(rng)), small(rng), small(rng);
    Eigen::VectorXd U(nmpc.decision_variables());
    for (Eigen::Index i = 0; i < U.size(); ++i) U[i] = volts(rng);
    nmpc.set_weights(trial % 3 == 0 ? 0.0 : 30.0, trial % 3 == 1 ? 0.0 : 30.0);
    // The oracle's Jacobians are exact (arm/rne_derivatives.h): the analytic gradient agrees
    // with central differences to their truncation (before, with forward differences inside, to 2e-3).
    nonzero += check_cost_gradient(nmpc, x0, U, 1e-5, 1e-6, fmt::format("trial {}", trial));
  }
  EXPECT_GT(nonzero, 6);
}

TEST(Nmpc2Joint, SpeedConstraintJacobianMatchesFiniteDifferences) {
  PlanarArm arm = planar2();
  const std::unique_ptr<Controller> c = make_model_nmpc(arm.setup);
  NmpcController& nmpc = as_nmpc(c);
  Eigen::VectorXd x0(4);
  x0 << arm.rest, 0.02, -0.01;
  const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(nmpc.decision_variables(), -6, 9);
  Eigen::MatrixXd jac;
  nmpc.predicted_speeds(x0, U, &jac);
  const double h = 1e-5;
  for (Eigen::Index i = 0; i < U.size(); ++i) {
    Eigen::VectorXd up = U, um = U;
    up[i] += h;
    um[i] -= h;
    const Eigen::VectorXd fd = (nmpc.predicted_speeds(x0, up, nullptr) - nmpc.predicted_speeds(x0, um, nullptr)) / (2 * h);
    EXPECT_LT((jac.col(i) - fd).norm(), 1e-6 * (1 + fd.norm())) << "column " << i;
  }
  EXPECT_GT(jac.norm(), 0);
}

// The same through 2n = 4 neural networks, whose Jacobians are analytic: agreement to rounding.
TEST(Nmpc2Joint, NeuralPredictionGradientsMatchFiniteDifferences) {
  PlanarArm arm = planar2();
  NeuralModel model(2, 3);
  ModelScaling scaling;
  scaling.state_offset = Eigen::VectorXd::Zero(4);
  scaling.state_scale = Eigen::VectorXd::Constant(4, 0.5);
  scaling.voltage_offset = Eigen::VectorXd::Zero(2);
  scaling.voltage_scale = Eigen::VectorXd::Constant(2, 6.0);
  scaling.delta_offset = Eigen::VectorXd::Zero(4);
  scaling.delta_scale = Eigen::VectorXd::Constant(4, 0.02);
  model.set_scaling(scaling);
  model.initialize_weights(11);
  NmpcController nmpc(arm.setup, read_nmpc_settings(arm.setup.params, 2),
                      std::make_unique<NeuralPrediction>(std::move(model), OnlineOptions{}, true));
  EXPECT_EQ(nmpc.decision_variables(), 2 * nmpc.settings().control_horizon);
  Eigen::VectorXd x0(4);
  x0 << arm.rest, 0.01, 0.02;
  int nonzero = 0;
  for (int trial = 0; trial < 3; ++trial) {
    nmpc.set_weights(trial == 0 ? 0.0 : 30.0, trial == 1 ? 0.0 : 30.0);
    const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(nmpc.decision_variables(), -5 + trial, 7 - trial);
    nonzero += check_cost_gradient(nmpc, x0, U, 1e-6, 1e-5, fmt::format("trial {}", trial));
  }
  EXPECT_EQ(nonzero, 3);
  const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(nmpc.decision_variables(), -6, 9);
  Eigen::MatrixXd jac;
  nmpc.predicted_speeds(x0, U, &jac);
  for (Eigen::Index i = 0; i < U.size(); ++i) {
    Eigen::VectorXd up = U, um = U;
    up[i] += 1e-6;
    um[i] -= 1e-6;
    const Eigen::VectorXd fd = (nmpc.predicted_speeds(x0, up, nullptr) - nmpc.predicted_speeds(x0, um, nullptr)) / 2e-6;
    EXPECT_LT((jac.col(i) - fd).norm(), 1e-6 * (1 + fd.norm())) << "column " << i;
  }
}

// x_next = x + [0.2 qdot; 0.05 u] - bias: a linear toy, the truth with bias 0.
class BiasedLinear final : public PredictionModel {
 public:
  explicit BiasedLinear(Eigen::VectorXd bias) : bias_(std::move(bias)) {}
  int joints() const override { return 2; }
  void step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) override {
    x_next = x - bias_;
    x_next.head(2) += 0.2 * x.tail(2);
    x_next.tail(2) += 0.05 * u;
    if (A) {
      A->setIdentity();
      A->topRightCorner(2, 2) = 0.2 * Eigen::Matrix2d::Identity();
    }
    if (B) {
      B->setZero();
      B->bottomRows(2) = 0.05 * Eigen::Matrix2d::Identity();
    }
  }

 private:
  Eigen::VectorXd bias_;
};

// Offset-free prediction: a model off by a constant, corrected by its measured one-step error,
// predicts what the true model predicts, for any plan; without the correction it does not.
TEST(Nmpc2Joint, OffsetFreePredictionRemovesAConstantModelError) {
  PlanarArm arm = planar2();
  Eigen::VectorXd bias(4);
  bias << 0.01, -0.02, 0.03, 0.005;
  NmpcSettings corrected = read_nmpc_settings(arm.setup.params, 2), plain = corrected;
  corrected.offset_free = true;
  NmpcController with(arm.setup, corrected, std::make_unique<BiasedLinear>(bias));
  NmpcController without(arm.setup, plain, std::make_unique<BiasedLinear>(bias));
  NmpcController truth(arm.setup, plain, std::make_unique<BiasedLinear>(Eigen::VectorXd::Zero(4)));
  // Two samples of the true plant: the second measures the first move's outcome.
  MeasuredState x0{0.0, arm.rest, Eigen::Vector2d(0.01, -0.02)};
  const Eigen::VectorXd u0 = with.compute(x0);
  without.compute(x0);
  Eigen::VectorXd state(4), next(4);
  state << x0.q, x0.qdot;
  BiasedLinear(Eigen::VectorXd::Zero(4)).step(state, u0, next, nullptr, nullptr);
  const MeasuredState x1{0.2, next.head(2), next.tail(2)};
  with.compute(x1);
  without.compute(x1);
  const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(with.decision_variables(), -4, 6);
  const Eigen::VectorXd expected = truth.predicted_speeds(next, U, nullptr);
  EXPECT_LT((with.predicted_speeds(next, U, nullptr) - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((without.predicted_speeds(next, U, nullptr) - expected).cwiseAbs().maxCoeff(), 1e-3);
}

// The speed margin: after one measured transition the limit in the predictions is qdot_max less
// the model's one-step speed error on each joint, never below half of qdot_max; off, it stays.
TEST(Nmpc2Joint, SpeedMarginTightensTheLimitByTheOneStepSpeedError) {
  PlanarArm arm = planar2();
  Eigen::VectorXd bias(4);
  bias << 0.0, 0.0, 0.1, 0.5;  // the model's speeds are off by 0.1 and 0.5 rad/s
  NmpcSettings on = read_nmpc_settings(arm.setup.params, 2), off = on;
  on.speed_margin = true;
  NmpcController tightened(arm.setup, on, std::make_unique<BiasedLinear>(bias));
  NmpcController plain(arm.setup, off, std::make_unique<BiasedLinear>(bias));
  const double limit = on.qdot_max;  // 35 deg/s = 0.611 rad/s
  MeasuredState x0{0.0, arm.rest, Eigen::Vector2d(0.01, -0.02)};
  const Eigen::VectorXd u0 = tightened.compute(x0);
  EXPECT_EQ(tightened.speed_limits(), Eigen::Vector2d::Constant(limit)) << "no transition measured yet";
  Eigen::VectorXd state(4), next(4);
  state << x0.q, x0.qdot;
  BiasedLinear(Eigen::VectorXd::Zero(4)).step(state, u0, next, nullptr, nullptr);
  tightened.compute(MeasuredState{0.2, next.head(2), next.tail(2)});
  EXPECT_NEAR(tightened.speed_limits()[0], limit - 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(tightened.speed_limits()[1], 0.5 * limit) << "floored at half the limit";
  plain.compute(x0);
  plain.compute(MeasuredState{0.2, next.head(2), next.tail(2)});
  EXPECT_EQ(plain.speed_limits(), Eigen::Vector2d::Constant(limit));
}

TEST(Nmpc2Joint, RunsSamplesWithinTheBounds) {
  PlanarArm arm = planar2();
  const std::unique_ptr<Controller> c = make_model_nmpc(arm.setup);
  NmpcController& nmpc = as_nmpc(c);
  MeasuredState x{0, arm.rest, Eigen::Vector2d(0.0, 0.0)};
  for (int k = 0; k < 4; ++k) {
    x.time = k * c->sample_time();
    Eigen::VectorXd v;
    ASSERT_NO_THROW(v = c->compute(x)) << "sample " << k;
    ASSERT_EQ(v.size(), 2);
    EXPECT_TRUE(v.allFinite());
    EXPECT_LE(v.cwiseAbs().maxCoeff(), 12.0);
    for (const Diagnostic& d : c->diagnostics()) EXPECT_FALSE(d.unit.empty()) << d.name;
    x.qdot = Eigen::Vector2d(0.01 * k, -0.01 * k);  // a measured state that moves a little
  }
  EXPECT_EQ(nmpc.fallbacks(), 0);
}

TEST(Nmpc2Joint, JointCountMismatchIsRefused) {
  PlanarArm arm = planar2();
  ControllerSetup wrong = arm.setup;
  wrong.kinematics = std::make_shared<PlanarKinematics>(std::vector<double>{0.3, 0.2, 0.1}, Eigen::Vector3d(0, 0, 0.5));
  try {
    make_model_nmpc(wrong);
    ADD_FAILURE() << "a 3-joint kinematics on a 2-joint model was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("3 joints"), std::string::npos) << e.what();
  }
  ControllerSetup short_motors = arm.setup;
  short_motors.motors.pop_back();
  EXPECT_THROW(make_model_nmpc(short_motors), std::invalid_argument);
  ControllerSetup bad_rest = arm.setup;
  bad_rest.rest_q = Eigen::Vector3d::Zero();
  EXPECT_THROW(make_model_nmpc(bad_rest), std::invalid_argument);
}

TEST(Nmpc4Joint, PostureTermGradientMatchesFiniteDifferences) {
  PlanarArm arm = planar4();
  const std::unique_ptr<Controller> c = make_model_nmpc(arm.setup);
  NmpcController& nmpc = as_nmpc(c);
  EXPECT_EQ(nmpc.settings().posture_weight, kRedundantPostureScale) << "the default for n > 3";
  EXPECT_EQ(nmpc.decision_variables(), 4 * nmpc.settings().control_horizon);
  Eigen::VectorXd x0(8);
  x0 << arm.rest + Eigen::Vector4d(0.05, -0.04, 0.03, 0.06), 0.02, -0.01, 0.03, 0.01;
  const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(nmpc.decision_variables(), -4, 5);
  // The posture term alone (Q = R = 0), then with the tracking terms.
  nmpc.set_weights(0, 0);
  nmpc.set_posture_weight(5000.0);  // large enough that its gradient stands out of the differences' noise
  EXPECT_EQ(check_cost_gradient(nmpc, x0, U, 1e-5, 2e-3, "posture only"), 1);
  // It is w_p sum_j (q(k+j|k) - q_rest)^T N^T W N (q(k+j|k) - q_rest): linear in the weight, zero without it.
  const double with = nmpc.plan_cost(x0, 0.5, U, nullptr);
  nmpc.set_posture_weight(2500.0);
  EXPECT_NEAR(nmpc.plan_cost(x0, 0.5, U, nullptr), with / 2, 1e-12 * with);
  nmpc.set_posture_weight(0);
  EXPECT_EQ(nmpc.plan_cost(x0, 0.5, U, nullptr), 0.0);
  nmpc.set_posture_weight(kRedundantPostureScale);
  nmpc.set_weights(30, 30);
  EXPECT_EQ(check_cost_gradient(nmpc, x0, U, 1e-5, 2e-3, "posture and tracking"), 1);
}

TEST(Nmpc4Joint, PostureWeightIsReadFromTheTable) {
  toml::table table;
  table.insert("posture_weight", 0.25);
  EXPECT_EQ(read_nmpc_settings(TableReader(&table, "t.toml", "controllers.nmpc"), 4).posture_weight, 0.25);
  EXPECT_EQ(read_nmpc_settings(TableReader(&table, "t.toml", "controllers.nmpc"), 3).posture_weight, 0.25);
  EXPECT_EQ(read_nmpc_settings(TableReader(nullptr, "t.toml", "controllers.nmpc"), 3).posture_weight, 0.0);
  toml::table negative;
  negative.insert("posture_weight", -1.0);
  EXPECT_THROW(read_nmpc_settings(TableReader(&negative, "t.toml", "controllers.nmpc"), 4), InputError);
}

TEST(Nmpc4Joint, RunsSamplesWithinTheBounds) {
  PlanarArm arm = planar4();
  const std::unique_ptr<Controller> c = make_model_nmpc(arm.setup);
  MeasuredState x{0, arm.rest, Eigen::Vector4d::Zero()};
  for (int k = 0; k < 3; ++k) {
    x.time = k * c->sample_time();
    Eigen::VectorXd v;
    ASSERT_NO_THROW(v = c->compute(x)) << "sample " << k;
    ASSERT_EQ(v.size(), 4);
    EXPECT_TRUE(v.allFinite());
    EXPECT_LE(v.cwiseAbs().maxCoeff(), 12.0);
  }
}

// The PUMA (6 joints, the serial-chain kinematics, the shipped networks) at Nc = 3, so that the
// roll-out's sensitivities have columns that are still zero at the first steps.
struct Puma {
  Scene scene = test::shipped_scene("puma_circle");
  ModelPtr nominal = copy_model(scene.model.get());
  ControllerSetup setup = make_controller_setup(scene, "nmpc", nominal.get());
  NmpcSettings settings = [this] {
    NmpcSettings s = read_nmpc_settings(setup.params, 6);
    s.control_horizon = 3;
    return s;
  }();
  std::unique_ptr<NmpcController> make(const ControllerSetup& with) const {
    return std::make_unique<NmpcController>(
        with, settings,
        std::make_unique<NeuralPrediction>(NeuralModel::load(default_weights_file(scene.model_file), 6), OnlineOptions{},
                                           true));
  }
  Eigen::VectorXd x0() const {
    Eigen::VectorXd x(12);
    x << scene.q0, Eigen::VectorXd::LinSpaced(6, -0.05, 0.04);
    return x;
  }
};

// Another ArmKinematics in front of the chain: the NMPC then takes the base class's calls instead
// of the chain's one-pass position_jacobian.
class Forwarding final : public ArmKinematics {
 public:
  explicit Forwarding(std::shared_ptr<const ArmKinematics> k) : k_(std::move(k)) {}
  int joints() const override { return k_->joints(); }
  std::string kind() const override { return k_->kind(); }
  Eigen::Vector3d position(const Eigen::Ref<const Eigen::VectorXd>& q) const override { return k_->position(q); }
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> J) const override {
    k_->jacobian(q, J);
  }
  void jacobian_partials(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> dJ) const override {
    k_->jacobian_partials(q, dJ);
  }
  Eigen::Matrix3Xd jacobian_derivative(const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdot) const override {
    return k_->jacobian_derivative(q, qdot);
  }
  std::optional<Eigen::VectorXd> inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& seed) const override {
    return k_->inverse(p, seed);
  }

 private:
  std::shared_ptr<const ArmKinematics> k_;
};

TEST(NmpcPuma, NeuralGradientsMatchFiniteDifferences) {
  const Puma puma;
  const std::unique_ptr<NmpcController> nmpc = puma.make(puma.setup);
  ASSERT_EQ(nmpc->decision_variables(), 18);
  const Eigen::VectorXd x0 = puma.x0();
  int nonzero = 0;
  for (int trial = 0; trial < 3; ++trial) {
    nmpc->set_weights(trial == 0 ? 0.0 : 30.0, trial == 1 ? 0.0 : 30.0);
    const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(18, -3 + trial, 4 - trial);
    nonzero += check_cost_gradient(*nmpc, x0, U, 1e-6, 1e-5, fmt::format("trial {}", trial));
  }
  EXPECT_EQ(nonzero, 3);
  const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(18, -4, 5);
  Eigen::MatrixXd jac;
  nmpc->predicted_speeds(x0, U, &jac);
  for (Eigen::Index i = 0; i < U.size(); ++i) {
    Eigen::VectorXd up = U, um = U;
    up[i] += 1e-6;
    um[i] -= 1e-6;
    const Eigen::VectorXd fd = (nmpc->predicted_speeds(x0, up, nullptr) - nmpc->predicted_speeds(x0, um, nullptr)) / 2e-6;
    EXPECT_LT((jac.col(i) - fd).norm(), 1e-6 * (1 + fd.norm())) << "column " << i;
  }
}

TEST(NmpcPuma, ChainFastPathGivesTheSameBits) {
  const Puma puma;
  ControllerSetup forwarded = puma.setup;
  forwarded.kinematics = std::make_shared<Forwarding>(puma.setup.kinematics);
  const std::unique_ptr<NmpcController> fast = puma.make(puma.setup), plain = puma.make(forwarded);
  const Eigen::VectorXd x0 = puma.x0();
  for (int trial = 0; trial < 3; ++trial) {
    fast->set_weights(trial == 0 ? 0.0 : 30.0, trial == 1 ? 0.0 : 30.0);
    plain->set_weights(trial == 0 ? 0.0 : 30.0, trial == 1 ? 0.0 : 30.0);
    const Eigen::VectorXd U = Eigen::VectorXd::LinSpaced(18, -3 + trial, 4 - trial);
    Eigen::VectorXd g_fast, g_plain;
    EXPECT_EQ(fast->plan_cost(x0, 0.5, U, &g_fast), plain->plan_cost(x0, 0.5, U, &g_plain)) << trial;
    EXPECT_EQ(g_fast, g_plain) << trial;
  }
  // And whole samples, the on-line adaptation included.
  MeasuredState x{0, puma.scene.q0, Eigen::VectorXd::Zero(6)};
  for (int k = 0; k < 3; ++k) {
    x.time = k * fast->sample_time();
    EXPECT_EQ(fast->compute(x), plain->compute(x)) << "sample " << k;
    x.qdot = Eigen::VectorXd::Constant(6, 0.01 * k);
  }
}

}  // namespace
}  // namespace armsim
