// The baselines of issue 11: independent joint PID (pid) and computed torque with integral action
// (ctc-i). Each claim is checked against something the controllers do not compute themselves:
// ctc as the negative control, the joint-space inertia for ctc's predicted offset, and the same
// controller with its anti-windup switched off.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>

#include <armsim/controllers/anti_windup_integral.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// Largest value of `column` over the logged rows with from <= t < to.
double worst(const RunResult& r, const std::string& column, double from, double to) {
  const int t = r.series.column("t"), c = r.series.column(column);
  EXPECT_GE(c, 0) << column;
  double out = 0;
  for (size_t row = 0; row < r.series.rows(); ++row) {
    const double time = r.series.at(row, t);
    if (time >= from - 1e-9 && time < to - 1e-9) out = std::max(out, std::abs(r.series.at(row, c)));
  }
  return out;
}

double last(const RunResult& r, const std::string& column) { return r.series.at(r.series.rows() - 1, r.series.column(column)); }

// The scene with [controllers.NAME] replaced by `params` (in memory: nothing else changes).
Scene with_params(Scene s, const std::string& controller, const toml::table& params) {
  auto doc = std::make_shared<toml::table>(*s.document);
  doc->insert_or_assign("controllers", toml::table{{controller, params}});
  s.document = doc;
  return s;
}

TEST(AntiWindupIntegral, FreezesOnlyAJointWhoseErrorDeepensItsSaturation) {
  AntiWindupIntegral clamped(4, true), plain(4, false);
  // Joint 1 beyond +12 V with an error pushing it further up: frozen. Joint 2 beyond -12 V with an
  // error pulling it back: integrated. Joint 3 inside the limit, joint 4 exactly at it: integrated.
  const Eigen::Vector4d error(0.1, 0.1, -0.2, 0.3), volts(12.5, -30, -5, 12);
  clamped.accumulate(error, volts, 12, 0.5);
  plain.accumulate(error, volts, 12, 0.5);
  EXPECT_EQ(clamped.frozen_joints(), 1);
  EXPECT_EQ(clamped.value(), Eigen::Vector4d(0, 0.05, -0.1, 0.15));
  EXPECT_EQ(plain.frozen_joints(), 0);
  EXPECT_EQ(plain.value(), Eigen::Vector4d(0.05, 0.05, -0.1, 0.15));
}

TEST(Baselines, BothRecoverFromThePapersPayloadWhereComputedTorqueIsLost) {
  const Scene circle = test::shipped_scene("circle");
  RunOptions o;
  o.duration = 35;  // the 8 kg arrive at 25 s
  const RunResult ctc = run_scene(circle, "ctc", o);
  EXPECT_GT(worst(ctc, "dp", 30, 35), 0.05) << "the negative control: without integral action the hand sags";
  const RunResult ctci = run_scene(circle, "ctc-i", o), pid = run_scene(circle, "pid", o);
  for (const RunResult* r : {&ctci, &pid}) {
    const std::string& name = r->controller;
    ASSERT_TRUE(r->complete) << name;
    EXPECT_LT(worst(*r, "dp", 5, 25), 1e-3) << name << " tracks before the payload";
    // The requirement: back under 5 mm within 5 s of the payload, and staying there.
    EXPECT_LT(worst(*r, "dp", 30, 35), 5e-3) << name;
    EXPECT_LT(worst(*r, "dp", 33, 35), 1e-3) << name << ": the integral has absorbed the weight";
  }
  // Their own figures (measured: 8.3 mm peak for ctc-i, under 5 mm 0.3 s later; 0.65 mm for pid):
  // ctc-i's motor inverse cancels the motors' back-EMF damping, which pid keeps as stiffness.
  EXPECT_GT(worst(ctci, "dp", 25, 27), 2e-3) << "the payload shows";
  EXPECT_LT(worst(ctci, "dp", 26, 35), 5e-3) << "within 1 s";
  EXPECT_LT(worst(pid, "dp", 25, 35), 2e-3) << "pid never leaves 2 mm";
}

