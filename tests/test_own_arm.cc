// A user's own arm, as the README promises: a new MJCF arm of four joints and a scene for it,
// written in a temporary folder, run by every registered controller with no code change (the
// neural NMPC after `armsim train` makes its networks).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <armsim/controllers/controller.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

namespace fs = std::filesystem;

// Waist, shoulder, elbow and a wrist pitch, the motors of the paper's arm (gainprm = Ra KE KT Bm 1).
const std::string kFourJointArm = R"(<mujoco model="arm4">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler"><flag contact="disable"/></option>
  <size njmax="40" nconmax="10"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <camera name="front" pos="0.35 -1.05 0.55" xyaxes="1 0 0 0 0.42 0.91"/>
    <body name="base_link" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 0 1" range="-2.9 2.9" damping="1.0" frictionloss="0.3" armature="0.51"/>
      <inertial pos="0 0 0.05" mass="10" diaginertia="0.03 0.03 0.04"/>
      <geom type="cylinder" size="0.07 0.05" pos="0 0 0.05"/>
      <body name="link2" pos="0 0 0.1">
        <joint name="j2" type="hinge" axis="0 -1 0" range="-0.8 2.0" damping="1.0" frictionloss="0.3" armature="0.51"/>
        <inertial pos="0.2 0 0" mass="8" diaginertia="0.006 0.11 0.11"/>
        <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.035"/>
        <body name="link3" pos="0.4 0 0">
          <joint name="j3" type="hinge" axis="0 -1 0" range="-2.8 1.0" damping="0.05" frictionloss="0.03" armature="0.0051"/>
          <inertial pos="0.06 0 0" mass="2" diaginertia="0.0008 0.0025 0.0025"/>
          <geom type="capsule" fromto="0 0 0 0.12 0 0" size="0.03"/>
          <body name="hand" pos="0.12 0 0">
            <joint name="j4" type="hinge" axis="0 -1 0" range="-1.6 1.6" damping="0.05" frictionloss="0.03" armature="0.0051"/>
            <inertial pos="0.04 0 0" mass="0.6" diaginertia="0.0002 0.0004 0.0004"/>
            <geom type="capsule" fromto="0 0 0 0.08 0 0" size="0.025"/>
            <site name="ee" pos="0.08 0 0" size="0.01"/>
            <body name="payload" pos="0.08 0 0">
              <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
              <geom name="payload" type="sphere" size="0.04" rgba=".85 .2 .2 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
)" + test::paper_motors({{"j1", 100}, {"j2", 100}, {"j3", 10}, {"j4", 10}}) + "</mujoco>\n";

// A circle in front of it at 1 cm/s; a short training run (its networks need only run here).
constexpr const char* kArm4Scene = R"(name = "arm4_circle"
description = "a user's 4-joint arm on a 4 cm circle"
model = "arm4.xml"
duration_s = 3.0
initial_q_deg = [0.0, 20.0, -70.0, -20.0]
rest_q_deg = [0.0, 20.0, -70.0, -20.0]

[path]
kind = "circle"
center = [0.40, 0.0, 0.15]
normal = [0.0, 0.0, 1.0]
start_direction = [0.0, -1.0, 0.0]
radius_m = 0.04
speed_mps = 0.01

[[events]]
time_s = 1.5
payload_kg = 1.0

[controllers.ctc]
kp = 100.0
kv = 20.0

[training]
duration_s = 60.0
max_epochs = 20
)";

TEST(OwnArm, EveryControllerRunsAFourJointArmWrittenByTheUser) {
  const std::string dir = test::temp_dir("own_arm");
  std::ofstream(dir + "/arm4.xml") << kFourJointArm;
  std::ofstream(dir + "/arm4.toml") << kArm4Scene;
  const std::string scene = dir + "/arm4.toml";

  // The networks nmpc finds by default: beside the arm, arm4.neural.json.
  const test::CommandResult train = test::run_armsim("train " + scene + " --out " + dir + "/arm4.neural.json -q");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("qdot4"), std::string::npos) << "table 1 names all eight networks\n" << train.output;
  // nmpc-rti's, for its 20 ms samples: beside the arm too, arm4.20ms.neural.json.
  const test::CommandResult train20 = test::run_armsim("train " + scene + " --set training.sample_time_s=0.02 --out " +
                                                       dir + "/arm4.20ms.neural.json -q");
  ASSERT_EQ(train20.exit_code, 0) << train20.output;
  const test::CommandResult check = test::run_armsim("check " + scene);
  ASSERT_EQ(check.exit_code, 0) << check.output;

  std::string all;
  for (const ControllerEntry& e : controller_registry()) all += (all.empty() ? "" : ",") + e.name;
  const test::CommandResult compare =
      test::run_armsim("compare " + scene + " --controllers " + all + " --no-figures -q --out " + dir + "/runs");
  ASSERT_EQ(compare.exit_code, 0) << compare.output;

  const Scene s = load_validated_scene(scene);
  ASSERT_EQ(s.kinematics->joints(), 4);
  EXPECT_EQ(s.kinematics->kind().rfind("closed-form", 0), std::string::npos) << "another arm: the serial chain";
  for (const ControllerEntry& e : controller_registry()) {
    const std::string run = dir + "/runs/" + e.name;
    std::ifstream csv(run + "/timeseries.csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_EQ(header.rfind("t,q1,q2,q3,q4,qd1,qd2,qd3,qd4,v1,v2,v3,v4,", 0), 0u) << e.name << ": " << header;
    const nlohmann::json summary = nlohmann::json::parse(std::ifstream(run + "/summary.json"));
    EXPECT_TRUE(summary.at("complete").get<bool>()) << e.name;
    EXPECT_EQ(summary.at("max_joint_speed_deg_s").size(), 4u) << e.name;
  }
  // The end-effector the metrics measure is the model's own site (MuJoCo's, in the plant): at the
  // first row it is where the chain kinematics put the start posture.
  std::ifstream csv(dir + "/runs/ctc/timeseries.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  std::vector<std::string> names, cells;
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
    return out;
  };
  names = split(header);
  cells = split(row);
  const auto at = [&](const std::string& name) {
    return std::stod(cells.at(std::find(names.begin(), names.end(), name) - names.begin()));
  };
  const Eigen::Vector3d ee(at("ee_x"), at("ee_y"), at("ee_z"));
  EXPECT_LT((s.kinematics->position(s.q0) - ee).norm(), 1e-9);
}

}  // namespace
}  // namespace armsim
