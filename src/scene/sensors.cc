#include <armsim/scene/sensors.h>

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include <armsim/arm/motor.h>
#include <armsim/core/units.h>

namespace armsim {
namespace {

// Physical ranges (models/scenes/README.md): noise far beyond any real encoder or tachometer is a
// typo, and a delay of a second would make every controller of the testbed unstable.
constexpr double kMaxAngleNoiseDeg = 10, kMaxSpeedNoiseDegS = 100, kMaxDelayS = 1, kMaxEncoderCounts = 1e9;
constexpr int kMaxPwmBits = 32;

// n numbers in [0, max], default 0.
Eigen::VectorXd per_joint(const TableReader& r, const std::string& key, int joints, double max) {
  const Eigen::VectorXd v = r.vector(key, Eigen::VectorXd::Zero(joints));
  for (int i = 0; i < joints; ++i) require_nonnegative(r, key, v[i], max);
  return v;
}

// A delay in seconds as a whole number (>= 0) of physics steps.
long delay_steps(const TableReader& r, const std::string& key, double dt) {
  const double s = require_nonnegative(r, key, r.number(key, 0), kMaxDelayS);
  const long steps = std::lround(s / dt);
  if (std::abs(s / dt - steps) > 1e-6) r.fail(key, fmt::format("must be a multiple of the model timestep {} s (got {} s)", dt, s));
  return steps;
}

bool all_zero(const Eigen::VectorXd& v) { return (v.array() == 0).all(); }  // isZero() would call 1e-13 zero

}  // namespace

bool SensorSettings::measurement_ideal() const {
  return all_zero(q_noise_rad) && all_zero(qdot_noise_rad_s) && all_zero(encoder_counts) &&
         velocity == VelocitySource::kMeasured && measurement_delay_steps == 0;
}

bool SensorSettings::actuation_ideal() const { return actuation_delay_steps == 0 && pwm_bits == 0; }

SensorSettings read_sensor_settings(const TableReader& r, const mjModel* model) {
  const int n = model->nu;  // one motor per joint (load_arm_model)
  const double dt = model->opt.timestep;
  SensorSettings s;
  s.q_noise_rad = per_joint(r, "q_noise_deg", n, kMaxAngleNoiseDeg) * kDegree;
  s.encoder_counts = per_joint(r, "encoder_counts_per_rev", n, kMaxEncoderCounts);
  s.encoder_step_rad = Eigen::VectorXd::Zero(n);
  const std::vector<MotorParams> motors = motor_params(model);
  for (int i = 0; i < n; ++i) {
    if (s.encoder_counts[i] != std::floor(s.encoder_counts[i]))
      r.fail("encoder_counts_per_rev", fmt::format("element {}: must be a whole number of counts (got {})", i, s.encoder_counts[i]));
    if (s.encoder_counts[i] > 0) s.encoder_step_rad[i] = 2 * kPi / (s.encoder_counts[i] * motors[i].gear);
  }
  const std::string velocity = r.string("velocity", "measured");
  if (velocity == "differentiated") {
    s.velocity = VelocitySource::kDifferentiated;
    const double nyquist = 0.5 / dt;
    s.velocity_cutoff_hz = r.number("velocity_cutoff_hz", s.velocity_cutoff_hz, Range::positive(nyquist));
    if (r.has("qdot_noise_deg_s"))
      r.fail("qdot_noise_deg_s", "a differentiated velocity has no noise of its own (it carries the angle's)");
  } else if (velocity == "measured") {
    if (r.has("velocity_cutoff_hz")) r.fail("velocity_cutoff_hz", "only a differentiated velocity (velocity = \"differentiated\") is filtered");
  } else {
    r.fail("velocity", "must be \"measured\" or \"differentiated\"");
  }
  s.qdot_noise_rad_s = per_joint(r, "qdot_noise_deg_s", n, kMaxSpeedNoiseDegS) * kDegree;
  s.measurement_delay_steps = delay_steps(r, "measurement_delay_s", dt);
  s.seed = static_cast<std::uint64_t>(r.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  s.actuation_delay_steps = delay_steps(r, "actuation_delay_s", dt);
  s.pwm_bits = static_cast<int>(r.integer("pwm_bits", 0, 0, kMaxPwmBits));
  r.reject_unknown_keys();
  return s;
}

}  // namespace armsim
