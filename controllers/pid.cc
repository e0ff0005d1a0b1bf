#include <armsim/controllers/pid.h>

#include <mujoco/mujoco.h>

namespace armsim {

JointPidController::JointPidController(const ControllerSetup& s)
    : path_(s.path),
      kinematics_(s.kinematics),
      motors_(s.motors),
      viscous_friction_(Eigen::Map<const Eigen::VectorXd>(s.nominal_model->dof_damping, s.nominal_model->nv)),
      voltage_limit_(s.voltage_limit),
      kp_(require_nonnegative(s.params, "kp", s.params.number("kp", 2000.0), 1e6)),
      ki_(require_nonnegative(s.params, "ki", s.params.number("ki", 4000.0), 1e7)),
      kd_(require_nonnegative(s.params, "kd", s.params.number("kd", 20.0), 1e4)),
      sample_time_(require_positive(s.params, "sample_time_s", s.params.number("sample_time_s", 0.001), 10.0)),
      integral_(kinematics_->joints(), s.params.boolean("anti_windup", true)) {
  s.params.reject_unknown_keys();
  reference_ = joint_reference(*kinematics_, path_->sample(0.0), JointReference{});
}

Eigen::VectorXd JointPidController::compute(const MeasuredState& x) {
  reference_ = joint_reference(*kinematics_, path_->sample(x.time), reference_);
  const Eigen::VectorXd error = reference_.q - x.q;
  Eigen::VectorXd volts = kp_ * error + ki_ * integral_.value() + kd_ * (reference_.qdot - x.qdot);
  for (size_t i = 0; i < motors_.size(); ++i) {
    const double speed = reference_.qdot[i];
    volts[i] += motors_[i].voltage_for_joint_torque(viscous_friction_[i] * speed, speed);
  }
  integral_.accumulate(error, volts, voltage_limit_, sample_time_);
  saturated_ = volts.cwiseAbs().maxCoeff() > voltage_limit_;
  return volts.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
}

std::vector<std::string> JointPidController::diagnostic_names() const {
  return integral_diagnostic_names(kinematics_->joints());
}

void JointPidController::diagnostics(std::vector<double>& values) const {
  integral_diagnostics(reference_.q, integral_, saturated_, values);
}

}  // namespace armsim
