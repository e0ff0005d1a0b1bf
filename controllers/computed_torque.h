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
  static constexpr NumberKey kKp{"kp", 12.0, Range::nonnegative(1e6)};
  static constexpr NumberKey kKv{"kv", 7.0, Range::nonnegative(1e4)};
  static std::string summary();  // for `armsim list`, with the defaults above

  explicit ComputedTorqueController(const ControllerSetup& setup);
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  // q_ref1..n (rad), saturated.
  // approach_join_time_s when the reference began with the limited approach.
  void summarise(const std::vector<double>& /*sample_times*/, const std::vector<std::vector<double>>& /*diagnostics*/,
                 double /*reach_time*/, std::vector<std::pair<std::string, double>>& metrics) const override {
    task_.summarise(metrics);
  }
  Diagnostics diagnostics() const override;

 private:
  const mjModel* model_;
  DataPtr data_;
  double kp_, kv_, sample_time_;
  JointSpaceTask task_;
  bool saturated_ = false;
};

}  // namespace armsim
