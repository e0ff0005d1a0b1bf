// armsim arm import (src/import/arm_import.h) on the published-style fixtures of tests/data/arm_import:
// the sized motors against the closed forms on the compiled model (MuJoCo's own actuator forces),
// the imported arm holding itself at rest, the scene template loading, and the bad-input rows.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <fmt/format.h>

#include <filesystem>
#include <string>

#include <armsim/arm/model.h>
#include <armsim/arm/motor.h>
#include <armsim/import/arm_import.h>
#include <armsim/scene/scene.h>
#include "support.h"

namespace armsim {
namespace {

namespace fs = std::filesystem;

std::string fixture(const std::string& name) { return test::source_path("tests/data/arm_import/" + name); }

ArmImportResult import_fixture(const std::string& name, const std::string& out_stem, const std::string& ee = "") {
  ArmImportOptions o;
  o.input = fixture(name);
  o.out = test::temp_dir("arm_import_" + out_stem) + "/" + out_stem + ".xml";
  o.ee = ee;
  return import_arm(o);
}

// Joint-side torque MuJoCo's actuator gives at voltage v and joint speed w (qfrc_actuator).
double mujoco_joint_torque(const mjModel* m, int joint, double v, double w) {
  DataPtr d = make_data(m);
  d->qvel[m->jnt_dofadr[joint]] = w;
  d->ctrl[joint] = v;
  mj_forward(m, d.get());
  return d->qfrc_actuator[m->jnt_dofadr[joint]];
}

void expect_closed_forms(const mjModel* m, int j, double torque_limit, double speed_limit, double volts) {
  SCOPED_TRACE(mj_id2name(m, mjOBJ_JOINT, j));
  const mjtNum* p = m->actuator_gainprm + j * mjNGAIN;  // Ra KE KT Bm kind
  const double n = m->actuator_gear[6 * j];
  const double stall = n * p[2] * volts / p[0], no_load = volts / (p[1] * n), back_emf = n * n * p[1] * p[2] / p[0];
  EXPECT_NEAR(stall, kStallTorquePerTorqueLimit * torque_limit, 1e-9 * torque_limit);
  EXPECT_NEAR(no_load, kNoLoadSpeedPerSpeedLimit * speed_limit, 1e-9 * speed_limit);
  EXPECT_EQ(p[3], 0.0);  // Bm: the closed forms above are then exact
  EXPECT_EQ(m->actuator_ctrlrange[2 * j + 1], volts);
  // MuJoCo's own forces: the stall torque at rest, none at the no-load speed, the back-EMF slope.
  EXPECT_NEAR(mujoco_joint_torque(m, j, volts, 0), stall, 1e-9 * stall);
  EXPECT_NEAR(mujoco_joint_torque(m, j, volts, no_load), 0, 1e-9 * stall);
  EXPECT_NEAR(mujoco_joint_torque(m, j, 0, 1.0), -back_emf, 1e-9 * back_emf);
  // Armature Jm n^2 with the mechanical time constant Jm Ra / (KT KE).
  const double jm = m->dof_armature[m->jnt_dofadr[j]] / (n * n);
  EXPECT_NEAR(jm * p[0] / (p[1] * p[2]), kMechanicalTimeConstant, 1e-12);
}

TEST(ArmImport, ServoMjcfMotorsSizedFromForcerange) {
  const ArmImportResult r = import_fixture("menagerie_style6.xml", "six", "attachment_site");
  const ModelPtr m = load_arm_model(r.arm_file);  // the contract, as every command loads it
  ASSERT_EQ(m->nu, 6);
  // The fixture's forcerange: 150 N m (class arm), 28 N m (class wrist); no velocity: the default.
  const double limits[6] = {150, 150, 150, 28, 28, 28};
  for (int j = 0; j < 6; ++j) expect_closed_forms(m.get(), j, limits[j], kDefaultSpeedLimit, kDefaultBusVoltage);
  EXPECT_EQ(m->opt.timestep, 0.001);
  EXPECT_TRUE(m->opt.disableflags & mjDSBL_CONTACT);
  for (int j = 0; j < 6; ++j) EXPECT_EQ(m->dof_damping[m->jnt_dofadr[j]], 0.0) << "servo damping kept on joint " << j;
  // ee and payload where the published attachment site was (0.08 m along y of wrist_3_link).
  const int ee = mj_name2id(m.get(), mjOBJ_SITE, "ee"), payload = mj_name2id(m.get(), mjOBJ_BODY, "payload");
  ASSERT_GE(ee, 0);
  ASSERT_GE(payload, 0);
  const int wrist3 = mj_name2id(m.get(), mjOBJ_BODY, "wrist_3_link");
  EXPECT_EQ(m->site_bodyid[ee], wrist3);
  EXPECT_EQ(m->body_parentid[payload], wrist3);
  EXPECT_NEAR(m->site_pos[3 * ee + 1], 0.08, 1e-12);
  // The missing mesh's geom is gone, and every body with geoms has one drawn (groups 0-2).
  for (int b = 1; b < m->nbody; ++b) {
    bool any = false, drawn = false;
    for (int g = 0; g < m->ngeom; ++g)
      if (m->geom_bodyid[g] == b) any = true, drawn = drawn || m->geom_group[g] < 3;
    EXPECT_EQ(any, drawn) << "body " << mj_id2name(m.get(), mjOBJ_BODY, b);
  }
  EXPECT_EQ(m->nmesh, 0);
  bool warned_forcerange = false, warned_damping = false, warned_mesh = false;
  for (const std::string& w : r.warnings) {
    warned_forcerange = warned_forcerange || w.find("forcerange") != std::string::npos;
    warned_damping = warned_damping || w.find("damping 200") != std::string::npos;
    warned_mesh = warned_mesh || w.find("base_mesh") != std::string::npos;
  }
  EXPECT_TRUE(warned_forcerange && warned_damping && warned_mesh);
}

TEST(ArmImport, UrdfMotorsSizedFromEffortAndVelocity) {
  const ArmImportResult r = import_fixture("four_joint.urdf", "four");
  const ModelPtr m = load_arm_model(r.arm_file);
  ASSERT_EQ(m->nu, 4);
  const double effort[4] = {60, 80, 40, 10}, velocity[4] = {2.0, 2.0, 2.5, 3.0};
  for (int j = 0; j < 4; ++j) expect_closed_forms(m.get(), j, effort[j], velocity[j], kDefaultBusVoltage);
  // The tool frame on the fixed joint is kept as a body, and the hand is put there.
  const int ee = mj_name2id(m.get(), mjOBJ_SITE, "ee");
  ASSERT_GE(ee, 0);
  EXPECT_EQ(m->site_bodyid[ee], mj_name2id(m.get(), mjOBJ_BODY, "tool0"));
}

// A motor table given by the user is used as it is (CSV and TOML alike): gainprm, gear, armature.
TEST(ArmImport, MotorTableIsTakenAsGiven) {
  const std::string csv = test::write_temp_file("motors.csv",
                                                "joint,Ra,KE,KT,Bm,Jm,gear\n"
                                                "joint1,2.5,0.1,0.11,0.001,2e-5,100\njoint2,2.6,0.12,0.13,0.002,3e-5,120\n"
                                                "joint3,2.7,0.14,0.15,0.003,4e-5,80\njoint4,2.8,0.16,0.17,0.004,5e-5,60\n");
  const std::string toml = test::write_temp_file("motors.toml",
                                                 "[joint1]\nRa = 2.5\nKE = 0.1\nKT = 0.11\nBm = 0.001\nJm = 2e-5\ngear = 100\n"
                                                 "[joint2]\nRa = 2.6\nKE = 0.12\nKT = 0.13\nBm = 0.002\nJm = 3e-5\ngear = 120\n"
                                                 "[joint3]\nRa = 2.7\nKE = 0.14\nKT = 0.15\nBm = 0.003\nJm = 4e-5\ngear = 80\n"
                                                 "[joint4]\nRa = 2.8\nKE = 0.16\nKT = 0.17\nBm = 0.004\nJm = 5e-5\ngear = 60\n");
  const double gear[4] = {100, 120, 80, 60};
  for (const std::string& table : {csv, toml}) {
    SCOPED_TRACE(table);
    ArmImportOptions o;
    o.input = fixture("four_joint.urdf");
    o.out = test::temp_dir("arm_import_table") + "/table.xml";
    o.motors_file = table;
    const ModelPtr m = load_arm_model(import_arm(o).arm_file);
    for (int j = 0; j < 4; ++j) {
      const mjtNum* p = m->actuator_gainprm + j * mjNGAIN;
      EXPECT_DOUBLE_EQ(p[0], 2.5 + 0.1 * j);
      EXPECT_DOUBLE_EQ(p[1], 0.1 + 0.02 * j);
      EXPECT_DOUBLE_EQ(p[2], 0.11 + 0.02 * j);
      EXPECT_DOUBLE_EQ(p[3], 0.001 * (j + 1));
      EXPECT_EQ(m->actuator_gear[6 * j], gear[j]);
      EXPECT_NEAR(m->dof_armature[m->jnt_dofadr[j]], (2e-5 + 1e-5 * j) * gear[j] * gear[j], 1e-12);
    }
  }
}

// The imported arm holds itself at the template's rest posture: mj_inverse's torque at rest is
// within each motor's stall torque, and the template loads with the scene loader.
TEST(ArmImport, HoldsItselfAtRestAndTheTemplateLoads) {
  for (const std::string& name : {std::string("menagerie_style6.xml"), std::string("four_joint.urdf")}) {
    SCOPED_TRACE(name);
    const ArmImportResult r = import_fixture(name, "hold");
    const Scene s = load_scene(r.scene_file);
    const mjModel* m = s.model.get();
    ASSERT_EQ(s.rest_q.size(), m->nu);
    DataPtr d = make_data(m);
    for (int j = 0; j < m->njnt; ++j) d->qpos[m->jnt_qposadr[j]] = s.rest_q[j];
    mj_inverse(m, d.get());
    const std::vector<MotorParams> motors = motor_params(m);
    for (int j = 0; j < m->njnt; ++j)
      EXPECT_LT(std::abs(d->qfrc_inverse[m->jnt_dofadr[j]]), motors[j].joint_stall_torque(s.voltage_limit)) << "joint " << j;
    // The path starts where inverse kinematics put the start pose.
    EXPECT_LT((s.kinematics->position(s.q0) - s.path->sample(0).position).norm(), 1e-6);
  }
}

TEST(ArmImport, CheckReportsEveryViolationWithItsFix) {
  const ArmCheckReport bad = check_arm_file(fixture("menagerie_style6.xml"));
  // Six position servos (not DC motors), one of them with an asymmetric ctrlrange, no ee site, no
  // payload body; the missing mesh, the forceranges and the 2 ms step are warnings.
  int motors = 0, ee = 0, payload = 0, limits = 0, forceranges = 0;
  for (const ArmViolation& v : bad.violations) {
    EXPECT_FALSE(v.fix.empty()) << v.what;
    motors += v.what.find("not an armature DC motor") != std::string::npos;
    ee += v.what.find("site 'ee'") != std::string::npos;
    payload += v.what.find("body 'payload'") != std::string::npos;
    limits += v.what.find("actuator 'shoulder_lift': every motor needs ctrllimited") != std::string::npos;
  }
  for (const std::string& w : bad.warnings) forceranges += w.find("forcerange clips") != std::string::npos;
  EXPECT_EQ(limits, 1);
  EXPECT_EQ(forceranges, 6);
  EXPECT_EQ(motors, 6);
  EXPECT_EQ(ee, 1);
  EXPECT_EQ(payload, 1);
  EXPECT_EQ(bad.violations.size(), 9u);
  ASSERT_FALSE(bad.warnings.empty());
  EXPECT_NE(bad.warnings[0].find("base_mesh"), std::string::npos);
  const ArmImportResult r = import_fixture("four_joint.urdf", "check");
  const ArmCheckReport good = check_arm_file(r.arm_file);
  EXPECT_TRUE(good.violations.empty());
  EXPECT_LE(good.reach_min, good.reach_max);
  EXPECT_GT(good.reach_max, 0.1);
  // The holding torque of joint 2 (a horizontal axis) with 1 kg at the hand: the arm's own
  // gravity torque plus the payload's weight times the hand's horizontal lever arm about the axis.
  ASSERT_EQ(good.gravity_torque.size(), 4);
  const ModelPtr m = load_arm_model(r.arm_file);
  DataPtr d = make_data(m.get());
  mj_inverse(m.get(), d.get());
  const Eigen::Vector3d anchor = Eigen::Map<const Eigen::Vector3d>(d->xanchor + 3), axis = Eigen::Map<const Eigen::Vector3d>(d->xaxis + 3);
  const Eigen::Vector3d lever = good.hand_rest - anchor, weight(0, 0, -kCheckPayloadKg * 9.81);
  const double payload_torque = -axis.dot(lever.cross(weight));  // what the motor must supply
  EXPECT_NEAR(good.gravity_torque[1], d->qfrc_inverse[1] + payload_torque, 1e-9);
}

// The commands: `arm import` prints the motor table it wrote (the shoulder's stall torque, no-load
// speed and back-EMF damping as the compiled model's gainprm give them); `check ARM.xml` is the
// arm alone: 0 and the hand, reach and holding on the imported arm, 1 and all 9 violations on the
// published one.
TEST(ArmImport, Commands) {
  const std::string dir = test::temp_dir("arm_import_cli");
  const test::CommandResult imported =
      test::run_armsim("arm import " + fixture("menagerie_style6.xml") + " --out " + dir + "/six.xml");
  ASSERT_EQ(imported.exit_code, 0) << imported.output;
  const ModelPtr m = load_arm_model(dir + "/six.xml");
  const MotorParams shoulder = motor_params(m.get(), 1);
  const double v = m->actuator_ctrlrange[3];
  EXPECT_NE(imported.output.find(fmt::format("{:>11.4g} {:>13.4g} {:>14.4g}", shoulder.joint_stall_torque(v),
                                             shoulder.joint_no_load_speed(v), shoulder.joint_damping())),
            std::string::npos)
      << imported.output;
  EXPECT_TRUE(fs::exists(dir + "/six.toml"));
  const test::CommandResult good = test::run_armsim("check " + dir + "/six.xml");
  EXPECT_EQ(good.exit_code, 0) << good.output;
  EXPECT_NE(good.output.find("0 violations"), std::string::npos) << good.output;
  EXPECT_NE(good.output.find("reach: the hand"), std::string::npos) << good.output;
  const test::CommandResult bad = test::run_armsim("check " + fixture("menagerie_style6.xml"));
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  size_t violations = 0;
  for (size_t at = bad.output.find("VIOLATION"); at != std::string::npos; at = bad.output.find("VIOLATION", at + 1)) ++violations;
  EXPECT_EQ(violations, 9u) << bad.output;
}

// Bad input: exit 2, a message naming the file and what is wrong, nothing written.
TEST(ArmImport, BadInputExitsTwoAndWritesNothing) {
  const std::string dir = test::temp_dir("arm_import_bad");
  const std::string not_xml = test::write_temp_file("not_an_arm.xml", "this is not XML <");
  const std::string no_joints = test::write_temp_file(
      "no_joints.xml", "<mujoco><worldbody><body name=\"b\"><geom size=\"0.1\"/></body></worldbody></mujoco>");
  struct Row {
    std::string args, message;
  } rows[] = {
      {dir + "/missing.xml", "missing.xml: no such arm file"},
      {not_xml, "not_an_arm.xml: not an XML file"},
      {no_joints, "no_joints.xml: no joints"},
      {fixture("four_joint.urdf") + " --ee no_such_body", "--ee 'no_such_body'"},
      {fixture("four_joint.urdf") + " --motors " + test::write_temp_file("short.csv", "joint,Ra,KE,KT,Bm,Jm,gear\njoint1,1,1,1,0,0,10\n"),
       "short.csv: no row for joint 'joint2'"},
  };
  for (const Row& row : rows) {
    SCOPED_TRACE(row.args);
    const std::string out = dir + "/out.xml";
    const test::CommandResult c = test::run_armsim("arm import " + row.args + " --out " + out);
    EXPECT_EQ(c.exit_code, 2) << c.output;
    EXPECT_NE(c.output.find(row.message), std::string::npos) << c.output;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir + "/out.toml"));
  }
}

}  // namespace
}  // namespace armsim
