#include <armsim/controllers/computed_torque.h>

#include <fmt/format.h>

#include <algorithm>
#include <string>

namespace armsim {

ComputedTorqueController::ComputedTorqueController(const ControllerSetup& s)
    : model_(s.nominal_model),
      data_(make_data(s.nominal_model)),
      kp_(s.params.number(kKp)),
      kv_(s.params.number(kKv)),
      sample_time_(s.params.number(kMillisecondSampleTime)),
      task_(s) {}

std::string ComputedTorqueController::summary() {
  return fmt::format("computed torque: joint PD (Kp {}, Kv {}) on exact nominal dynamics, {}", kKp.fallback,
                     kKv.fallback, sample_rate_text(kMillisecondSampleTime.fallback));
}

Eigen::VectorXd ComputedTorqueController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x);
  const Eigen::VectorXd qddot_cmd =
      reference.qddot + kv_ * (reference.qdot - x.qdot) + kp_ * (reference.q - x.q);
  // Dry friction is compensated along the motion the loop asks for (reference speed plus the
  // position correction), so a joint at rest with an error breaks away instead of sticking.
  const Eigen::VectorXd wanted_velocity = reference.qdot + kp_ / std::max(kv_, 1e-9) * (reference.q - x.q);
  const Eigen::VectorXd tau = nominal_joint_torques(model_, data_.get(), x.q, x.qdot, qddot_cmd, &wanted_velocity);
  return task_.clipped(voltages_for_joint_torques(task_.motors(), tau, x.qdot), saturated_);
}

Diagnostics ComputedTorqueController::diagnostics() const {
  Diagnostics list;
  add_per_joint(list, "q_ref", "rad", task_.joints(), [this](int i) { return task_.reference().q[i]; });
  list.push_back(flag_diagnostic("saturated", saturated_));
  return list;
}

}  // namespace armsim
