#include <armsim/controllers/anti_windup_integral.h>

#include <cmath>

namespace armsim {

AntiWindupIntegral::AntiWindupIntegral(int joints, bool anti_windup)
    : value_(Eigen::VectorXd::Zero(joints)), anti_windup_(anti_windup) {}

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

std::vector<std::string> integral_diagnostic_names(int joints) {
  std::vector<std::string> names;
  for (const char* prefix : {"q_ref", "int_e"})
    for (int i = 1; i <= joints; ++i) names.push_back(prefix + std::to_string(i));
  names.push_back("saturated");
  return names;
}

std::vector<std::string> integral_diagnostic_units(int joints) {
  std::vector<std::string> units(joints, "rad");
  units.insert(units.end(), joints, "rad s");
  units.push_back("flag");
  return units;
}

void integral_diagnostics(const Eigen::VectorXd& q_ref, const AntiWindupIntegral& integral, bool saturated,
                          std::vector<double>& values) {
  values.assign(q_ref.data(), q_ref.data() + q_ref.size());
  values.insert(values.end(), integral.value().data(), integral.value().data() + integral.value().size());
  values.push_back(saturated ? 1.0 : 0.0);
}

}  // namespace armsim
