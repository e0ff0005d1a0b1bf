// The [sensors] settings at work (src/scene/sensors.h): SensorModel turns the true joint state at
// each physics step into what the controllers measure; ActuatorModel turns their voltages into
// what reaches the motors. The run loop builds them only when the settings are not ideal, so an
// ideal scene runs exactly the code it ran before they existed.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <random>
#include <utility>
#include <vector>

#include <armsim/arm/plant.h>
#include <armsim/scene/sensors.h>

namespace armsim {

// Per physics step: the truth `measurement_delay_steps` steps ago (the start state before
// then), its angle rounded to the nearest encoder count (counted from q = 0), plus Gaussian noise;
// the speed either measured (truth plus noise) or the backward difference of the measured angle
// over one step through a first-order low-pass, y += α (Δq/dt - y) with α = dt / (dt + 1/(2π fc)),
// starting at rest. The noise of q and of qdot come from two mt19937_64 streams seeded from
// `seed` (std::normal_distribution: libstdc++'s numbers are reproducible, another standard
// library's may differ), so one never shifts the other.
class SensorModel {
 public:
  // Observes the start state as step 0.
  SensorModel(const SensorSettings& settings, double dt, const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0);
  // The truth at the next physics step.
  void observe(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot);
  // The measurement at the last observed step.
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qdot() const { return qdot_; }

 private:
  SensorSettings settings_;
  double dt_, alpha_;
  bool q_noisy_, qdot_noisy_;
  long step_ = 0;
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> past_;  // ring of the last delay + 1 true states
  std::mt19937_64 q_rng_, qdot_rng_;
  std::normal_distribution<double> q_normal_, qdot_normal_;
  Eigen::VectorXd q_, qdot_, previous_q_;
};

// The controller's voltages (already clipped to ±limit) on the drive's grid of 2^bits levels
// -L + i · 2L/(2^bits - 1), both limits included (none with pwm_bits = 0), reaching the motors
// `actuation_delay_steps` physics steps after the sample (the plant holds the last voltage, 0 V at
// the start, until then).
class ActuatorModel {
 public:
  ActuatorModel(const SensorSettings& settings, double voltage_limit);
  Eigen::VectorXd quantise(const Eigen::VectorXd& volts) const;
  // Voltages sent at physics step k, for step k + delay.
  void command(long k, const Eigen::VectorXd& volts);
  // Sets on the plant what is due at step k.
  void apply_due(long k, Plant& plant);

 private:
  long delay_;
  double limit_, levels_;  // levels_ = 2^bits - 1 steps between -L and L; 0: not quantised
  std::deque<std::pair<long, Eigen::VectorXd>> pending_;
};

}  // namespace armsim
