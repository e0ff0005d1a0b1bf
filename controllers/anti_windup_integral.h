// The integral of the joint position errors that the baselines with integral action share (pid,
// ctc-i), with anti-windup by conditional integration (clamping): after each sample, joint i's
// integral takes e_i dt unless that sample's voltage v_i was beyond the limit on the side e_i
// pushes it to (e_i v_i > 0), where integrating would only deepen the saturation and later cost
// an overshoot to unwind. An error that pulls a saturated joint back in is still integrated, so
// the integral leaves saturation as soon as the error changes sign.
//
// On ctc-i the integral acts through M(q), so e_i and v_i are tied only through the (diagonally
// dominant: the gearboxes' armature) inertia; the sign test is then a close, not exact, reading.
#pragma once

#include <Eigen/Core>

#include <armsim/config/config.h>
#include <armsim/controllers/controller.h>
#include <armsim/controllers/joint_space_task.h>

namespace armsim {

class AntiWindupIntegral {
 public:
  // `anti_windup` false: a plain integral (for comparisons; no controller defaults to it).
  AntiWindupIntegral(int joints, bool anti_windup);
  // With `anti_windup` read from the law's table (default true).
  AntiWindupIntegral(int joints, const TableReader& params);

  const Eigen::VectorXd& value() const { return value_; }  // rad s
  int frozen_joints() const { return frozen_joints_; }      // at the last accumulate()

  // `volts` is the sample's command before clipping to +-`voltage_limit`; `dt` the sample time (s).
  void accumulate(const Eigen::VectorXd& error, const Eigen::VectorXd& volts, double voltage_limit, double dt);

 private:
  Eigen::VectorXd value_;
  bool anti_windup_;
  int frozen_joints_ = 0;
};

// The per-sample diagnostics both baselines log: q_ref1..n (rad), int_e1..n (rad s), saturated
// (1 when any voltage was clipped), read from the controller's members.
Diagnostics integral_diagnostics(const JointSpaceTask& task, const AntiWindupIntegral& integral, const bool& saturated);

}  // namespace armsim
