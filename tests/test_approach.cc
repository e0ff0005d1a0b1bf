// The approach reference (src/task/approach.h, controllers/joint_space_task.h): limits held at
// every millisecond, no jump at the join, time-optimal against closed forms, every joint joining
// at one time, and a tracking controller on it staying under the scene's speed limit.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <armsim/controllers/joint_space_task.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include <armsim/task/approach.h>

#include "support.h"

namespace armsim {
namespace {

constexpr double kSampleStep = 1e-3;  // s: the controllers' sample time, at which the limits are checked

// q_r(t) = offset + rate t + amplitude sin(frequency t) per joint.
struct MovingTarget {
  Eigen::VectorXd offset, rate, amplitude, frequency;
  void operator()(double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot) const {
    q = offset + rate * t + amplitude.cwiseProduct((frequency * t).array().sin().matrix());
    qdot = rate + amplitude.cwiseProduct(frequency).cwiseProduct((frequency * t).array().cos().matrix());
  }
};

struct RandomCase {
  Eigen::VectorXd q0, qdot0, speed, acceleration;
  MovingTarget target;
};

// n joints, starts up to 1.5 rad off, start speeds within the limit, targets moving linearly or
// sinusoidally (or both) at up to 0.8 of the limit.
RandomCase random_case(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0), positive(0.2, 1.0);
  RandomCase c;
  c.speed = Eigen::VectorXd::NullaryExpr(n, [&] { return 0.3 + positive(rng); });
  c.acceleration = Eigen::VectorXd::NullaryExpr(n, [&] { return 0.5 + 3 * positive(rng); });
  c.q0 = Eigen::VectorXd::NullaryExpr(n, [&] { return 1.5 * unit(rng); });
  c.qdot0 = Eigen::VectorXd::NullaryExpr(n, [&] { return unit(rng); }).cwiseProduct(c.speed);
  MovingTarget& t = c.target;
  t.offset = Eigen::VectorXd::NullaryExpr(n, [&] { return 1.5 * unit(rng); });
  t.rate.resize(n);
  t.amplitude.resize(n);
  t.frequency.resize(n);
  for (int i = 0; i < n; ++i) {
    const int kind = static_cast<int>(rng() % 3);  // linear, sinusoidal, both
    const double share = 0.8 * positive(rng) * c.speed[i];
    const double linear = kind == 1 ? 0 : (kind == 0 ? 1.0 : 0.5) * share * (unit(rng) < 0 ? -1 : 1);
    t.rate[i] = linear;
    t.frequency[i] = 0.5 + 2 * positive(rng);
    t.amplitude[i] = kind == 0 ? 0 : (share - std::abs(linear)) / t.frequency[i];
  }
  return c;
}

Approach planned(const RandomCase& c) {
  Approach plan;
  EXPECT_TRUE(plan_approach(c.q0, c.qdot0, c.target, c.speed, c.acceleration, ApproachSearch{}, plan));
  return plan;
}

// One joint from rest to rest at distance d.
double rest_to_rest_join_time(double d, double v, double a) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  const JointTarget at_d = [d](double, Eigen::VectorXd& q, Eigen::VectorXd& qdot) {
    q = Eigen::VectorXd::Constant(1, d);
    qdot = Eigen::VectorXd::Zero(1);
  };
  Approach plan;
  EXPECT_TRUE(plan_approach(zero, zero, at_d, Eigen::VectorXd::Constant(1, v), Eigen::VectorXd::Constant(1, a),
                            ApproachSearch{}, plan));
  return plan.join_time();
}

TEST(Approach, RestToRestMatchesTheClosedForm) {
  const double v = 0.6, a = 1.5;  // v^2 / a = 0.24 rad: the distance beyond which the joint cruises
  for (double d : {0.01, 0.1, 0.24, 0.5, 2.0, 7.0}) {
    const double closed_form = d >= v * v / a ? d / v + v / a : 2 * std::sqrt(d / a);
    EXPECT_NEAR(rest_to_rest_join_time(d, v, a), closed_form, 1e-8) << "d = " << d;
    EXPECT_NEAR(rest_to_rest_join_time(-d, v, a), closed_form, 1e-8) << "d = " << -d;
  }
}

