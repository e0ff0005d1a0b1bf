// The plant's parameter errors ([plant], [events.plant]) change what they should and nothing else,
// events change the plant at their time, and `armsim check` judges every stretch of the run.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>

#include <armsim/arm/motor.h>
#include <armsim/scene/feasibility.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

Scene circle_with(const std::string& extra, const std::string& name = "plant_errors") {
  return load_validated_scene(test::write_temp_file(name + ".toml", test::shipped_scene_text("circle") + extra));
}

// The model arrays parameter errors may touch, by name.
std::map<std::string, std::vector<double>> arrays(const mjModel* m) {
  const auto copy = [](const mjtNum* p, int count) { return std::vector<double>(p, p + count); };
  return {{"body_mass", copy(m->body_mass, m->nbody)},         {"body_inertia", copy(m->body_inertia, 3 * m->nbody)},
          {"body_pos", copy(m->body_pos, 3 * m->nbody)},       {"body_ipos", copy(m->body_ipos, 3 * m->nbody)},
          {"site_pos", copy(m->site_pos, 3 * m->nsite)},       {"dof_armature", copy(m->dof_armature, m->nv)},
          {"dof_damping", copy(m->dof_damping, m->nv)},        {"dof_frictionloss", copy(m->dof_frictionloss, m->nv)},
          {"actuator_gainprm", copy(m->actuator_gainprm, mjNGAIN * m->nu)}};
}

// Every key scales exactly the entries it names, by its factor, and leaves every other bit alone.
TEST(PlantErrors, EachKeyScalesItsOwnValuesAndNothingElse) {
  const Scene nominal = circle_with("");
  const mjModel* m = nominal.model.get();
  const int elbow = 2, forearm = m->jnt_bodyid[elbow], ee = mj_name2id(m, mjOBJ_SITE, "ee");
  const int payload = mj_name2id(m, mjOBJ_BODY, "payload");
  // key -> (array, entries of the elbow's motor, joint or link that the factor multiplies)
  const std::map<std::string, std::pair<std::string, std::vector<int>>> expected = {
      {"link_mass_scale", {"body_mass", {forearm}}},
      {"ra_scale", {"actuator_gainprm", {elbow * mjNGAIN + 0}}},
      {"ke_scale", {"actuator_gainprm", {elbow * mjNGAIN + 1}}},
      {"kt_scale", {"actuator_gainprm", {elbow * mjNGAIN + 2}}},
      {"bm_scale", {"actuator_gainprm", {elbow * mjNGAIN + 3}}},
      {"jm_scale", {"dof_armature", {elbow}}},
      {"viscous_friction_scale", {"dof_damping", {elbow}}},
      {"dry_friction_scale", {"dof_frictionloss", {elbow}}},
      {"link_length_scale", {"site_pos", {3 * ee, 3 * ee + 1, 3 * ee + 2}}},
  };
  ASSERT_EQ(expected.size(), ParameterErrors::fields().size());
  const auto before = arrays(m);
  for (const auto& [key, where] : expected) {
    SCOPED_TRACE(key);
    const Scene s = circle_with("\n[plant]\n" + key + " = [1.0, 1.0, 1.25]\n");
    const auto after = arrays(s.plant_model.get());
    for (const auto& [name, values] : before) {
      for (size_t i = 0; i < values.size(); ++i) {
        const bool scaled = name == where.first && std::count(where.second.begin(), where.second.end(), int(i));
        // link_length_scale also moves the payload body and the forearm's centre of mass; the
        // link mass scale also scales the forearm's inertia.
        const bool also = (key == "link_length_scale" && ((name == "body_pos" && int(i) / 3 == payload) ||
                                                          (name == "body_ipos" && int(i) / 3 == forearm))) ||
                          (key == "link_mass_scale" && name == "body_inertia" && int(i) / 3 == forearm);
        if (scaled || also) {
          EXPECT_DOUBLE_EQ(after.at(name)[i], 1.25 * values[i]) << name << "[" << i << "]";
        } else {
          EXPECT_EQ(after.at(name)[i], values[i]) << name << "[" << i << "]";
        }
      }
    }
  }
}

