#include <armsim/controllers/anti_windup_integral.h>

#include <cmath>

namespace armsim {

AntiWindupIntegral::AntiWindupIntegral(int joints, bool anti_windup)
    : value_(Eigen::VectorXd::Zero(joints)), anti_windup_(anti_windup) {}

AntiWindupIntegral::AntiWindupIntegral(int joints, const TableReader& params)
    : AntiWindupIntegral(joints, params.boolean("anti_windup", true)) {}

void AntiWindupIntegral::accumulate(const Eigen::VectorXd& error, const Eigen::VectorXd& volts, double voltage_limit,
                                    double dt) {
  frozen_joints_ = 0;
  for (int i = 0; i < value_.size(); ++i) {
    const bool deepens_saturation = std::abs(volts[i]) > voltage_limit && error[i] * volts[i] > 0;
    if (anti_windup_ && deepens_saturation) {
      ++frozen_joints_;
      continue;
    }
    value_[i] += error[i] * dt;
  }
}

Diagnostics integral_diagnostics(const JointSpaceTask& task, const AntiWindupIntegral& integral, const bool& saturated) {
  Diagnostics list;
  add_per_joint(list, "q_ref", "rad", task.joints(), [&task](int i) { return task.reference().q[i]; });
  add_per_joint(list, "int_e", "rad s", task.joints(), [&integral](int i) { return integral.value()[i]; });
  list.push_back(flag_diagnostic("saturated", saturated));
  return list;
}

}  // namespace armsim