// From rest at 0 onto q_r(t) = 1 + 0.5 t with v = 1, a = 2, by hand: up to v in 0.5 s (0.25 rad),
// cruise t2, down to 0.5 rad/s in 0.25 s (0.1875 rad); 0.4375 + t2 = 1 + 0.5 (0.75 + t2) gives
// t2 = 1.875 s, so T = 2.625 s, where both are at 2.3125 rad.
TEST(Approach, MovingTargetMatchesTheHandSolution) {
  const JointTarget target = [](double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot) {
    q = Eigen::VectorXd::Constant(1, 1 + 0.5 * t);
    qdot = Eigen::VectorXd::Constant(1, 0.5);
  };
  Approach plan;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  ASSERT_TRUE(plan_approach(zero, zero, target, Eigen::VectorXd::Ones(1), Eigen::VectorXd::Constant(1, 2.0),
                            ApproachSearch{}, plan));
  EXPECT_NEAR(plan.join_time(), 2.625, 1e-8);
  EXPECT_NEAR(plan.joint(0).cruise_time, 1.875, 1e-7);
  Eigen::VectorXd q, qdot, qddot;
  plan.sample(plan.join_time(), q, qdot, qddot);
  EXPECT_NEAR(q[0], 2.3125, 1e-8);
}

TEST(Approach, LimitsHoldAtEveryMillisecond) {
  std::mt19937 rng(26);
  for (int trial = 0; trial < 70; ++trial) {
    const int n = 1 + trial % 7;
    const RandomCase c = random_case(rng, n);
    const Approach plan = planned(c);
    ASSERT_EQ(plan.joints(), n);
    Eigen::VectorXd q, qdot, qddot, q_next, qdot_next, qddot_next;
    for (double t = 0; t < plan.join_time(); t += kSampleStep) {
      plan.sample(t, q, qdot, qddot);
      for (int i = 0; i < n; ++i) {
        ASSERT_LE(std::abs(qdot[i]), c.speed[i] * (1 + 1e-9)) << "trial " << trial << " joint " << i << " t " << t;
        ASSERT_LE(std::abs(qddot[i]), c.acceleration[i] * (1 + 1e-9)) << "trial " << trial << " joint " << i;
      }
      // The speeds are those of the positions (a central difference, exact for these quadratics
      // away from the phase switches, which move it by at most a h^2-order term).
      const double h = 1e-6;
      plan.sample(std::max(0.0, t - h), q, qdot_next, qddot_next);
      plan.sample(t + h, q_next, qdot_next, qddot_next);
      const double span = t + h - std::max(0.0, t - h);
      for (int i = 0; i < n; ++i)
        ASSERT_NEAR((q_next[i] - q[i]) / span, qdot[i], 1e-5 * (1 + c.acceleration[i]))
            << "trial " << trial << " joint " << i << " t " << t;
    }
  }
}

