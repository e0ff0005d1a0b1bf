// Can the motors follow this scene's path at all? The voltages that computed torque's exact
// inverse model needs to move along the reference (no tracking error), on the true plant of each
// stretch of the run: its parameter errors, payload and disturbance torque, event by event.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include <armsim/scene/scene.h>

namespace armsim {

// A stretch of the run in which the plant does not change: from the start or an event (or the
// end of a disturbance) to the next.
struct PlantPhase {
  double start = 0, end = 0;  // s of the run
  std::string cause;          // "start", "event at 25 s: payload 8 kg", ...
  double payload_kg = 0;
  Eigen::VectorXd disturbance_nm;         // joint torques in force (zeros: none)
  std::shared_ptr<const mjModel> model;   // the plant's parameters in force (payload aside)
};
// In time order, covering [0, scene.duration].
std::vector<PlantPhase> plant_phases(const Scene& scene);

struct FeasibilityReport {
  PlantPhase phase;
  Eigen::VectorXd max_abs_voltage;      // per motor (V)
  Eigen::VectorXd max_abs_joint_speed;  // per joint (rad/s)
  double worst_time = 0;  // s of the run where the largest voltage is needed
  bool within_voltage(double limit) const { return max_abs_voltage.maxCoeff() <= limit; }
  // Always true when no limit is stated (0).
  bool within_speed(double limit) const { return limit <= 0 || max_abs_joint_speed.maxCoeff() <= limit; }
  bool feasible(double voltage_limit) const { return within_voltage(voltage_limit); }
};

// Evaluates `samples` instants of the phase (of one lap at most, on a periodic path).
FeasibilityReport path_feasibility(const Scene& scene, const PlantPhase& phase, int samples = 2000);
// The same for the whole run on the scene's [plant] carrying `payload_kg`, with no disturbance.
FeasibilityReport path_feasibility(const Scene& scene, double payload_kg, int samples = 2000);

}  // namespace armsim