TEST(Baselines, IntegralActionRemovesAConstantDisturbancesOffset) {
  // A constant torque on every joint from 1 s on. Computed torque's joint error settles where
  // Kp e = -M(q)^-1 d; with integral action it goes to zero. ctc is stiffened (Kp 400, Kv 40) so
  // that its offset stays small enough for M(q) to be read at one posture, and the torques are
  // large against the dry friction ctc compensates along its wanted (offset) velocity.
  std::string text = replaced(test::shipped_scene_text("rectangle"), "kp = 12.0\nkv = 7.0", "kp = 400.0\nkv = 40.0");
  text += "\n[[events]]\ntime_s = 1.0\ndisturbance_nm = [20.0, 40.0, 2.0]\nduration_s = 3600.0\n";
  const Scene s = load_validated_scene(test::write_temp_file("disturbed.toml", text));
  RunOptions o;
  o.duration = 8;
  const Eigen::Vector3d d(20.0, 40.0, 2.0);
  auto joint_error = [](const RunResult& r) {
    Eigen::Vector3d e;
    for (int i = 0; i < 3; ++i) {
      const std::string j = std::to_string(i + 1);
      e[i] = last(r, "diag_q_ref" + j) - last(r, "q" + j);
    }
    return e;
  };
  const RunResult ctc = run_scene(s, "ctc", o);
  // The independent reference: the plant's joint-space inertia at the final posture.
  const mjModel* m = s.plant_model.get();
  mjData* data = mj_makeData(m);
  for (int i = 0; i < 3; ++i) data->qpos[i] = last(ctc, "q" + std::to_string(i + 1));
  mj_forward(m, data);
  Eigen::Matrix3d M;
  mj_fullM(m, M.data(), data->qM);  // symmetric: row- or column-major alike
  mj_deleteData(data);
  const Eigen::Vector3d predicted = -M.inverse() * d / 400.0;
  const Eigen::Vector3d offset = joint_error(ctc);
  EXPECT_LT((offset - predicted).norm(), 0.05 * predicted.norm()) << offset.transpose() << " vs " << predicted.transpose();
  EXPECT_GT(last(ctc, "dp"), 5e-3);
  for (const char* name : {"ctc-i", "pid"}) {
    const RunResult r = run_scene(s, name, o);
    EXPECT_LT(joint_error(r).norm(), 1e-3 * predicted.norm()) << name << ": " << joint_error(r).transpose();
    EXPECT_LT(worst(r, "dp", 4, 8), 2e-4) << name;
  }
}

TEST(Baselines, AntiWindupKeepsTheIntegralBoundedThroughALongSaturation) {
  // Started 27 cm off the path (some 30 degrees on each joint): the voltages stay at the limit
  // for the first 1.5 s of the approach.
  // The direct reference: the limited approach would keep the voltages off the limit.
  std::string text = replaced(test::shipped_scene_text("rectangle"), "initial_q_deg = [-8.0, 18.0, -72.0]",
                              "initial_q_deg = [-35.0, 50.0, -110.0]\napproach = \"direct\"");
  const Scene far = load_validated_scene(test::write_temp_file("far.toml", text));
  RunOptions o;
  o.duration = 6;
  for (const char* name : {"ctc-i", "pid"}) {
    const RunResult with = run_scene(far, name, o);
    const RunResult without = run_scene(with_params(far, name, toml::table{{"anti_windup", false}}), name, o);
    EXPECT_GT(worst(with, "diag_saturated", 0, 0.2), 0.5) << name << ": the start saturates";
    double bounded = 0, wound = 0;
    for (int i = 1; i <= 3; ++i) {
      bounded = std::max(bounded, worst(with, "diag_int_e" + std::to_string(i), 0, 6));
      wound = std::max(wound, worst(without, "diag_int_e" + std::to_string(i), 0, 6));
    }
    EXPECT_LT(bounded, 0.1 * wound) << name;
    // The wound-up integral overshoots the path and has to unwind before the hand can settle
    // (measured: pid reaches the path at 1.9 s with anti-windup, 4.7 s without; ctc-i's plain
    // integral keeps it at the voltage limit and off the path to the end).
    ASSERT_TRUE(with.metrics.transition_time) << name;
    EXPECT_LT(*with.metrics.transition_time, 0.6 * without.metrics.transition_time.value_or(INFINITY)) << name;
    EXPECT_LT(with.metrics.fraction_at_voltage_limit, 0.6 * without.metrics.fraction_at_voltage_limit) << name;
  }
}

TEST(Baselines, RunOnTheSixJointPuma) {
  const Scene puma = test::shipped_scene("puma_circle");
  for (const char* name : {"ctc-i", "pid"}) {
    const RunResult r = run_scene(puma, name);
    ASSERT_TRUE(r.complete) << name;
    EXPECT_GE(r.series.column("diag_int_e6"), 0) << name;
    ASSERT_TRUE(r.metrics.transition_time) << name;
    EXPECT_LT(*r.metrics.transition_time, 2.0) << name;
    EXPECT_LT(r.metrics.max_error_after_reach_mm, 5.0) << name << ", 2 kg payload included";
  }
}

}  // namespace
}  // namespace armsim
