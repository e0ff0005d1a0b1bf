// ChainKinematics, the serial-chain kinematics of any hinge arm, against MuJoCo's own
// (mj_kinematics, mj_jacSite), against finite differences for the Jacobian's derivatives, against
// the closed form on the paper's arm, and its inverse kinematics by round trips, continuation,
// the null-space optimality conditions on a redundant arm and points it must refuse.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <armsim/arm/arm_kinematics.h>
#include <armsim/arm/chain_kinematics.h>
#include <armsim/arm/kinematics.h>
#include <armsim/arm/model.h>
#include <armsim/arm/motor.h>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include "support.h"

namespace armsim {
namespace {

// A user's own arm: waist, shoulder, elbow and wrist pitch, with what the chain must compose: a
// fixed, turned base between the world and the first joint, a jointless body between the elbow
// and the wrist, a joint anchored off its body's origin, a tilted axis, a reference angle (the
// body turns by q - ref) and the site in a turned child body.
const std::string kArm4 = R"(
<mujoco model="arm4">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler"><flag contact="disable"/></option>
  <default><geom contype="0" conaffinity="0"/><joint limited="false"/></default>
  <worldbody>
    <body name="base" pos="0.1 -0.05 0.3" quat="0.9659258 0 0 0.2588190">
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="waist" pos="0 0 0.05" quat="0.9990482 0.0436194 0 0">
        <joint name="waist" axis="0 0 1" range="-2.8 2.8" damping="1" armature="0.5"/>
        <inertial pos="0 0 0.05" mass="5" diaginertia="0.03 0.03 0.04"/>
        <body name="upper_arm" pos="0 0.02 0.12">
          <joint name="shoulder" axis="0 -1 0" pos="0 0 0.01" range="-0.8 2.0" damping="1" armature="0.5"/>
          <inertial pos="0.15 0 0" mass="4" diaginertia="0.01 0.05 0.05"/>
          <body name="forearm" pos="0.35 0 0">
            <joint name="elbow" axis="0.1 -1 0.05" ref="0.2" range="-2.6 1.0" damping="0.1" armature="0.05"/>
            <inertial pos="0.1 0 0" mass="2" diaginertia="0.005 0.01 0.01"/>
            <body name="forearm_tip" pos="0.22 0.01 0" quat="0.9961947 0 0 0.0871557">
              <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
              <body name="wrist" pos="0.03 0 0">
                <joint name="wrist_pitch" axis="0 -1 0" range="-1.9 1.9" damping="0.05" armature="0.02"/>
                <inertial pos="0.04 0 0" mass="0.5" diaginertia="1e-3 1e-3 1e-3"/>
                <body name="tool" pos="0.06 0 0.01" quat="0.9238795 0 0.3826834 0">
                  <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
                  <site name="ee" pos="0.05 0 0.02"/>
                  <body name="payload" pos="0.05 0 0.02">
                    <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
)" + test::paper_motors({{"waist", 100}, {"shoulder", 100}, {"elbow", 50}, {"wrist_pitch", 50}}) + "</mujoco>\n";

// The model text edited (every occurrence), failing the test if there is nothing to edit.
std::string edited(const std::string& text, const std::string& from, const std::string& to) {
  EXPECT_NE(text.find(from), std::string::npos) << "the model no longer contains: " << from;
  return replace_all(text, from, to);
}

ModelPtr load_arm_text(const std::string& name, const std::string& xml) {
  return load_arm_model(test::write_temp_file(name + ".xml", xml));
}

// A shipped arm, through the loader that checks the arm contract.
ModelPtr load_shipped(const std::string& file) { return load_arm_model(test::source_path("models/" + file)); }

struct Arm {
  std::string name;
  ModelPtr model;
};

std::vector<Arm> all_arms() {
  std::vector<Arm> arms;
  arms.push_back({"arm3", load_shipped("arm3.xml")});
  arms.push_back({"puma560", load_shipped("puma560.xml")});
  arms.push_back({"planar2", load_shipped("planar2.xml")});
  arms.push_back({"arm4", load_arm_text("arm4", kArm4)});
  return arms;
}

// Uniform in the joint ranges shrunk by `margin` (in [-pi, pi] for an unlimited joint).
Eigen::VectorXd random_posture(const mjModel* m, std::mt19937& rng, double margin = 0.0) {
  Eigen::VectorXd q(m->njnt);
  for (int j = 0; j < m->njnt; ++j) {
    const double lo = m->jnt_limited[j] ? m->jnt_range[2 * j] + margin : -M_PI;
    const double hi = m->jnt_limited[j] ? m->jnt_range[2 * j + 1] - margin : M_PI;
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

bool within_ranges(const mjModel* m, const Eigen::VectorXd& q) {
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_limited[j] && (q[j] < m->jnt_range[2 * j] || q[j] > m->jnt_range[2 * j + 1])) return false;
  return true;
}

// MuJoCo's site position and translational Jacobian at q.
struct MuJoCoReference {
  explicit MuJoCoReference(const mjModel* m) : m(m), d(make_data(m)), site(mj_name2id(m, mjOBJ_SITE, "ee")) {}
  void at(const Eigen::VectorXd& q, Eigen::Vector3d& p, Eigen::Matrix3Xd& J) {
    for (int j = 0; j < m->njnt; ++j) d->qpos[m->jnt_qposadr[j]] = q[j];
    mj_kinematics(m, d.get());
    mj_comPos(m, d.get());
    p = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * site);
    Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jac(3, m->nv);
    mj_jacSite(m, d.get(), jac.data(), nullptr, site);
    J.resize(3, m->njnt);
    for (int j = 0; j < m->njnt; ++j) J.col(j) = jac.col(m->jnt_dofadr[j]);
  }
  const mjModel* m;
  DataPtr d;
  int site;
};

Eigen::Matrix3Xd fd_partial(const ArmKinematics& k, const Eigen::VectorXd& q, int j, double h) {
  Eigen::VectorXd a = q, b = q;
  a[j] += h;
  b[j] -= h;
  return (k.jacobian(a) - k.jacobian(b)) / (2 * h);
}

TEST(ChainKinematics, PositionAndJacobianMatchMuJoCo) {
  std::mt19937 rng(11);
  for (auto& arm : all_arms()) {
    const ChainKinematics k(arm.model.get(), IkSettings{});
    ASSERT_EQ(k.joints(), arm.model->njnt);
    MuJoCoReference mj(arm.model.get());
    double worst_p = 0, worst_J = 0;
    Eigen::Matrix3Xd J(3, k.joints()), J_mj;
    Eigen::Vector3d p_mj;
    for (int trial = 0; trial < 300; ++trial) {
      // Half the postures within the ranges, half anywhere: the kinematics do not care.
      const Eigen::VectorXd q =
          trial % 2 ? random_posture(arm.model.get(), rng) : Eigen::VectorXd(Eigen::VectorXd::Random(k.joints()) * 4.0);
      mj.at(q, p_mj, J_mj);
      k.jacobian(q, J);
      worst_p = std::max(worst_p, (k.position(q) - p_mj).norm());
      worst_J = std::max(worst_J, (J - J_mj).norm());
    }
    EXPECT_LT(worst_p, 1e-9) << arm.name;
    EXPECT_LT(worst_J, 1e-9) << arm.name;
    std::printf("[ chain ] %-8s vs MuJoCo: max |p| error %.1e m, max |J| error %.1e\n", arm.name.c_str(), worst_p,
                worst_J);
  }
}

TEST(ChainKinematics, JacobianPartialsAndDerivativeMatchFiniteDifferences) {
  std::mt19937 rng(12);
  const double h = 1e-6;
  for (auto& arm : all_arms()) {
    const ChainKinematics k(arm.model.get(), IkSettings{});
    const int n = k.joints();
    Eigen::Matrix3Xd dJ(3, n * n);
    double worst = 0, worst_dot = 0;
    for (int trial = 0; trial < 40; ++trial) {
      const Eigen::VectorXd q = random_posture(arm.model.get(), rng);
      const Eigen::VectorXd qdot = Eigen::VectorXd::Random(n) * 2.0;
      k.jacobian_partials(q, dJ);
      Eigen::Matrix3Xd jdot_fd = Eigen::Matrix3Xd::Zero(3, n);
      for (int j = 0; j < n; ++j) {
        const Eigen::Matrix3Xd fd = fd_partial(k, q, j, h);
        worst = std::max(worst, (dJ.middleCols(j * n, n) - fd).norm());
        jdot_fd += fd * qdot[j];
      }
      worst_dot = std::max(worst_dot, (k.jacobian_derivative(q, qdot) - jdot_fd).norm());
      // The O(n) derivative against the base class's sum over the partials.
      EXPECT_LT((k.jacobian_derivative(q, qdot) - k.ArmKinematics::jacobian_derivative(q, qdot)).norm(), 1e-12);
    }
    EXPECT_LT(worst, 1e-8) << arm.name;
    EXPECT_LT(worst_dot, 1e-7) << arm.name;
    std::printf("[ chain ] %-8s dJ/dq vs central differences: %.1e; dJ/dt: %.1e\n", arm.name.c_str(), worst, worst_dot);
  }
}

TEST(ChainKinematics, EqualsTheClosedFormOnThePapersArm) {
  const ModelPtr m = load_shipped("arm3.xml");
  const ChainKinematics chain(m.get(), IkSettings{});
  const auto closed = make_closed_form_kinematics(arm_geometry(m.get()), IkSettings{});
  std::mt19937 rng(13);
  Eigen::Matrix3Xd dJa(3, 9), dJb(3, 9);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = Eigen::VectorXd::Random(3) * M_PI, qdot = Eigen::VectorXd::Random(3);
    EXPECT_LT((chain.position(q) - closed->position(q)).norm(), 1e-12);
    EXPECT_LT((chain.jacobian(q) - closed->jacobian(q)).norm(), 1e-12);
    chain.jacobian_partials(q, dJa);
    closed->jacobian_partials(q, dJb);
    EXPECT_LT((dJa - dJb).norm(), 1e-12);
    EXPECT_LT((chain.jacobian_derivative(q, qdot) - closed->jacobian_derivative(q, qdot)).norm(), 1e-12);
  }
}

