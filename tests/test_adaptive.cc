// The adaptive controller: its regressor and the Christoffel product against MuJoCo's own inverse
// dynamics and a closed form, and its behaviour on the shipped scenes (payload estimate, recovery).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <armsim/arm/arm_kinematics.h>
#include <armsim/arm/dynamics.h>
#include <armsim/arm/model.h>
#include <armsim/controllers/adaptive.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

Eigen::VectorXd random_vector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

// The arms the tests sweep: the paper's 3 joints and the PUMA's 6.
std::vector<std::string> arm_files() {
  return {test::source_path("models/arm3.xml"), test::source_path("models/puma560.xml")};
}

// mj_inverse's torques (the independent reference): no joint stops (random poses lie beyond them)
// and no dry friction (a soft constraint there).
Eigen::VectorXd inverse_dynamics(const mjModel* m, mjData* d, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot,
                                 const Eigen::VectorXd& qddot) {
  Eigen::Map<Eigen::VectorXd>(d->qpos, m->nq) = q;
  Eigen::Map<Eigen::VectorXd>(d->qvel, m->nv) = qdot;
  Eigen::Map<Eigen::VectorXd>(d->qacc, m->nv) = qddot;
  mj_inverse(m, d);
  return Eigen::Map<Eigen::VectorXd>(d->qfrc_inverse, m->nv);
}

ModelPtr without_stops_or_dry_friction(const mjModel* m) {
  ModelPtr out = copy_model(m);
  out->opt.disableflags |= mjDSBL_LIMIT | mjDSBL_FRICTIONLOSS;
  return out;
}

TEST(AdaptiveRegressor, PayloadColumnTimesMassIsTheChangeOfMjInverse) {
  std::mt19937 rng(5);
  for (const std::string& file : arm_files()) {
    const ModelPtr nominal = without_stops_or_dry_friction(load_arm_model(file).get());
    const double kg = 3.7;
    ModelPtr loaded = copy_model(nominal.get());
    set_payload_mass(loaded.get(), kg);  // what the plant does at a payload event
    DataPtr dn = make_data(nominal.get()), dl = make_data(loaded.get());
    AdaptiveRegressor regressor(nominal.get());
    const int n = nominal->nv;
    Eigen::MatrixXd Y;
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::VectorXd q = random_vector(rng, n, M_PI), qdot = random_vector(rng, n, 1.0),
                            qddot = random_vector(rng, n, 5.0);
      // With qd_r = qd and qdd_r = qdd the Slotine-Li torques are the inverse dynamics.
      regressor.compute(q, qdot, qdot, qddot, Y);
      const Eigen::VectorXd reference = inverse_dynamics(loaded.get(), dl.get(), q, qdot, qddot) -
                                        inverse_dynamics(nominal.get(), dn.get(), q, qdot, qddot);
      EXPECT_LT((Y.col(0) * kg - reference).norm(), 1e-9 * reference.norm()) << file << " trial " << trial;
      EXPECT_TRUE(Y.rightCols(n).isIdentity(0)) << "the offsets' columns";
    }
  }
}

TEST(AdaptiveRegressor, PointMassColumnIsJacobianTransposeOfItsAccelerationMinusGravity) {
  // A point mass (payload sphere of radius 0) at the end-effector: m J^T (J qdd_r + Jdot qd_r - g)
  // from the chain kinematics, with qd_r != qd (the Christoffel form of a point mass).
  std::mt19937 rng(7);
  for (const std::string& file : arm_files()) {
    ModelPtr model = load_arm_model(file);
    model->geom_size[3 * mj_name2id(model.get(), mjOBJ_GEOM, "payload")] = 0;
    const int payload = mj_name2id(model.get(), mjOBJ_BODY, "payload"), ee = mj_name2id(model.get(), mjOBJ_SITE, "ee");
    ASSERT_EQ(model->site_bodyid[ee], model->body_parentid[payload]) << file;
    ASSERT_LT((Eigen::Map<Eigen::Vector3d>(model->site_pos + 3 * ee) -
               Eigen::Map<Eigen::Vector3d>(model->body_pos + 3 * payload)).norm(), 1e-12) << file << ": payload at the site";
    const std::shared_ptr<const ArmKinematics> k = make_arm_kinematics(model.get(), IkSettings{});
    const Eigen::Vector3d gravity = Eigen::Map<Eigen::Vector3d>(model->opt.gravity);
    AdaptiveRegressor regressor(model.get());
    const int n = model->nv;
    Eigen::MatrixXd Y;
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::VectorXd q = random_vector(rng, n, M_PI), qdot = random_vector(rng, n, 1.0),
                            qdot_r = random_vector(rng, n, 1.0), qddot_r = random_vector(rng, n, 5.0);
      regressor.compute(q, qdot, qdot_r, qddot_r, Y);
      const Eigen::Matrix3Xd J = k->jacobian(q);
      const Eigen::VectorXd reference = J.transpose() * (J * qddot_r + k->jacobian_derivative(q, qdot) * qdot_r - gravity);
      EXPECT_LT((Y.col(0) - reference).norm(), 1e-9 * reference.norm()) << file << " trial " << trial;
    }
  }
}