// Ra +20 % lowers the stall torque by 1/1.2 (KT V / Ra), as MuJoCo's actuator force shows.
TEST(PlantErrors, HigherResistanceLowersTheStallTorqueByTheClosedForm) {
  const Scene nominal = circle_with(""), warm = circle_with("\n[plant]\nra_scale = [1.2, 1.2, 1.2]\n");
  std::vector<double> stall;
  for (const mjModel* m : {nominal.plant_model.get(), warm.plant_model.get()}) {
    DataPtr d = make_data(m);
    for (int i = 0; i < m->nu; ++i) d->ctrl[i] = 10.0;
    mj_forward(m, d.get());  // at rest: qvel = 0
    for (int i = 0; i < m->nu; ++i) stall.push_back(d->actuator_force[i]);
  }
  const std::vector<MotorParams> motors = motor_params(nominal.model.get());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(stall[i], motors[i].KT / motors[i].Ra * 10.0, 1e-12);
    EXPECT_NEAR(stall[3 + i] / stall[i], 1 / 1.2, 1e-12);
  }
}

// A longer forearm moves the end-effector the metrics measure: the elbow-to-hand distance grows
// by the factor, the shoulder-to-elbow one does not.
TEST(PlantErrors, LinkLengthMovesTheTrueEndEffector) {
  const Scene nominal = circle_with(""), longer = circle_with("\n[plant]\nlink_length_scale = [1.0, 1.0, 1.1]\n");
  std::vector<std::pair<double, double>> lengths;
  for (const mjModel* m : {nominal.plant_model.get(), longer.plant_model.get()}) {
    DataPtr d = make_data(m);
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = nominal.q0[i];
    mj_kinematics(m, d.get());
    const Eigen::Map<const Eigen::Vector3d> shoulder(d->xanchor + 3), elbow(d->xanchor + 6);
    const Eigen::Map<const Eigen::Vector3d> hand(d->site_xpos + 3 * mj_name2id(m, mjOBJ_SITE, "ee"));
    lengths.emplace_back((elbow - shoulder).norm(), (hand - elbow).norm());
  }
  EXPECT_NEAR(lengths[1].first, lengths[0].first, 1e-15);
  EXPECT_NEAR(lengths[1].second, 1.1 * lengths[0].second, 1e-12);
  // The controllers keep the nominal arm.
  EXPECT_EQ(longer.kinematics->position(nominal.q0), nominal.kinematics->position(nominal.q0));
}

// [events.plant] changes the truth at its time, over what [plant] set; a payload can be removed.
TEST(PlantEvents, ParametersChangeAtTheirTimeAndPayloadsComeOff) {
  const Scene s = circle_with(R"(
[plant]
kt_scale = [0.9, 0.9, 0.9]

[[events]]
time_s = 0.5
[events.plant]
ra_scale = [1.3, 1.3, 1.3]

[[events]]
time_s = 0.8
payload_kg = 0.0
)");
  const double ra = s.model->actuator_gainprm[0], kt = s.model->actuator_gainprm[2];
  ASSERT_EQ(s.events.size(), 3u);  // 0.5, 0.8 and the circle's own 8 kg at 25 s
  EXPECT_DOUBLE_EQ(s.events[0].plant_errors.kt_scale[0], 0.9);  // [plant]'s stay in force
  SceneStepper stepper(s, "ctc");
  std::vector<double> ra_seen, kt_seen;
  while (stepper.time() < 1.0 - 1e-9) {
    stepper.step();
    const mjModel* m = stepper.plant().model();
    if (stepper.step_index() == 499 || stepper.step_index() == 501) {
      ra_seen.push_back(m->actuator_gainprm[0]);
      kt_seen.push_back(m->actuator_gainprm[2]);
    }
  }
  EXPECT_EQ(ra_seen[0], ra);
  EXPECT_DOUBLE_EQ(ra_seen[1], 1.3 * ra);
  EXPECT_DOUBLE_EQ(kt_seen[0], 0.9 * kt);
  EXPECT_DOUBLE_EQ(kt_seen[1], 0.9 * kt);

  const Scene lifted = circle_with("\n[[events]]\ntime_s = 30.0\npayload_kg = 0.0\n", "lifted");
  SceneStepper later(lifted, "ctc");
  RunOptions o;
  o.duration = 31;
  const RunResult r = run_scene(later, lifted, o);
  const size_t payload_col = std::find(r.series.columns.begin(), r.series.columns.end(), "payload_kg") - r.series.columns.begin();
  EXPECT_EQ(r.series.at(2600, payload_col), 8.0);   // t = 26 s
  EXPECT_EQ(r.series.at(3050, payload_col), 0.0);   // t = 30.5 s
}

