// Bringing a published arm to armsim's contract (models/README.md), and checking an arm alone.
//
// import_arm: an MJCF or URDF file (MuJoCo compiles both) becomes an armsim arm: every actuator is
// replaced by one armature DC motor per hinge joint, sized from the joint's torque and speed
// limits (size_motor) or read from a motor table; the `ee` site and the `payload` body are added;
// the timestep is 1 ms; geoms whose mesh files are missing are dropped and collision geoms are
// made visible; contacts are turned off; servo terms (actuator forcerange, servo-sized joint
// damping) are removed. A scene template beside the arm (ARM.toml) puts a small circle in front
// of the hand. docs/own-arm.md gives the rules and formulas.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <armsim/arm/model.h>
#include <armsim/arm/motor.h>

namespace armsim {

// The sizing rule: the motor's stall torque at the bus voltage is the joint's torque limit, and
// its no-load speed twice the joint's speed limit (so at the rated speed half the stall torque is
// left). Bm = 0 (the joint keeps its own friction); KE = KT; the gear puts the motor's no-load
// speed near kMotorNoLoadSpeed; the rotor inertia gives a mechanical time constant
// Jm Ra / (KT KE) of kMechanicalTimeConstant.
constexpr double kStallTorquePerTorqueLimit = 1.0;
constexpr double kNoLoadSpeedPerSpeedLimit = 2.0;
constexpr double kMotorNoLoadSpeed = 300.0;         // rad/s at the motor shaft (about 2900 rpm)
constexpr double kMechanicalTimeConstant = 0.005;   // s
constexpr double kDefaultBusVoltage = 24.0;         // V
constexpr double kDefaultSpeedLimit = 2.0;          // rad/s, when the file states none

// A DC motor whose joint-side stall torque n KT V / Ra is kStallTorquePerTorqueLimit x
// torque_limit and whose no-load speed V / (KE n) is kNoLoadSpeedPerSpeedLimit x speed_limit, at
// bus voltage V. Its back-EMF damping n^2 KE KT / Ra is then stall torque / no-load speed.
MotorParams size_motor(double torque_limit, double speed_limit, double bus_voltage);

struct ArmImportOptions {
  std::string input;        // MJCF (.xml) or URDF (.urdf, or a <robot> root)
  std::string out;          // ARM.xml; the scene template goes beside it as ARM.toml
  std::string ee;           // a body or site of the input where ee/payload go; empty: the last body
  std::string motors_file;  // a motor table (.csv or .toml: joint, Ra, KE, KT, Bm, Jm, gear); empty: sized
  double bus_voltage = kDefaultBusVoltage;
  double default_speed_limit = kDefaultSpeedLimit;
  bool keep_contacts = false;
};

struct ImportedMotor {
  std::string joint;
  MotorParams motor;
  double torque_limit = 0, speed_limit = 0;  // what it was sized from (N m, rad/s); 0 from a table
  std::string torque_source, speed_source;   // where those came from, for the table
};

struct ArmImportResult {
  std::string arm_file, scene_file;  // as written
  std::vector<ImportedMotor> motors;
  double bus_voltage = 0;
  std::vector<std::string> warnings;  // each change that drops something of the input
  Eigen::Vector3d hand_rest = Eigen::Vector3d::Zero();  // the ee site at the rest posture (m)
  Eigen::VectorXd rest_q, start_q;                      // the template's postures (rad)
};

// Converts and writes options.out and its scene template (both or neither). InputError naming
// the file and what is wrong (a missing or non-XML file, no hinge joint, an --ee that is not
// there, a motor table that does not fit); nothing is written then.
ArmImportResult import_arm(const ArmImportOptions& options);
// The motor table as printed by `armsim arm import` (per joint: gear, stall torque, no-load
// speed, back-EMF damping, Ra, KE = KT, armature).
std::string motor_table(const ArmImportResult& r);

// An arm file checked alone (`armsim check ARM.xml`).
struct ArmCheckReport {
  std::string file;
  std::vector<ArmViolation> violations;  // every one, each with its fix; empty: the contract holds
  std::vector<std::string> warnings;     // legal but unhelpful (no geom drawn, servo damping)
  // Only when the contract holds:
  Eigen::Vector3d hand_rest = Eigen::Vector3d::Zero();  // ee at qpos0 (m)
  double reach_min = 0, reach_max = 0;  // |ee - first joint's anchor| over random postures (m)
  int reach_samples = 0;
  // Per joint at qpos0 with kCheckPayloadKg at the hand: gravity torque (N m) and stall torque
  // at the motor's voltage limit (N m).
  std::vector<std::string> joints;
  Eigen::VectorXd gravity_torque, stall_torque;
};
constexpr double kCheckPayloadKg = 1.0;
// InputError only when the file cannot be read or compiled at all.
ArmCheckReport check_arm_file(const std::string& path);
std::string format_arm_check(const ArmCheckReport& r);
// Whether a file given to `armsim check` is an arm (MJCF or URDF) rather than a scene.
bool is_arm_file(const std::string& path);

}  // namespace armsim
