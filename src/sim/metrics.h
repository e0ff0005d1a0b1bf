// Tracking metrics of one run, computed from its samples at the log rate.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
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
  // Compliance with the speed limit (speed_compliance(): the rule). Over the logged instants:
  // the fastest joint over the whole run (rad/s); from the transition time on (NaN if the path is
  // never reached); the integral over time of max(0, fastest joint - limit) (rad, trapezoid rule
  // between logged instants); the fastest joint over the limit. Those two NaN without a limit.
  double joint_speed_limit = NAN;  // rad/s, the scene's; NaN when it states none
  double max_any_joint_speed = NAN;
  double max_any_joint_speed_after_reach = NAN;
  double speed_excess_integral = NAN;
  double max_speed_ratio = NAN;
};

// The rule a run's speed is judged by: compliant when the fastest joint over the whole run never
// exceeds kComplianceSpeedFactor times the scene's joint_speed_limit. The voltages need no rule:
// the stepper clips every controller's voltages to the scene's voltage_limit before the plant
// sees them (SceneStepper::control), so no run can exceed it.
constexpr double kComplianceSpeedFactor = 1.05;
enum class Compliance { kNoLimit, kCompliant, kExceeded };
Compliance speed_compliance(const Metrics& m);
// "compliant", "non-compliant", "no limit".
const char* compliance_name(Compliance c);
// The rule in one sentence, for reports.
std::string compliance_rule();

// The start-up excluded from max_any_joint_speed_after_settle (s): the transient from a start off
// the path, which no controller can shorten much.
constexpr double kSpeedSettleTime = 1.0;

// What a run's metrics depend on besides its data: the controller's sample time and the scene's
// limits and tolerances.
struct MetricSettings {
  double sample_time = 0;        // s: each sample's voltages are held this long (the effort)
  double voltage_limit = 0;      // V: a sample with any |v_i| at it counts as saturated
  double reach_tolerance = 0.002, reach_hold = 1.0;  // m, s: when the path counts as reached
  double settle_time = 5.0;      // s: starts the after-settling figures
  double joint_speed_limit = 0;  // rad/s; 0 when the scene states none
};

// A run's data as it happens, and every metric computed from it, once, at the end.
class MetricsAccumulator {
 public:
  MetricsAccumulator(const MetricSettings& settings, int joints);
  void reserve(size_t logged_instants, size_t controller_samples);
  // A logged instant: the tracking state and the joint speeds (rad/s, one per joint).
  void log(const TrackingSample& sample, const Eigen::VectorXd& qdot);
  // A controller sample: the voltages it applied and the compute time it took (us).
  void control(const Eigen::VectorXd& volts, double compute_us);
  // The metrics of the run so far, `sim_time` seconds of it.
  Metrics metrics(double sim_time) const;
  const std::vector<double>& compute_us() const { return compute_us_; }
  size_t controller_samples() const { return voltages_.size(); }

 private:
  MetricSettings settings_;
  std::vector<TrackingSample> tracking_;
  std::vector<Eigen::VectorXd> voltages_;
  std::vector<double> compute_us_;
  Eigen::VectorXd max_joint_speed_;  // per joint, over the logged instants
  std::vector<double> fastest_joint_;  // rad/s, the fastest joint at each logged instant
  double max_speed_after_settle_ = 0;
  long above_speed_limit_ = 0;  // logged instants with any joint above the limit
};

}  // namespace armsim