// A disturbance torque changes the voltage the path needs by Ra / (gear KT) per N m (the motor's
// inverse at the same joint speed), only while it acts; the phases follow the events.
TEST(PlantEvents, FeasibilityJudgesEveryPhaseWithItsDisturbance) {
  const Scene s = circle_with(R"(
[[events]]
time_s = 10.0
disturbance_nm = [0.0, 5.0, 0.0]
duration_s = 2.0
)");
  const std::vector<PlantPhase> phases = plant_phases(s);
  ASSERT_EQ(phases.size(), 4u);
  const double starts[] = {0, 10, 12, 25};
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(phases[k].start, starts[k]);
  EXPECT_EQ(phases[1].disturbance_nm[1], 5.0);
  EXPECT_EQ(phases[2].disturbance_nm.norm(), 0.0);
  EXPECT_EQ(phases[3].payload_kg, 8.0);
  EXPECT_EQ(phases[2].cause, "disturbance ends at 12 s");
  EXPECT_EQ(phases[3].cause, "event at 25 s: payload 8 kg");
  // One instant (start = end) with and without the disturbance.
  PlantPhase at = phases[1], calm = phases[1];
  at.end = at.start;
  calm.end = calm.start;
  calm.disturbance_nm.setZero();
  const FeasibilityReport with = path_feasibility(s, at, 1), without = path_feasibility(s, calm, 1);
  const MotorParams shoulder = motor_params(s.plant_model.get())[1];
  const double shift = shoulder.Ra / (shoulder.gear * shoulder.KT) * 5.0;
  EXPECT_NEAR(std::abs(with.max_abs_voltage[1] - without.max_abs_voltage[1]), shift, 1e-9);
  EXPECT_EQ(with.max_abs_voltage[0], without.max_abs_voltage[0]);
}

// `armsim check`: one verdict per phase; exit 1 when a phase needs more than the motors or the
// stated joint speed limit allow.
TEST(PlantEvents, CheckGivesAVerdictPerPhaseAndFailsOnAnyExcess) {
  const std::string ok = test::write_temp_file("check_ok.toml", test::shipped_scene_text("circle") +
                                                                   "\n[[events]]\ntime_s = 30.0\n[events.plant]\nra_scale = [1.3, 1.3, 1.3]\n");
  const auto good = test::run_armsim("check " + ok);
  EXPECT_EQ(good.exit_code, 0) << good.output;
  EXPECT_NE(good.output.find("event at 30 s: plant ra_scale [1.3, 1.3, 1.3]"), std::string::npos) << good.output;
  EXPECT_EQ(std::count(good.output.begin(), good.output.end(), '\n') - 0, 9) << good.output;  // 3 tables, path, 3 phases

  const std::string heavy = test::write_temp_file("check_heavy.toml", test::shipped_scene_text("circle") +
                                                                         "\n[[events]]\ntime_s = 40.0\npayload_kg = 20.0\n");
  const auto over = test::run_armsim("check " + heavy);
  EXPECT_EQ(over.exit_code, 1) << over.output;
  EXPECT_NE(over.output.find("event at 40 s: payload 20 kg: voltages"), std::string::npos) << over.output;
  EXPECT_NE(over.output.find("EXCEEDED"), std::string::npos) << over.output;

  std::string slow_text = test::shipped_scene_text("circle");
  const std::string limit = "joint_speed_limit_deg_s = 35.0";  // the paper's
  ASSERT_NE(slow_text.find(limit), std::string::npos);
  slow_text.replace(slow_text.find(limit), limit.size(), "joint_speed_limit_deg_s = 5.0");
  const auto fast = test::run_armsim("check " + test::write_temp_file("check_slow.toml", slow_text));
  EXPECT_EQ(fast.exit_code, 1) << fast.output;
  EXPECT_NE(fast.output.find("(limit 5.0 deg/s) EXCEEDED"), std::string::npos) << fast.output;
}

}  // namespace
}  // namespace armsim