TEST(CoriolisProduct, DiagonalIsRneVelocityProductAndDMdtMinusTwoCIsSkew) {
  std::mt19937 rng(9);
  for (const std::string& file : arm_files()) {
    ModelPtr model = load_arm_model(file);
    set_payload_mass(model.get(), 2.0);
    const mjModel* m = model.get();
    DataPtr scratch = make_data(m), d = make_data(m);
    const int n = m->nv;
    // M(q) straight from MuJoCo (CRB and mj_fullM), for the finite differences.
    const auto inertia = [&](const Eigen::VectorXd& q) {
      Eigen::Map<Eigen::VectorXd>(d->qpos, n) = q;
      mj_kinematics(m, d.get());
      mj_comPos(m, d.get());
      mj_crb(m, d.get());
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M(n, n);
      mj_fullM(m, M.data(), d->qM);
      return Eigen::MatrixXd(M);
    };
    const auto rne = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
      Eigen::Map<Eigen::VectorXd>(d->qpos, n) = q;
      Eigen::Map<Eigen::VectorXd>(d->qvel, n) = qdot;
      mj_forward(m, d.get());
      return Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(d->qfrc_bias, n));  // c(q, qd) + g(q)
    };
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = random_vector(rng, n, M_PI), qdot = random_vector(rng, n, 1.0),
                            other = random_vector(rng, n, 1.0);
      const Eigen::VectorXd velocity_product = rne(q, qdot) - rne(q, Eigen::VectorXd::Zero(n));
      EXPECT_LT((coriolis_product(m, scratch.get(), q, qdot, qdot) - velocity_product).norm(), 1e-9 * velocity_product.norm())
          << file << " trial " << trial;
      EXPECT_LT((coriolis_product(m, scratch.get(), q, qdot, other) - coriolis_product(m, scratch.get(), q, other, qdot)).norm(),
                1e-12 * velocity_product.norm())
          << "symmetric";
      Eigen::MatrixXd C(n, n);
      for (int j = 0; j < n; ++j) C.col(j) = coriolis_product(m, scratch.get(), q, qdot, Eigen::VectorXd::Unit(n, j));
      const double h = 1e-6;
      const Eigen::MatrixXd Mdot = (inertia(q + h * qdot) - inertia(q - h * qdot)) / (2 * h);
      const Eigen::MatrixXd N = Mdot - 2 * C;
      EXPECT_LT((N + N.transpose()).norm(), 1e-6 * Mdot.norm()) << file << " trial " << trial;
      EXPECT_GT(N.norm(), 1e-3 * Mdot.norm()) << "a skew part that is not zero: the check can fail";
    }
  }
}

TEST(AdaptiveController, CircleLearnsThe8KgPayloadAndIsBackWithin5MmIn5S) {
  const RunResult r = run_scene(test::shipped_scene("circle"), "adaptive");
  ASSERT_TRUE(r.complete) << r.incomplete_reason;
  const int t = r.series.column("t"), dp = r.series.column("dp"), mass = r.series.column("diag_payload_kg_est");
  ASSERT_GE(mass, 0);
  double worst_before = 0, worst_after = 0, estimate_before = 0;
  for (size_t i = 0; i < r.series.rows(); ++i) {
    const double time = r.series.at(i, t), e = r.series.at(i, dp);
    if (time > 10 && time < 25) worst_before = std::max(worst_before, e), estimate_before = r.series.at(i, mass);
    if (time > 30) worst_after = std::max(worst_after, e);
  }
  // Measured: 0.01 mm at worst before; the last sample over 5 mm 0.24 s after the payload; 0.0 kg
  // before, 7.90 kg 1 s after and 7.96 kg at the end.
  EXPECT_LT(worst_before, 0.001);
  EXPECT_LT(worst_after, 0.005) << "back under 5 mm within 5 s of the payload, and staying there";
  EXPECT_NEAR(estimate_before, 0.0, 0.1);
  EXPECT_NEAR(r.series.at(r.series.rows() - 1, mass), 8.0, 0.25);
  ASSERT_FALSE(r.controller_metrics.empty());
  EXPECT_EQ(r.controller_metrics[0].first, "payload_estimate_end_kg");
  EXPECT_EQ(r.controller_metrics[0].second, r.series.at(r.series.rows() - 1, mass));
}

TEST(AdaptiveController, RunsThePumaWithSixJoints) {
  const Scene s = test::shipped_scene("puma_circle");
  ASSERT_EQ(s.kinematics->joints(), 6);
  const RunResult r = run_scene(s, "adaptive");
  ASSERT_TRUE(r.complete) << r.incomplete_reason;
  EXPECT_GE(r.series.column("diag_offset6_nm"), 0);
  ASSERT_TRUE(r.metrics.transition_time);
  EXPECT_LT(r.metrics.rmse_after_reach_mm, 1.0);  // measured 0.24 mm
  const int mass = r.series.column("diag_payload_kg_est");
  EXPECT_NEAR(r.series.at(r.series.rows() - 1, mass), 2.0, 0.1) << "the scene's 2 kg at 13 s";
}

}  // namespace
}  // namespace armsim
