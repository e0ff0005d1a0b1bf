#include <armsim/controllers/pid.h>

#include <mujoco/mujoco.h>

namespace armsim {

JointPidController::JointPidController(const ControllerSetup& s)
    : viscous_friction_(Eigen::Map<const Eigen::VectorXd>(s.nominal_model->dof_damping, s.nominal_model->nv)),
      kp_(require_nonnegative(s.params, "kp", s.params.number("kp", 2000.0), 1e6)),
      ki_(require_nonnegative(s.params, "ki", s.params.number("ki", 4000.0), 1e7)),
      kd_(require_nonnegative(s.params, "kd", s.params.number("kd", 20.0), 1e4)),
      sample_time_(require_positive(s.params, "sample_time_s", s.params.number("sample_time_s", 0.001), 10.0)),
      task_(s),
      integral_(task_.joints(), s.params.boolean("anti_windup", true)) {
  s.params.reject_unknown_keys();
}

Eigen::VectorXd JointPidController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x.time);
  const Eigen::VectorXd error = reference.q - x.q;
  Eigen::VectorXd volts = kp_ * error + ki_ * integral_.value() + kd_ * (reference.qdot - x.qdot);
  const std::vector<MotorParams>& motors = task_.motors();
  for (size_t i = 0; i < motors.size(); ++i) {
    const double speed = reference.qdot[i];
    volts[i] += motors[i].voltage_for_joint_torque(viscous_friction_[i] * speed, speed);
  }
  integral_.accumulate(error, volts, task_.voltage_limit(), sample_time_);
  return task_.clipped(volts, saturated_);
}

std::vector<std::string> JointPidController::diagnostic_names() const {
  return integral_diagnostic_names(task_.joints());
}

std::vector<std::string> JointPidController::diagnostic_units() const { return integral_diagnostic_units(task_.joints()); }

void JointPidController::diagnostics(std::vector<double>& values) const {
  integral_diagnostics(task_.reference().q, integral_, saturated_, values);
}

}  // namespace armsim
