#include <armsim/sim/measurement.h>

#include <cmath>
#include <cstdint>

#include <armsim/core/units.h>

namespace armsim {
namespace {

std::mt19937_64 noise_stream(std::uint64_t seed, std::uint32_t stream) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), stream};
  return std::mt19937_64(seq);
}

}  // namespace

SensorModel::SensorModel(const SensorSettings& settings, double dt, const Eigen::VectorXd& q0,
                         const Eigen::VectorXd& qdot0)
    : settings_(settings),
      dt_(dt),
      alpha_(dt / (dt + 1 / (2 * kPi * settings.velocity_cutoff_hz))),
      past_(settings.measurement_delay_steps + 1, {q0, qdot0}),
      q_rng_(noise_stream(settings.seed, 0)),
      qdot_rng_(noise_stream(settings.seed, 1)) {
  // Empty vectors (a default SensorSettings) mean zeros.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(q0.size());
  for (Eigen::VectorXd* v : {&settings_.q_noise_rad, &settings_.qdot_noise_rad_s, &settings_.encoder_step_rad})
    if (v->size() == 0) *v = zero;
  q_noisy_ = (settings_.q_noise_rad.array() != 0).any();
  qdot_noisy_ = (settings_.qdot_noise_rad_s.array() != 0).any();
  observe(q0, qdot0);
}

void SensorModel::observe(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
  const size_t ring = past_.size();
  auto& [newest_q, newest_qdot] = past_[step_ % ring];
  newest_q = q;  // into vectors of the right size: no allocation per step
  newest_qdot = qdot;
  const auto& [true_q, true_qdot] = past_[(step_ + 1) % ring];  // the oldest: `delay` steps ago
  q_ = true_q;
  for (Eigen::Index j = 0; j < q_.size(); ++j) {
    if (const double count = settings_.encoder_step_rad[j]; count > 0) q_[j] = std::round(q_[j] / count) * count;
    if (q_noisy_) q_[j] += settings_.q_noise_rad[j] * q_normal_(q_rng_);
  }
  if (settings_.velocity == VelocitySource::kMeasured) {
    qdot_ = true_qdot;
    if (qdot_noisy_)
      for (Eigen::Index j = 0; j < qdot_.size(); ++j) qdot_[j] += settings_.qdot_noise_rad_s[j] * qdot_normal_(qdot_rng_);
  } else if (step_ == 0) {
    qdot_ = Eigen::VectorXd::Zero(q_.size());
  } else {
    qdot_ += alpha_ * ((q_ - previous_q_) / dt_ - qdot_);
  }
  previous_q_ = q_;
  ++step_;
}

ActuatorModel::ActuatorModel(const SensorSettings& settings, double voltage_limit)
    : delay_(settings.actuation_delay_steps),
      limit_(voltage_limit),
      levels_(settings.pwm_bits > 0 ? std::ldexp(1.0, settings.pwm_bits) - 1 : 0) {}

Eigen::VectorXd ActuatorModel::quantise(const Eigen::VectorXd& volts) const {
  if (levels_ == 0) return volts;
  Eigen::VectorXd out(volts.size());
  // L (2i - M) / M for level i of M: exactly -L and L at the ends.
  for (Eigen::Index j = 0; j < volts.size(); ++j)
    out[j] = limit_ * (2 * std::round((volts[j] / limit_ + 1) * levels_ / 2) - levels_) / levels_;
  return out;
}

void ActuatorModel::command(long k, const Eigen::VectorXd& volts) { pending_.emplace_back(k + delay_, volts); }

void ActuatorModel::apply_due(long k, Plant& plant) {
  while (!pending_.empty() && pending_.front().first <= k) {
    plant.set_voltages(pending_.front().second);
    pending_.pop_front();
  }
}

}  // namespace armsim