TEST(ChainKinematics, MakeArmKinematicsPicksTheClosedFormOnlyForThePapersArm) {
  const std::string closed_kind = make_closed_form_kinematics(ArmGeometry{}, IkSettings{})->kind();
  for (auto& arm : all_arms()) {
    const auto k = make_arm_kinematics(arm.model.get(), IkSettings{});
    EXPECT_EQ(k->joints(), arm.model->njnt);
    if (arm.name == "arm3")
      EXPECT_EQ(k->kind(), closed_kind);
    else
      EXPECT_NE(k->kind().find("serial chain"), std::string::npos) << arm.name << ": " << k->kind();
  }
  // Named as the paper's arm but built otherwise (the forearm offset sideways, which the closed
  // form's geometry does not read): the check sends it to the chain, which is right.
  const std::string text = test::read_file(test::arm_model_path());
  const ModelPtr offset = load_arm_text("arm3_offset", edited(text, "<body name=\"forearm\" pos=\"0.418 0 0\">",
                                                                   "<body name=\"forearm\" pos=\"0.418 0.05 0\">"));
  const auto k = make_arm_kinematics(offset.get(), IkSettings{});
  EXPECT_NE(k->kind().find("serial chain"), std::string::npos) << k->kind();
  MuJoCoReference mj(offset.get());
  Eigen::Vector3d p_mj;
  Eigen::Matrix3Xd J_mj;
  const Eigen::VectorXd q = Eigen::Vector3d(0.4, 0.3, -0.8);
  mj.at(q, p_mj, J_mj);
  EXPECT_LT((k->position(q) - p_mj).norm(), 1e-9);
  EXPECT_GT((make_closed_form_kinematics(arm_geometry(offset.get()), IkSettings{})->position(q) - p_mj).norm(), 0.04);
}

