// What the joint-space laws (ctc, ctc-i, pid, adaptive) keep of their ControllerSetup: the task,
// followed through the arm's inverse kinematics (each joint reference seeded by the last), and the
// motors with their voltage limit.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <vector>

#include <armsim/arm/dynamics.h>
#include <armsim/controllers/controller.h>

namespace armsim {

class JointSpaceTask {
 public:
  explicit JointSpaceTask(const ControllerSetup& s)
      : path_(s.path),
        kinematics_(s.kinematics),
        motors_(s.motors),
        voltage_limit_(s.voltage_limit),
        reference_(joint_reference(*kinematics_, path_->sample(0.0), JointReference{})) {}

  // The joint reference at time t (inverse kinematics of the path's reference).
  const JointReference& reference_at(double t) {
    return reference_ = joint_reference(*kinematics_, path_->sample(t), reference_);
  }
  const JointReference& reference() const { return reference_; }
  // `volts` clipped to the limit; `saturated` says whether any was beyond it.
  Eigen::VectorXd clipped(const Eigen::VectorXd& volts, bool& saturated) const {
    saturated = volts.cwiseAbs().maxCoeff() > voltage_limit_;
    return volts.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
  }
  int joints() const { return kinematics_->joints(); }
  const std::vector<MotorParams>& motors() const { return motors_; }
  double voltage_limit() const { return voltage_limit_; }

 private:
  const Path* path_;
  std::shared_ptr<const ArmKinematics> kinematics_;
  std::vector<MotorParams> motors_;
  double voltage_limit_;
  JointReference reference_;
};

}  // namespace armsim