TEST(Approach, JoinsWithoutAJump) {
  std::mt19937 rng(2626);
  for (int trial = 0; trial < 70; ++trial) {
    const int n = 1 + trial % 7;
    const RandomCase c = random_case(rng, n);
    const Approach plan = planned(c);
    Eigen::VectorXd q, qdot, qddot, q_r, qdot_r;
    plan.sample(plan.join_time(), q, qdot, qddot);
    c.target(plan.join_time(), q_r, qdot_r);
    EXPECT_LT((q - q_r).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    EXPECT_LT((qdot - qdot_r).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    // ... and it starts where the arm is, at its speed.
    plan.sample(0, q, qdot, qddot);
    EXPECT_LT((q - c.q0).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
    EXPECT_LT((qdot - c.qdot0).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

// Every joint's profile lasts the join time, and the join time is the slowest joint's own
// closed-form time when the joints go rest to rest (the others are slowed to match).
TEST(Approach, JointsJoinTogether) {
  const Eigen::VectorXd distance = (Eigen::VectorXd(4) << 0.05, -1.2, 3.0, 0.4).finished();
  const Eigen::VectorXd v = (Eigen::VectorXd(4) << 0.5, 1.0, 0.8, 2.0).finished();
  const Eigen::VectorXd a = (Eigen::VectorXd(4) << 3.0, 0.7, 1.1, 0.2).finished();
  double slowest = 0;
  for (int i = 0; i < 4; ++i) {
    const double d = std::abs(distance[i]);
    slowest = std::max(slowest, d >= v[i] * v[i] / a[i] ? d / v[i] + v[i] / a[i] : 2 * std::sqrt(d / a[i]));
  }
  const JointTarget target = [&](double, Eigen::VectorXd& q, Eigen::VectorXd& qdot) {
    q = distance;
    qdot = Eigen::VectorXd::Zero(4);
  };
  Approach plan;
  ASSERT_TRUE(plan_approach(Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(4), target, v, a, ApproachSearch{}, plan));
  EXPECT_NEAR(plan.join_time(), slowest, 1e-8);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(plan.joint(i).duration(), plan.join_time(), 1e-12) << "joint " << i;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    const RandomCase c = random_case(rng, 2 + trial % 6);
    const Approach p = planned(c);
    for (int i = 0; i < p.joints(); ++i) EXPECT_NEAR(p.joint(i).duration(), p.join_time(), 1e-12) << trial;
    // A moment earlier, some joint could not have made it.
    Eigen::VectorXd q_r, qdot_r;
    const double earlier = p.join_time() - 1e-6;
    if (earlier <= 0) continue;
    c.target(earlier, q_r, qdot_r);
    bool all = true;
    for (int i = 0; i < p.joints(); ++i)
      all = all && transfer_in_time(q_r[i] - c.q0[i], c.qdot0[i], qdot_r[i], c.speed[i], c.acceleration[i], earlier);
    EXPECT_FALSE(all) << "trial " << trial << ": every joint could join at " << earlier << " s already";
  }
}

TEST(Approach, OutOfReachTargetIsReported) {
  const JointTarget too_fast = [](double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot) {
    q = Eigen::VectorXd::Constant(1, 2 * t);
    qdot = Eigen::VectorXd::Constant(1, 2.0);
  };
  Approach plan;
  ApproachSearch short_search;
  short_search.horizon = 5;
  EXPECT_FALSE(plan_approach(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1), too_fast, Eigen::VectorXd::Ones(1),
                             Eigen::VectorXd::Ones(1), short_search, plan));
  EXPECT_THROW(plan_approach(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(1), too_fast, Eigen::VectorXd::Ones(2),
                             Eigen::VectorXd::Ones(2), short_search, plan),
               std::invalid_argument);
}

// The fastest joint over the whole run, at every physics step (log_interval_s = 1 ms), of a
// controller on a shipped scene with the limited approach.
double fastest_joint(const std::string& scene_name, const std::string& controller, double duration) {
  const Scene scene = load_scene(test::source_path("models/scenes/" + scene_name + ".toml"),
                                 {"log_interval_s=0.001", "duration_s=" + std::to_string(duration)});
  EXPECT_EQ(scene.approach, "limited") << scene_name;
  const RunResult r = run_scene(scene, controller);
  double fastest = 0;
  for (int j = 1; j <= scene.model->nu; ++j) {
    const int c = r.series.column("qd" + std::to_string(j));
    EXPECT_GE(c, 0);
    for (size_t row = 0; row < r.series.rows(); ++row) fastest = std::max(fastest, std::abs(r.series.at(row, c)));
  }
  EXPECT_TRUE(r.metrics.transition_time.has_value()) << scene_name << " / " << controller << " never reached the path";
  return fastest / scene.joint_speed_limit;
}

TEST(Approach, PidStaysUnderTheSpeedLimitOnTheRectangle) {
  EXPECT_LT(fastest_joint("rectangle", "pid", 36.0), 1.05);
}

TEST(Approach, PidStaysUnderTheSpeedLimitOnThePuma) {
  EXPECT_LT(fastest_joint("puma_rectangle", "pid", 12.0), 1.05);
}

TEST(Approach, DerivedAccelerationLimitIsTheMotorsAgainstTheInertia) {
  const Scene scene = test::shipped_scene("rectangle");
  const mjModel* m = scene.model.get();
  const std::vector<MotorParams> motors = motor_params(m);
  const Eigen::VectorXd speed = planned_speed_limit(motors, scene.voltage_limit, scene.joint_speed_limit);
  // The waist's motor is slower than the scene's limit; the elbow's is not.
  const double waist_no_load = motors[0].gear * motors[0].KT / motors[0].Ra * scene.voltage_limit /
                               (motors[0].gear * motors[0].gear * (motors[0].Bm + motors[0].KE * motors[0].KT / motors[0].Ra));
  EXPECT_NEAR(speed[0], kApproachMargin * kNoLoadSpeedShare * waist_no_load, 1e-12);
  EXPECT_NEAR(speed[2], kApproachMargin * scene.joint_speed_limit, 1e-12);
  // Independently: MuJoCo's own mass matrix and gravity (qfrc_bias at rest) at the start pose.
  DataPtr d = make_data(m);
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = scene.q0[i];
  mj_forward(m, d.get());
  std::vector<mjtNum> dense(static_cast<size_t>(m->nv * m->nv));
  mj_fullM(m, dense.data(), d->qM);
  // At the planned speeds the ramp-time rule binds; near the no-load speeds the torque rule does.
  int torque_bound = 0;
  for (const double no_load_share : {0.0, 0.7}) {
    Eigen::VectorXd at = speed;
    for (int i = 0; i < m->nv && no_load_share > 0; ++i)
      at[i] = no_load_share * motors[static_cast<size_t>(i)].joint_no_load_speed(scene.voltage_limit);
    const Eigen::VectorXd limit = derived_acceleration_limit(m, motors, scene.voltage_limit, at, scene.q0);
    for (int i = 0; i < m->nv; ++i) {
      const MotorParams& motor = motors[static_cast<size_t>(i)];
      const double spare = motor.gear * motor.KT / motor.Ra * scene.voltage_limit - motor.joint_damping() * at[i] -
                           std::abs(d->qfrc_bias[i]) - m->dof_frictionloss[i];
      const double torque_rule = kDerivedAccelerationShare * spare / dense[static_cast<size_t>(i * m->nv + i)];
      torque_bound += torque_rule < at[i] / kMinimumRampTime;
      EXPECT_NEAR(limit[i], std::min(torque_rule, at[i] / kMinimumRampTime), 1e-6 * limit[i]) << "joint " << i;
    }
  }
  EXPECT_GT(torque_bound, 0);
}

TEST(Approach, SceneKeyChoosesTheReference) {
  const Scene rectangle = test::shipped_scene("rectangle");
  EXPECT_EQ(rectangle.approach, "limited");
  RunOptions short_run;
  short_run.duration = 0.1;
  // The paper's ctc keeps the direct reference (its table says so: table 5); pid takes the scene's.
  const RunResult ctc = run_scene(rectangle, "ctc", short_run), pid = run_scene(rectangle, "pid", short_run);
  EXPECT_TRUE(ctc.controller_metrics.empty());
  ASSERT_EQ(pid.controller_metrics.size(), 1u);
  EXPECT_EQ(pid.controller_metrics[0].first, "approach_join_time_s");
  EXPECT_GT(pid.controller_metrics[0].second, 0.5);
  const std::string path = test::source_path("models/scenes/rectangle.toml");
  for (const std::string bad : {"approach=fast", "controllers.pid.approach=fast"}) {
    const std::string what = test::input_error_of([&] {
      const Scene s = load_scene(path, {bad});
      run_scene(s, "pid", short_run);
    });
    EXPECT_NE(what.find("approach"), std::string::npos) << bad << ": " << what;
    EXPECT_NE(what.find("rectangle.toml"), std::string::npos) << bad << ": " << what;
  }
  // "limited" needs a speed limit to plan at.
  std::string unlimited = test::shipped_scene_text("rectangle");
  const std::string limit = "joint_speed_limit_deg_s = 35.0\n";
  ASSERT_NE(unlimited.find(limit), std::string::npos);
  unlimited.replace(unlimited.find(limit), limit.size(), "");
  const std::string file = test::write_temp_file("approach_unlimited.toml", "approach = \"limited\"\n" + unlimited);
  const std::string what = test::input_error_of([&] { load_scene(file, {}); });
  EXPECT_NE(what.find("approach"), std::string::npos) << what;
  EXPECT_EQ(load_scene(file, {"approach=direct"}).approach, "direct");
  unlimited = test::write_temp_file("approach_default.toml", unlimited);
  EXPECT_EQ(load_scene(unlimited, {}).approach, "direct");
}

}  // namespace
}  // namespace armsim