TEST(ChainKinematics, MissingSiteOrJointsAreNamed) {
  const std::string text = test::read_file(test::arm_model_path());
  const ModelPtr no_site = test::load_model_text(edited(text, "<site name=\"ee\"", "<site name=\"tool\""));
  ASSERT_TRUE(no_site);
  try {
    make_arm_kinematics(no_site.get(), IkSettings{});
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("site 'ee'"), std::string::npos) << e.what();
  }
  IkSettings bad_rest;
  bad_rest.rest = Eigen::VectorXd::Zero(2);
  const ModelPtr m = load_shipped("arm3.xml");
  EXPECT_THROW(ChainKinematics(m.get(), bad_rest), std::invalid_argument);
}

TEST(ChainKinematics, WrongSizesThrow) {
  for (auto& arm : all_arms()) {
    const ChainKinematics k(arm.model.get(), IkSettings{});
    const int n = k.joints();
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(n), bad = Eigen::VectorXd::Zero(n + 1);
    EXPECT_THROW(k.position(bad), std::invalid_argument) << arm.name;
    EXPECT_THROW(k.jacobian(bad), std::invalid_argument);
    Eigen::Matrix3Xd J(3, n), J_bad(3, n + 1), dJ(3, n * n), dJ_bad(3, n * n - 1);
    EXPECT_THROW(k.jacobian(bad, J), std::invalid_argument);
    EXPECT_THROW(k.jacobian(q, J_bad), std::invalid_argument);
    EXPECT_THROW(k.jacobian_partials(bad, dJ), std::invalid_argument);
    EXPECT_THROW(k.jacobian_partials(q, dJ_bad), std::invalid_argument);
    EXPECT_THROW(k.jacobian_derivative(bad, q), std::invalid_argument);
    EXPECT_THROW(k.jacobian_derivative(q, bad), std::invalid_argument);
    EXPECT_THROW(k.inverse(k.position(q), bad), std::invalid_argument);
    EXPECT_NO_THROW(k.jacobian(q, J));
    EXPECT_NO_THROW(k.jacobian_partials(q, dJ));
  }
}

