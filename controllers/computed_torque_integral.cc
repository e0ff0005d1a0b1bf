#include <armsim/controllers/computed_torque_integral.h>

#include <algorithm>

namespace armsim {

ComputedTorqueIntegralController::ComputedTorqueIntegralController(const ControllerSetup& s)
    : model_(s.nominal_model),
      data_(make_data(s.nominal_model)),
      kp_(require_nonnegative(s.params, "kp", s.params.number("kp", 1600.0), 1e6)),
      kv_(require_nonnegative(s.params, "kv", s.params.number("kv", 80.0), 1e4)),
      ki_(require_nonnegative(s.params, "ki", s.params.number("ki", 8000.0), 1e8)),
      sample_time_(require_positive(s.params, "sample_time_s", s.params.number("sample_time_s", 0.001), 10.0)),
      task_(s),
      integral_(task_.joints(), s.params.boolean("anti_windup", true)) {
  s.params.reject_unknown_keys();
}

Eigen::VectorXd ComputedTorqueIntegralController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x.time);
  const Eigen::VectorXd error = reference.q - x.q;
  const Eigen::VectorXd correction = kp_ * error + ki_ * integral_.value();
  const Eigen::VectorXd qddot_cmd = reference.qddot + kv_ * (reference.qdot - x.qdot) + correction;
  // As in ctc: dry friction along the motion the loop asks for, the integral's push included.
  const Eigen::VectorXd wanted_velocity = reference.qdot + correction / std::max(kv_, 1e-9);
  const Eigen::VectorXd tau = nominal_joint_torques(model_, data_.get(), x.q, x.qdot, qddot_cmd, &wanted_velocity);
  const Eigen::VectorXd volts = voltages_for_joint_torques(task_.motors(), tau, x.qdot);
  integral_.accumulate(error, volts, task_.voltage_limit(), sample_time_);
  return task_.clipped(volts, saturated_);
}

std::vector<std::string> ComputedTorqueIntegralController::diagnostic_names() const {
  return integral_diagnostic_names(task_.joints());
}

std::vector<std::string> ComputedTorqueIntegralController::diagnostic_units() const {
  return integral_diagnostic_units(task_.joints());
}

void ComputedTorqueIntegralController::diagnostics(std::vector<double>& values) const {
  integral_diagnostics(task_.reference().q, integral_, saturated_, values);
}

}  // namespace armsim
