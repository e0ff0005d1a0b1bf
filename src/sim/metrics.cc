#include <armsim/sim/metrics.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace armsim {

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double f) { return v[static_cast<size_t>(std::lround(f * (v.size() - 1)))]; };
  p.median = at(0.5);
  p.p99 = at(0.99);
  p.max = v.back();
  return p;
}

MetricsAccumulator::MetricsAccumulator(const MetricSettings& settings, int joints)
    : settings_(settings), max_joint_speed_(Eigen::VectorXd::Zero(joints)) {}

void MetricsAccumulator::reserve(size_t logged_instants, size_t controller_samples) {
  tracking_.reserve(logged_instants);
  fastest_joint_.reserve(logged_instants);
  voltages_.reserve(controller_samples);
  compute_us_.reserve(controller_samples);
}

void MetricsAccumulator::log(const TrackingSample& sample, const Eigen::VectorXd& qdot) {
  tracking_.push_back(sample);
  max_joint_speed_ = max_joint_speed_.cwiseMax(qdot.cwiseAbs());
  const double fastest = qdot.cwiseAbs().maxCoeff();
  fastest_joint_.push_back(fastest);
  if (sample.time >= kSpeedSettleTime) max_speed_after_settle_ = std::max(max_speed_after_settle_, fastest);
  if (settings_.joint_speed_limit > 0 && fastest > settings_.joint_speed_limit) ++above_speed_limit_;
}

void MetricsAccumulator::control(const Eigen::VectorXd& volts, double compute_us) {
  voltages_.push_back(volts);
  compute_us_.push_back(compute_us);
}

Metrics MetricsAccumulator::metrics(double sim_time) const {
  const std::vector<TrackingSample>& s = tracking_;
  const double tol = settings_.reach_tolerance, hold = settings_.reach_hold, settle = settings_.settle_time;
  Metrics m;
  // RMS and maximum of D_p over the samples from `from` on (m -> mm); NaN when there are none.
  const auto rms_and_max = [&s](size_t from, double& rms, double& max) {
    if (from >= s.size()) return;
    double sum_sq = 0, max_e = 0;
    for (size_t i = from; i < s.size(); ++i) {
      sum_sq += s[i].position_error * s[i].position_error;
      max_e = std::max(max_e, s[i].position_error);
    }
    rms = std::sqrt(sum_sq / static_cast<double>(s.size() - from)) * 1e3;
    max = max_e * 1e3;
  };
  rms_and_max(0, m.rmse_whole_run_mm, m.max_error_whole_run_mm);
  size_t settled = 0;
  while (settled < s.size() && s[settled].time < settle - 1e-9) ++settled;
  rms_and_max(settled, m.rmse_after_settle_mm, m.max_error_after_settle_mm);
  // Scan backwards: `inside_since` is the start of the current run of in-tolerance samples.
  // The transition is the earliest start of a run lasting `hold` (or reaching the end).
  const size_t n = s.size();
  size_t reach = n;
  size_t run_end = n;  // one past the last sample of the run containing i, when inside
  for (size_t i = n; i-- > 0;) {
    if (s[i].path_distance > tol) {
      run_end = i;  // the next run (earlier in time) ends here
      continue;
    }
    const bool lasts = run_end == n || s[run_end - 1].time - s[i].time >= hold;
    if (lasts) reach = i;
  }
  if (reach < n) {
    m.transition_time = s[reach].time;
    double sum_sq = 0, sum_dist_sq = 0, sum_v_sq = 0, max_e = 0;
    for (size_t i = reach; i < n; ++i) {
      sum_sq += s[i].position_error * s[i].position_error;
      sum_dist_sq += s[i].path_distance * s[i].path_distance;
      sum_v_sq += s[i].velocity_error * s[i].velocity_error;
      max_e = std::max(max_e, s[i].position_error);
    }
    const double count = static_cast<double>(n - reach);
    m.mse_after_reach_mm2 = sum_sq / count * 1e6;
    m.rmse_after_reach_mm = std::sqrt(sum_sq / count) * 1e3;
    m.max_error_after_reach_mm = max_e * 1e3;
    m.mse_path_distance_after_reach_mm2 = sum_dist_sq / count * 1e6;
    m.rms_velocity_error_after_reach_mm_s = std::sqrt(sum_v_sq / count) * 1e3;
  }
  size_t at_limit = 0;
  for (const Eigen::VectorXd& v : voltages_) {
    double squares = 0;  // summed in joint order, whatever the vector's size type
    for (Eigen::Index i = 0; i < v.size(); ++i) squares += v[i] * v[i];
    m.control_effort_v2s += squares * settings_.sample_time;
    if (v.cwiseAbs().maxCoeff() >= settings_.voltage_limit * (1 - 1e-9)) ++at_limit;
  }
  if (!voltages_.empty()) m.fraction_at_voltage_limit = static_cast<double>(at_limit) / voltages_.size();
  m.step_time_us = percentiles(compute_us_);
  m.max_joint_speed = max_joint_speed_;
  if (sim_time >= kSpeedSettleTime) m.max_any_joint_speed_after_settle = max_speed_after_settle_;
  if (settings_.joint_speed_limit > 0 && !s.empty())
    m.fraction_above_speed_limit = static_cast<double>(above_speed_limit_) / static_cast<double>(s.size());
  if (!s.empty()) m.max_any_joint_speed = *std::max_element(fastest_joint_.begin(), fastest_joint_.end());
  if (reach < n) m.max_any_joint_speed_after_reach = *std::max_element(fastest_joint_.begin() + static_cast<long>(reach), fastest_joint_.end());
  const double limit = settings_.joint_speed_limit;
  if (limit > 0) m.joint_speed_limit = limit;
  if (limit > 0 && !s.empty()) {
    m.max_speed_ratio = m.max_any_joint_speed / limit;
    m.speed_excess_integral = 0;
    for (size_t i = 1; i < n; ++i)
      m.speed_excess_integral += 0.5 * (std::max(0.0, fastest_joint_[i - 1] - limit) + std::max(0.0, fastest_joint_[i] - limit)) *
                                 (s[i].time - s[i - 1].time);
  }
  return m;
}

Compliance speed_compliance(const Metrics& m) {
  if (!std::isfinite(m.max_speed_ratio)) return Compliance::kNoLimit;
  return m.max_speed_ratio <= kComplianceSpeedFactor ? Compliance::kCompliant : Compliance::kExceeded;
}

const char* compliance_name(Compliance c) {
  switch (c) {
    case Compliance::kCompliant: return "compliant";
    case Compliance::kExceeded: return "non-compliant";
    case Compliance::kNoLimit: break;
  }
  return "no limit";
}

std::string compliance_rule() {
  return fmt::format("a run is compliant when its fastest joint, over the whole run at every logged instant, never "
                     "exceeds {} times the scene's joint_speed_limit; a scene without a limit gives no verdict (\"no "
                     "limit\"); voltages cannot exceed the scene's voltage_limit: the stepper clips every "
                     "controller's voltages to it",
                     kComplianceSpeedFactor);
}

}  // namespace armsim