// The distance IK promises (chain_kinematics.h): the tolerance, or 1e-9 m on a planar arm.
double promised(const ChainKinematics& k, const IkSettings& ik) {
  return k.moving() >= 3 ? ik.tolerance : std::max(ik.tolerance, 1e-9);
}

TEST(ChainKinematics, InverseRoundTripsFromNearbySeeds) {
  std::mt19937 rng(14);
  for (auto& arm : all_arms()) {
    const IkSettings ik;
    const ChainKinematics k(arm.model.get(), ik);
    int failures = 0;
    long steps = 0;
    const int trials = 200;
    for (int trial = 0; trial < trials; ++trial) {
      const Eigen::VectorXd q = random_posture(arm.model.get(), rng, 0.05);
      const Eigen::Vector3d p = k.position(q);
      const Eigen::VectorXd seed = q + Eigen::VectorXd::Random(k.joints()) * 0.1;
      ChainKinematics::IkStats stats;
      const auto solved = k.inverse(p, seed, &stats);
      steps += stats.position_steps;
      if (!solved) {
        ++failures;
        continue;
      }
      EXPECT_LE((k.position(*solved) - p).norm(), promised(k, ik)) << arm.name;
      EXPECT_TRUE(within_ranges(arm.model.get(), *solved)) << arm.name << ": " << solved->transpose();
      // Independently of the chain: MuJoCo puts the site there too.
      Eigen::Vector3d p_mj;
      Eigen::Matrix3Xd J_mj;
      MuJoCoReference(arm.model.get()).at(*solved, p_mj, J_mj);
      EXPECT_LT((p_mj - p).norm(), promised(k, ik) + 1e-12) << arm.name;
    }
    EXPECT_EQ(failures, 0) << arm.name;
    std::printf("[ chain ] %-8s IK round trips: %d/%d reached, %.1f position steps per solve\n", arm.name.c_str(),
                trials - failures, trials, double(steps) / trials);
  }
}

TEST(ChainKinematics, InverseFromRestReachesFarPoints) {
  // No seed: from the rest (or mid-range) posture, however far the point.
  std::mt19937 rng(15);
  for (auto& arm : all_arms()) {
    const ChainKinematics k(arm.model.get(), IkSettings{});
    int failures = 0;
    for (int trial = 0; trial < 100; ++trial) {
      const Eigen::Vector3d p = k.position(random_posture(arm.model.get(), rng, 0.05));
      const auto solved = k.inverse(p, Eigen::VectorXd());
      if (!solved || (k.position(*solved) - p).norm() > promised(k, IkSettings{}))
        ++failures;
      else
        EXPECT_TRUE(within_ranges(arm.model.get(), *solved));
    }
    // A local method may miss a few far points whose only solutions lie across a stop from the
    // start; it must find nearly all of them.
    EXPECT_LE(failures, 5) << arm.name;
    std::printf("[ chain ] %-8s IK from rest: %d/100 far points missed\n", arm.name.c_str(), failures);
  }
}

