// RneDerivatives against MuJoCo itself: its torques equal mj_rne, and its derivatives in q and v
// equal central differences of mj_rne (through mj_kinematics, mj_comPos, mj_comVel), on the
// shipped arms and on a tree with two hinges in one body, a slide, a branch and tilted gravity.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include <armsim/arm/model.h>
#include <armsim/arm/rne_derivatives.h>
#include "support.h"

namespace armsim {
namespace {

// Branches at the base; body "b" carries two hinges and "c" a slide then a hinge.
constexpr const char* kTree = R"(
<mujoco>
  <option gravity="1.5 -2 -9.81"/>
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <joint type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" mass="2"/>
      <body name="b" pos="0.3 0 0">
        <joint type="hinge" axis="0 1 0"/>
        <joint type="hinge" axis="1 0.2 0" pos="0.05 0 0"/>
        <geom type="box" size="0.1 0.03 0.02" pos="0.1 0.02 0" mass="1.2"/>
        <body name="c" pos="0.2 0 0" euler="0.3 0.2 0.1">
          <joint type="slide" axis="1 0 0"/>
          <joint type="hinge" axis="0 0 1" pos="0 0.02 0"/>
          <geom type="ellipsoid" size="0.05 0.03 0.02" pos="0.03 0.01 0" mass="0.7"/>
        </body>
      </body>
    </body>
    <body name="d" pos="0 0.4 0">
      <joint type="hinge" axis="1 0 0"/>
      <geom type="sphere" size="0.05" pos="0 0.1 0.05" mass="0.5"/>
    </body>
  </worldbody>
</mujoco>)";

ModelPtr tree_model() { return test::load_model_text(kTree); }

// mj_rne (flg_acc = 1) at (q, v, a), with the kinematics recomputed by MuJoCo.
Eigen::VectorXd mujoco_rne(const mjModel* m, mjData* d, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                           const Eigen::VectorXd& a) {
  Eigen::Map<Eigen::VectorXd>(d->qpos, m->nq) = q;
  Eigen::Map<Eigen::VectorXd>(d->qvel, m->nv) = v;
  Eigen::Map<Eigen::VectorXd>(d->qacc, m->nv) = a;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_comVel(m, d);
  Eigen::VectorXd tau(m->nv);
  mj_rne(m, d, 1, tau.data());
  return tau;
}

void check_against_mujoco(const mjModel* m, int states) {
  DataPtr data = make_data(m);
  mjData* d = data.get();
  RneDerivatives rne(m);
  ASSERT_EQ(rne.dofs(), m->nv);
  const int n = m->nv;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (int trial = 0; trial < states; ++trial) {
    Eigen::VectorXd q(n), v(n), a(n);
    for (int i = 0; i < n; ++i) q[i] = 1.5 * uniform(rng), v[i] = 2 * uniform(rng), a[i] = 5 * uniform(rng);
    const Eigen::VectorXd reference = mujoco_rne(m, d, q, v, a);
    Eigen::VectorXd tau(n);
    Eigen::MatrixXd dq(n, n), dv(n, n);
    rne.compute(d->cdof, d->cinert, v, a, tau, &dq, &dv);
    const double scale = 1 + reference.lpNorm<Eigen::Infinity>();
    EXPECT_LT((tau - reference).lpNorm<Eigen::Infinity>(), 1e-12 * scale) << "state " << trial;

    const double h = 1e-6;
    Eigen::MatrixXd fd_q(n, n), fd_v(n, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd e = Eigen::VectorXd::Unit(n, j) * h;
      fd_q.col(j) = (mujoco_rne(m, d, q + e, v, a) - mujoco_rne(m, d, q - e, v, a)) / (2 * h);
      fd_v.col(j) = (mujoco_rne(m, d, q, v + e, a) - mujoco_rne(m, d, q, v - e, a)) / (2 * h);
    }
    const double dscale = 1 + fd_q.lpNorm<Eigen::Infinity>() + fd_v.lpNorm<Eigen::Infinity>();
    EXPECT_LT((dq - fd_q).lpNorm<Eigen::Infinity>(), 1e-7 * dscale) << "state " << trial << "\n" << dq << "\n\n" << fd_q;
    EXPECT_LT((dv - fd_v).lpNorm<Eigen::Infinity>(), 1e-7 * dscale) << "state " << trial << "\n" << dv << "\n\n" << fd_v;
    // Only d/dq was asked for: the same columns.
    Eigen::MatrixXd dq_alone(n, n);
    rne.compute(d->cdof, d->cinert, v, a, tau, &dq_alone, nullptr);
    EXPECT_EQ(dq_alone, dq);
  }
}

TEST(RneDerivatives, EqualMujocosTorquesAndTheirCentralDifferencesOnTheShippedArms) {
  for (const char* arm : {"models/arm3.xml", "models/puma560.xml", "models/planar2.xml"}) {
    SCOPED_TRACE(arm);
    const ModelPtr m = load_arm_model(test::source_path(arm));
    check_against_mujoco(m.get(), 6);
  }
}

TEST(RneDerivatives, EqualMujocosOnABranchedTreeWithTwoJointsPerBodyAndASlide) {
  const ModelPtr m = tree_model();
  ASSERT_TRUE(m);
  ASSERT_EQ(m->nv, 6);
  check_against_mujoco(m.get(), 8);
}

TEST(RneDerivatives, RejectsBallJointsAndWrongSizes) {
  const ModelPtr m = tree_model();
  ASSERT_TRUE(m);
  ModelPtr ball = copy_model(m.get());
  ball->jnt_type[1] = mjJNT_BALL;
  EXPECT_THROW(RneDerivatives{ball.get()}, std::invalid_argument);
  RneDerivatives rne(m.get());
  DataPtr d = make_data(m.get());
  mj_forward(m.get(), d.get());
  Eigen::VectorXd v = Eigen::VectorXd::Zero(6), a = Eigen::VectorXd::Zero(5), tau(6);
  EXPECT_THROW(rne.compute(d->cdof, d->cinert, v, a, tau, nullptr, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace armsim
