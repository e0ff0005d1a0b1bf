#include <armsim/controllers/pid.h>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

namespace armsim {

JointPidController::JointPidController(const ControllerSetup& s)
    : viscous_friction_(Eigen::Map<const Eigen::VectorXd>(s.nominal_model->dof_damping, s.nominal_model->nv)),
      kp_(s.params.number(kKp)),
      ki_(s.params.number(kKi)),
      kd_(s.params.number(kKd)),
      sample_time_(s.params.number(kMillisecondSampleTime)),
      task_(s),
      integral_(task_.joints(), s.params) {}

std::string JointPidController::summary() {
  return fmt::format("independent joint PID, no dynamic model: back-EMF + viscous feed-forward, Kp {} V/rad, Ki {} "
                     "V/(rad s), Kd {} V s/rad, conditional-integration anti-windup, {}",
                     kKp.fallback, kKi.fallback, kKd.fallback, sample_rate_text(kMillisecondSampleTime.fallback));
}

Eigen::VectorXd JointPidController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x);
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

Diagnostics JointPidController::diagnostics() const { return integral_diagnostics(task_, integral_, saturated_); }

}  // namespace armsim
