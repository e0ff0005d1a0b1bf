// Tracking metrics of one run, computed from its samples at the log rate.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace armsim {

// The tracking state at one logged instant.
struct TrackingSample {
  double time;
  double position_error;  // D_p, eq. (9): distance to the moving reference (m)
  double velocity_error;  // D_v, eq. (10) (m/s)
  double path_distance;   // distance to the path's geometry (m)
};

struct Percentiles {
  double median = 0, p99 = 0, max = 0;
};
Percentiles percentiles(std::vector<double> values);

struct Metrics {
  // First time after which the end-effector stays within the reach tolerance of the path's
  // geometry for the hold time (or to the end of the run). Empty if it never does.
  std::optional<double> transition_time;
  // After the transition, on D_p (the moving reference, eq. 9), in mm^2 / mm.
  double mse_after_reach_mm2 = NAN, rmse_after_reach_mm = NAN, max_error_after_reach_mm = NAN;
  // The same on the distance to the geometry, which ignores lag along the path.
  double mse_path_distance_after_reach_mm2 = NAN;
  double rms_velocity_error_after_reach_mm_s = NAN;
  // On D_p over the whole run and from the settling time on, whether or not the path is ever
  // reached: a controller that never reaches it still gets figures (mm).
  double rmse_whole_run_mm = NAN, max_error_whole_run_mm = NAN;
  double rmse_after_settle_mm = NAN, max_error_after_settle_mm = NAN;
  double control_effort_v2s = 0;     // integral of sum v_i^2 over the run (V^2 s)
  double fraction_at_voltage_limit = 0;  // controller samples with any |v_i| at the limit
  Percentiles step_time_us;          // controller compute time per sample
  Eigen::VectorXd max_joint_speed;  // per joint, over the logged instants (rad/s)
  // The plant's speed constraint as it held, at the logged instants: the fastest joint after the
  // start-up (kSpeedSettleTime), and the share of instants with any joint above the scene's
  // joint_speed_limit (NaN when the scene states none).
  double max_any_joint_speed_after_settle = NAN;  // rad/s
  double fraction_above_speed_limit = NAN;
};

// The start-up excluded from max_any_joint_speed_after_settle (s): the transient from a start off
// the path, which no controller can shorten much.
constexpr double kSpeedSettleTime = 1.0;

// `voltages` holds one row per controller sample (held for `sample_time`); `settle_time` (s)
// starts the after-settling figures (NaN when the run ends first).
Metrics compute_metrics(const std::vector<TrackingSample>& samples,
                        const std::vector<Eigen::VectorXd>& voltages, double sample_time,
                        double voltage_limit, const std::vector<double>& compute_us,
                        double reach_tolerance, double reach_hold, double settle_time = 5.0);

}  // namespace armsim
