#include <armsim/controllers/computed_torque_integral.h>

#include <algorithm>

namespace armsim {

ComputedTorqueIntegralController::ComputedTorqueIntegralController(const ControllerSetup& s)
    : model_(s.nominal_model),
      data_(make_data(s.nominal_model)),
      path_(s.path),
      kinematics_(s.kinematics),
      motors_(s.motors),
      voltage_limit_(s.voltage_limit),
      kp_(require_nonnegative(s.params, "kp", s.params.number("kp", 1600.0), 1e6)),
      kv_(require_nonnegative(s.params, "kv", s.params.number("kv", 80.0), 1e4)),
      ki_(require_nonnegative(s.params, "ki", s.params.number("ki", 8000.0), 1e8)),
      sample_time_(require_positive(s.params, "sample_time_s", s.params.number("sample_time_s", 0.001), 10.0)),
      integral_(kinematics_->joints(), s.params.boolean("anti_windup", true)) {
  s.params.reject_unknown_keys();
  reference_ = joint_reference(*kinematics_, path_->sample(0.0), JointReference{});
}

Eigen::VectorXd ComputedTorqueIntegralController::compute(const MeasuredState& x) {
  reference_ = joint_reference(*kinematics_, path_->sample(x.time), reference_);
  const Eigen::VectorXd error = reference_.q - x.q;
  const Eigen::VectorXd correction = kp_ * error + ki_ * integral_.value();
  const Eigen::VectorXd qddot_cmd = reference_.qddot + kv_ * (reference_.qdot - x.qdot) + correction;
  // As in ctc: dry friction along the motion the loop asks for, the integral's push included.
  const Eigen::VectorXd wanted_velocity = reference_.qdot + correction / std::max(kv_, 1e-9);
  const Eigen::VectorXd tau = nominal_joint_torques(model_, data_.get(), x.q, x.qdot, qddot_cmd, &wanted_velocity);
  const Eigen::VectorXd volts = voltages_for_joint_torques(motors_, tau, x.qdot);
  integral_.accumulate(error, volts, voltage_limit_, sample_time_);
  saturated_ = volts.cwiseAbs().maxCoeff() > voltage_limit_;
  return volts.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
}

std::vector<std::string> ComputedTorqueIntegralController::diagnostic_names() const {
  return integral_diagnostic_names(kinematics_->joints());
}

void ComputedTorqueIntegralController::diagnostics(std::vector<double>& values) const {
  integral_diagnostics(reference_.q, integral_, saturated_, values);
}

}  // namespace armsim
