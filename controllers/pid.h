// Independent joint PID (the industry default, issue 11's first baseline): every joint on its own,
// on the joint reference from inverse kinematics of the Cartesian reference, straight to voltages
// without the rigid-body model:
//   v_i = v_ff,i + Kp e_i + Ki int(e_i) + Kd (qd_r,i - qd_i),  e_i = q_r,i - q_i,
//   v_ff,i = the motor's inverse model (src/arm/motor.h) for the viscous torque Fv_i qd_r,i at qd_r,i:
//            back-EMF n KE qd_r plus the motor's (Bm) and the joint's (Fv) viscous friction,
// clipped to the voltage limit. Gravity, inertia, dry friction and any payload are left to the
// feedback, the integral above all.
//
// Units are those of the voltage per joint angle, whatever the arm: kp in V/rad, ki in V/(rad s),
// kd in V s/rad, one value for every joint. Defaults (kp 2000, ki 4000, kd 20, 1 kHz), chosen once
// for every shipped scene: the paper's shoulder motor needs 35 V per rad/s of joint speed (its
// back-EMF and Bm through the 1:100 gear), so kp 2000 closes that position loop at about
// kp / (35 + kd) = 36 rad/s; the elbow's motor (1:10, 3.5 V per rad/s) is damped by kd; ki / kp =
// 2 rad/s puts the integral's zero well below the loop. 1 mrad of error is 2 V. kp 4000 still
// tracks; kp 8000 (kd 40) makes figure8's speed noise chatter at the voltage limit.
//
// Anti-windup: conditional integration (controllers/anti_windup_integral.h): a joint whose
// unclipped voltage is beyond the limit stops integrating an error that pushes it further.
#pragma once

#include <armsim/arm/dynamics.h>
#include <armsim/controllers/anti_windup_integral.h>
#include <armsim/controllers/controller.h>
#include <armsim/controllers/joint_space_task.h>

namespace armsim {

class JointPidController : public Controller {
 public:
  static constexpr NumberKey kKp{"kp", 2000.0, Range::nonnegative(1e6)};
  static constexpr NumberKey kKi{"ki", 4000.0, Range::nonnegative(1e7)};
  static constexpr NumberKey kKd{"kd", 20.0, Range::nonnegative(1e4)};
  static std::string summary();  // for `armsim list`, with the defaults above

  explicit JointPidController(const ControllerSetup& setup);
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  // approach_join_time_s when the reference began with the limited approach.
  void summarise(const std::vector<double>& /*sample_times*/, const std::vector<std::vector<double>>& /*diagnostics*/,
                 double /*reach_time*/, std::vector<std::pair<std::string, double>>& metrics) const override {
    task_.summarise(metrics);
  }
  Diagnostics diagnostics() const override;

 private:
  Eigen::VectorXd viscous_friction_;  // the nominal joints' Fv (N m s/rad)
  double kp_, ki_, kd_, sample_time_;
  JointSpaceTask task_;
  AntiWindupIntegral integral_;
  bool saturated_ = false;
};

}  // namespace armsim
