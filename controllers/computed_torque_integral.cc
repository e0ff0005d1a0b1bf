#include <armsim/controllers/computed_torque_integral.h>

#include <fmt/format.h>

#include <algorithm>

namespace armsim {

ComputedTorqueIntegralController::ComputedTorqueIntegralController(const ControllerSetup& s)
    : model_(s.nominal_model),
      data_(make_data(s.nominal_model)),
      kp_(s.params.number(kKp)),
      kv_(s.params.number(kKv)),
      ki_(s.params.number(kKi)),
      sample_time_(s.params.number(kMillisecondSampleTime)),
      task_(s),
      integral_(task_.joints(), s.params) {}

std::string ComputedTorqueIntegralController::summary() {
  return fmt::format("computed torque with integral action: joint PID (Kp {}, Kv {}, Ki {}) on exact nominal "
                     "dynamics, conditional-integration anti-windup, {}",
                     kKp.fallback, kKv.fallback, kKi.fallback, sample_rate_text(kMillisecondSampleTime.fallback));
}

Eigen::VectorXd ComputedTorqueIntegralController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x);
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

Diagnostics ComputedTorqueIntegralController::diagnostics() const {
  return integral_diagnostics(task_, integral_, saturated_);
}

}  // namespace armsim