// A circle about p0 in the plane spanned by u and v, followed by continuation (each point seeded
// by the previous solution). Returns the largest joint step between successive points.
double follow_circle(const ChainKinematics& k, const IkSettings& ik, const Eigen::VectorXd& q0,
                     const Eigen::Vector3d& u, const Eigen::Vector3d& v, double radius, int points,
                     double* steps_per_point, Eigen::VectorXd* last) {
  const Eigen::Vector3d centre = k.position(q0) - radius * u;
  Eigen::VectorXd q = q0, first;
  double jump = 0;
  long steps = 0;
  for (int i = 0; i <= points; ++i) {
    const double a = 2 * M_PI * i / points;
    const Eigen::Vector3d p = centre + radius * (std::cos(a) * u + std::sin(a) * v);
    ChainKinematics::IkStats stats;
    const auto solved = k.inverse(p, q, &stats);
    EXPECT_TRUE(solved) << "point " << i;
    if (!solved) return INFINITY;
    EXPECT_LE((k.position(*solved) - p).norm(), promised(k, ik));
    if (i > 0) jump = std::max(jump, (*solved - q).lpNorm<Eigen::Infinity>());
    steps += stats.position_steps + stats.null_steps;
    q = *solved;
  }
  *steps_per_point = double(steps) / (points + 1);
  *last = q;
  return jump;
}

TEST(ChainKinematics, ContinuationAlongACircleIsContinuous) {
  struct Case {
    std::string arm;
    Eigen::VectorXd q0;
    Eigen::Vector3d u, v;
  };
  const std::vector<Case> cases = {
      {"arm3", Eigen::Vector3d(0.3, 0.4, -1.2), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()},
      {"puma560", (Eigen::VectorXd(6) << 0.2, 0.7, -2.8, 0.1, 0.6, 0.0).finished(), Eigen::Vector3d::UnitX(),
       Eigen::Vector3d::UnitY()},
      {"planar2", Eigen::Vector2d(0.3, -0.9), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()},
      {"arm4", Eigen::Vector4d(0.2, 0.5, -1.0, 0.4), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()},
  };
  auto arms = all_arms();
  for (const auto& c : cases) {
    const mjModel* m = nullptr;
    for (auto& a : arms)
      if (a.name == c.arm) m = a.model.get();
    ASSERT_TRUE(m);
    IkSettings ik;
    ik.rest = c.q0;
    const ChainKinematics k(m, ik);
    // A redundant arm starts at the posture nearest rest for the first point.
    Eigen::VectorXd start = *k.inverse(k.position(c.q0), c.q0);
    double steps = 0;
    Eigen::VectorXd last;
    const int points = 400;  // 0.05 m radius: 0.8 mm between points
    const double jump = follow_circle(k, ik, start, c.u, c.v, 0.05, points, &steps, &last);
    // 0.8 mm at the end of links of 0.2 .. 0.6 m is a few mrad per joint; a branch change is radians.
    EXPECT_LT(jump, 0.05) << c.arm;
    // Once round, the same posture again: no drift onto another branch or self-motion.
    EXPECT_LT((last - start).lpNorm<Eigen::Infinity>(), 1e-6) << c.arm;
    std::printf("[ chain ] %-8s circle continuation: %d points, max joint step %.4f rad, %.2f IK steps per point\n",
                c.arm.c_str(), points, jump, steps);
  }
}

// The null-space projector of the position Jacobian, from MuJoCo's Jacobian at q.
Eigen::MatrixXd null_projector(const mjModel* m, const Eigen::VectorXd& q) {
  Eigen::Vector3d p;
  Eigen::Matrix3Xd J;
  MuJoCoReference(m).at(q, p, J);
  const Eigen::MatrixXd pinv = Eigen::MatrixXd(J).completeOrthogonalDecomposition().pseudoInverse();
  return Eigen::MatrixXd::Identity(q.size(), q.size()) - pinv * J;
}

