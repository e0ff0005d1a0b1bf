#include <armsim/controllers/computed_torque.h>

#include <algorithm>
#include <string>

namespace armsim {

ComputedTorqueController::ComputedTorqueController(const ControllerSetup& s)
    : model_(s.nominal_model),
      data_(make_data(s.nominal_model)),
      kp_(require_nonnegative(s.params, "kp", s.params.number("kp", 12.0), 1e6)),
      kv_(require_nonnegative(s.params, "kv", s.params.number("kv", 7.0), 1e4)),
      sample_time_(require_positive(s.params, "sample_time_s", s.params.number("sample_time_s", 0.001), 10.0)),
      task_(s) {
  s.params.reject_unknown_keys();
}

Eigen::VectorXd ComputedTorqueController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x.time);
  const Eigen::VectorXd qddot_cmd =
      reference.qddot + kv_ * (reference.qdot - x.qdot) + kp_ * (reference.q - x.q);
  // Dry friction is compensated along the motion the loop asks for (reference speed plus the
  // position correction), so a joint at rest with an error breaks away instead of sticking.
  const Eigen::VectorXd wanted_velocity = reference.qdot + kp_ / std::max(kv_, 1e-9) * (reference.q - x.q);
  const Eigen::VectorXd tau = nominal_joint_torques(model_, data_.get(), x.q, x.qdot, qddot_cmd, &wanted_velocity);
  return task_.clipped(voltages_for_joint_torques(task_.motors(), tau, x.qdot), saturated_);
}

std::vector<std::string> ComputedTorqueController::diagnostic_names() const {
  std::vector<std::string> names;
  for (int i = 1; i <= task_.joints(); ++i) names.push_back("q_ref" + std::to_string(i));
  names.push_back("saturated");
  return names;
}

std::vector<std::string> ComputedTorqueController::diagnostic_units() const {
  std::vector<std::string> units(task_.joints(), "rad");
  units.push_back("flag");
  return units;
}

void ComputedTorqueController::diagnostics(std::vector<double>& values) const {
  const Eigen::VectorXd& q = task_.reference().q;
  values.assign(q.data(), q.data() + q.size());
  values.push_back(saturated_ ? 1.0 : 0.0);
}

}  // namespace armsim
