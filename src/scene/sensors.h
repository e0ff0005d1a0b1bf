// What the controllers measure and how their voltages reach the motors: the scene's optional
// [sensors] table (models/scenes/README.md). The default is ideal: every controller gets the true
// joint state at its sample instant and its voltages act at once, unquantised. Metrics always use
// the truth.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>

#include <armsim/config/config.h>

namespace armsim {

enum class VelocitySource {
  kMeasured,        // the true joint speed (a tachometer), plus its Gaussian noise
  kDifferentiated,  // backward difference of the measured angle over one physics step, low-passed
};

// Default-constructed: ideal (empty per-joint vectors count as zeros).
struct SensorSettings {
  // Measurement (per joint, sized from the model's joints).
  Eigen::VectorXd q_noise_rad;       // σ of the Gaussian noise on q (rad); 0: none
  Eigen::VectorXd qdot_noise_rad_s;  // σ on qdot (rad/s); only with VelocitySource::kMeasured
  // Encoder counts per motor revolution (0: no quantisation) and the joint angle one count is,
  // 2π / (counts · gear) (0 when not quantised).
  Eigen::VectorXd encoder_counts;
  Eigen::VectorXd encoder_step_rad;
  VelocitySource velocity = VelocitySource::kMeasured;
  double velocity_cutoff_hz = 50;  // first-order low-pass after the difference (kDifferentiated)
  long measurement_delay_steps = 0;
  std::uint64_t seed = 1;
  // Actuation.
  long actuation_delay_steps = 0;
  int pwm_bits = 0;  // 0: ideal; else 2^bits levels -L + i · 2L/(2^bits - 1)

  bool measurement_ideal() const;
  bool actuation_ideal() const;
  bool ideal() const { return measurement_ideal() && actuation_ideal(); }
};

// Reads a [sensors] table strictly (every key typed and range-checked, delays whole numbers of the
// model's timestep, unknown keys refused): InputError naming the file and field.
SensorSettings read_sensor_settings(const TableReader& r, const mjModel* model);

}  // namespace armsim