TEST(ChainKinematics, RedundantArmConvergesToTheRestPostureInTheNullSpace) {
  const ModelPtr m = load_shipped("puma560.xml");
  IkSettings ik;
  ik.rest = (Eigen::VectorXd(6) << 0.0, 0.785, -3.14, 0.0, 0.785, 0.0).finished();  // Corke's qn
  const ChainKinematics k(m.get(), ik);
  std::mt19937 rng(16);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    // Points reached by postures about the rest posture, solved from two different seeds.
    const Eigen::VectorXd q_target = ik.rest + Eigen::VectorXd::Random(6) * 0.5;
    if (!within_ranges(m.get(), q_target)) continue;
    const Eigen::Vector3d p = k.position(q_target);
    const Eigen::VectorXd seed_a = q_target + Eigen::VectorXd::Random(6) * 0.2;
    const Eigen::VectorXd seed_b = ik.rest + Eigen::VectorXd::Random(6) * 0.2;
    const auto a = k.inverse(p, seed_a), b = k.inverse(p, seed_b);
    ASSERT_TRUE(a && b);
    EXPECT_LE((k.position(*a) - p).norm(), ik.tolerance);
    EXPECT_LE((k.position(*b) - p).norm(), ik.tolerance);
    // First-order optimality of min |q - rest|^2 subject to position(q) = p: the gradient's
    // projection on the null space vanishes (no stop is active at these postures).
    EXPECT_LT((null_projector(m.get(), *a) * (*a - ik.rest)).norm(), 1e-8) << trial;
    EXPECT_LT((null_projector(m.get(), *b) * (*b - ik.rest)).norm(), 1e-8) << trial;
    EXPECT_LT((*a - *b).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    // A minimum, not any stationary point: no nearer than the posture the point came from.
    EXPECT_LE((*a - ik.rest).norm(), (q_target - ik.rest).norm() + 1e-9);
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST(ChainKinematics, WarmStartedNewtonAgreesWithTheSearchesAlongAPath) {
  // Along a path at 1 kHz (the seed 1 ms back): Newton's method on the optimality conditions
  // takes the answer in 2 steps (3 evaluations), the same posture as the damped searches reach
  // from an empty seed (the rest posture), and meets the null-space condition.
  const ModelPtr m = load_shipped("puma560.xml");
  IkSettings ik;
  ik.rest = (Eigen::VectorXd(6) << 0.0, 0.785, -3.14, 0.0, 0.785, 0.0).finished();
  const ChainKinematics k(m.get(), ik);
  const Eigen::Vector3d start = k.position(ik.rest);
  Eigen::VectorXd q = *k.inverse(start, Eigen::VectorXd());
  int worst_steps = 0;
  double worst_gap = 0, worst_null = 0;
  for (int i = 1; i <= 300; ++i) {
    const double t = 1e-3 * i;  // 0.3 s of a 0.1 m circle at 1 rad/s
    const Eigen::Vector3d p = start + 0.1 * Eigen::Vector3d(std::cos(t) - 1, std::sin(t), 0.2 * std::sin(2 * t));
    ChainKinematics::IkStats stats;
    const auto warm = k.inverse(p, q, &stats);
    ASSERT_TRUE(warm) << i;
    EXPECT_EQ(stats.position_steps, 0) << i;
    worst_steps = std::max(worst_steps, stats.null_steps);
    const auto cold = k.inverse(p, Eigen::VectorXd());
    ASSERT_TRUE(cold) << i;
    worst_gap = std::max(worst_gap, (*warm - *cold).lpNorm<Eigen::Infinity>());
    worst_null = std::max(worst_null, (null_projector(m.get(), *warm) * (*warm - ik.rest)).norm());
    EXPECT_LE((k.position(*warm) - p).norm(), ik.tolerance);
    q = *warm;
  }
  EXPECT_LE(worst_steps, 3);
  EXPECT_LT(worst_gap, 1e-8);
  EXPECT_LT(worst_null, 1e-9);
  std::printf("[ chain ] puma560  warm-started Newton: at most %d evaluations per point, %.1e rad from the "
              "searches, |N (q - rest)| <= %.1e\n",
              worst_steps, worst_gap, worst_null);
}

TEST(ChainKinematics, UserArmWithFourJointsIsPulledToRest) {
  const ModelPtr m = load_arm_text("arm4", kArm4);
  IkSettings ik;
  ik.rest = Eigen::Vector4d(0.1, 0.6, -1.2, 0.3);
  const ChainKinematics k(m.get(), ik);
  std::mt19937 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q_target = ik.rest + Eigen::VectorXd::Random(4) * 0.3;
    const Eigen::Vector3d p = k.position(q_target);
    const auto a = k.inverse(p, q_target), b = k.inverse(p, Eigen::VectorXd());
    ASSERT_TRUE(a && b);
    EXPECT_LT((null_projector(m.get(), *a) * (*a - ik.rest)).norm(), 1e-8) << trial;
    EXPECT_LT((*a - *b).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
  }
}

TEST(ChainKinematics, UnreachablePointsAreRefused) {
  const ModelPtr arm3 = load_shipped("arm3.xml"), puma = load_shipped("puma560.xml"),
                 planar = load_shipped("planar2.xml");
  const ChainKinematics k3(arm3.get(), IkSettings{}), k6(puma.get(), IkSettings{}), k2(planar.get(), IkSettings{});
  EXPECT_FALSE(k3.inverse(Eigen::Vector3d(1.0, 0.0, 0.1), Eigen::VectorXd()));   // beyond 0.583 m
  EXPECT_FALSE(k3.inverse(Eigen::Vector3d(0.01, 0.0, 0.1), Eigen::VectorXd()));  // inside the elbow's reach
  EXPECT_FALSE(k6.inverse(Eigen::Vector3d(1.5, 0.3, 0.9), Eigen::VectorXd()));   // beyond ~1 m
  // The planar arm reaches a point of its plane, not one 1 mm beside it.
  const Eigen::Vector3d in_plane = k2.position(Eigen::Vector2d(0.4, -0.8));
  EXPECT_TRUE(k2.inverse(in_plane, Eigen::VectorXd()));
  EXPECT_FALSE(k2.inverse(in_plane + Eigen::Vector3d(0, 1e-3, 0), Eigen::VectorXd()));
  EXPECT_FALSE(k2.inverse(in_plane + Eigen::Vector3d(0, 1e-8, 0), Eigen::VectorXd()));
  EXPECT_FALSE(k2.inverse(Eigen::Vector3d(0.7, 0.0, 0.5), Eigen::VectorXd()));  // beyond 0.55 m
  // Reachable by the links, but only with the shoulder beyond its stops (-90 .. 150 deg): 0.54 m
  // from the shoulder, 210 deg round from the forward horizontal. Without stops it is reached.
  const Eigen::Vector3d behind(0.54 * std::cos(210 * M_PI / 180), 0.0, 0.5 + 0.54 * std::sin(210 * M_PI / 180));
  EXPECT_FALSE(k2.inverse(behind, Eigen::VectorXd()));
  const std::string text = test::read_file(test::source_path("models/planar2.xml"));
  const ModelPtr free = test::load_model_text(edited(text, "limited=\"true\"", "limited=\"false\""));
  const ChainKinematics k2_free(free.get(), IkSettings{});
  const auto reached = k2_free.inverse(behind, Eigen::VectorXd());
  ASSERT_TRUE(reached);
  EXPECT_LE((k2_free.position(*reached) - behind).norm(), 1e-9);
}

TEST(ChainKinematics, TimingOnThePuma) {
  // Not a benchmark: a rough figure for the report, and a guard against a gross slowdown.
  const ModelPtr m = load_shipped("puma560.xml");
  const ChainKinematics k(m.get(), IkSettings{});
  Eigen::VectorXd q = Eigen::VectorXd::Random(6);
  Eigen::Matrix3Xd J(3, 6), dJ(3, 36);
  const int calls = 200000;
  double sink = 0;
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) {
    q[i % 6] += 1e-7;
    sink += k.position(q)[0];
    k.jacobian(q, J);
    sink += J(0, 0);
  }
  auto t1 = std::chrono::steady_clock::now();
  for (int i = 0; i < calls / 4; ++i) {
    q[i % 6] += 1e-7;
    k.jacobian_partials(q, dJ);
    sink += dJ(0, 0);
  }
  auto t2 = std::chrono::steady_clock::now();
  const double us = std::chrono::duration<double, std::micro>(t1 - t0).count() / calls;
  const double us_partials = std::chrono::duration<double, std::micro>(t2 - t1).count() / (calls / 4);
  std::printf("[ chain ] puma560 position + jacobian: %.3f us per call; jacobian_partials: %.3f us (%g)\n", us,
              us_partials, sink * 0);
  EXPECT_LT(us, 50.0);
}

}  // namespace
}  // namespace armsim
