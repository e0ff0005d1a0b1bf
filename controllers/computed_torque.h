// Computed-torque control (paper sec. 6): joint-space PD with exact nominal dynamics,
//   tau = M(q) (qdd_r + Kv (qd_r - qd) + Kp (q_r - q)) + c(q, qd) + g(q) + f(qd),
// the joint reference from inverse kinematics of the Cartesian reference, and the motor's
// inverse model to turn tau into armature voltages, saturated at the motor limit.
#pragma once

#include <mujoco/mujoco.h>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/joint_space_task.h>
#include <armsim/arm/dynamics.h>
#include <armsim/arm/model.h>

namespace armsim {

class ComputedTorqueController : public Controller {
 public:
  explicit ComputedTorqueController(const ControllerSetup& setup);
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  std::vector<std::string> diagnostic_names() const override;
  std::vector<std::string> diagnostic_units() const override;
  void diagnostics(std::vector<double>& values) const override;

 private:
  const mjModel* model_;
  DataPtr data_;
  double kp_, kv_, sample_time_;
  JointSpaceTask task_;
  bool saturated_ = false;
};

}  // namespace armsim
