// What the joint-space laws (ctc, ctc-i, pid, adaptive, and any plug-in that wants it) keep of their
// ControllerSetup: the task, followed through the arm's inverse kinematics (each joint reference
// seeded by the last), the approach onto it, and the motors with their voltage limit.
//
// The approach (key `approach`, read from the controller's table; its default is the scene's
// top-level `approach`): "direct" tracks the path's joint reference from t = 0, however far the
// start is from it; "limited" begins with the time-optimal synchronised approach of
// src/task/approach.h, planned at the first sample from the measured state at kApproachMargin times
// the scene's limits (and within what the motors can do, below), and joins the path's reference without a jump in position or speed.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <armsim/arm/dynamics.h>
#include <armsim/controllers/controller.h>
#include <armsim/task/approach.h>

namespace armsim {

// The approach is planned at this fraction of the scene's speed and acceleration limits, so that
// a tracking controller's overshoot stays under the limits themselves.
constexpr double kApproachMargin = 0.9;
// No joint is planned faster than this share of its motor's no-load speed at the voltage limit
// (the paper arm's waist: 19.6 deg/s at 12 V, under the scene's 35), so that torque is left to
// accelerate it and to hold it on the reference: at the planned speed the back-EMF takes this share
// of the stall torque.
constexpr double kNoLoadSpeedShare = 0.75;
// When the scene states no acceleration limit, each joint's is derived from the arm at the start
// pose: this fraction of what its motor's torque at the voltage limit and the planned speed (less
// the back-EMF's and the viscous torque), less gravity and dry friction, gives the joint's own
// inertia (M_ii) alone. The fraction leaves room for the coupling to the other joints, the Coriolis
// torques and a payload no controller is told of.
constexpr double kDerivedAccelerationShare = 0.5;
// ... and no more than takes a joint to its planned speed in this time: a tracking loop lags behind
// a faster ramp and overshoots the speed to catch up (pid on the PUMA's rectangle, whose motors
// could ramp its waist in 20 ms, reached 39 deg/s against 35 with the torque rule alone).
constexpr double kMinimumRampTime = 0.2;  // s

// The per-joint speeds (rad/s) the limited approach plans at: kApproachMargin times the scene's
// `speed_limit` or kNoLoadSpeedShare of the motor's no-load speed at `voltage_limit`, the lower.
Eigen::VectorXd planned_speed_limit(const std::vector<MotorParams>& motors, double voltage_limit, double speed_limit);
// Per-joint acceleration limits (rad/s^2) of the two rules above, from the nominal model `m` at pose
// `q`, with `voltage_limit` (V) and the joints' planned speeds `speed` (rad/s).
// Throws std::invalid_argument when a joint's motor has no torque to spare there.
Eigen::VectorXd derived_acceleration_limit(const mjModel* m, const std::vector<MotorParams>& motors,
                                           double voltage_limit, const Eigen::VectorXd& speed, const Eigen::VectorXd& q);

class JointSpaceTask {
 public:
  // Reads `approach` from s.params (InputError naming the field for a value other than "limited"
  // or "direct", or "limited" in a scene without a joint speed limit).
  explicit JointSpaceTask(const ControllerSetup& s);

  // The reference at the sample `x`: during the limited approach its profile, else the inverse
  // kinematics of the path's reference at x.time. The first call plans the approach from x.
  const JointReference& reference_at(const MeasuredState& x);
  // The last one given (before the first sample: the path's at t = 0).
  const JointReference& reference() const { return reference_; }
  bool limited_approach() const { return limited_; }
  // When the limited approach joins the path's reference (s; 0 for the direct one or before the
  // first sample), and the limits it was planned at (rad/s, rad/s^2; empty likewise).
  double join_time() const { return join_time_; }
  const Eigen::VectorXd& planned_speeds() const { return planned_speed_; }
  const Eigen::VectorXd& planned_accelerations() const { return planned_acceleration_; }
  // Appends approach_join_time_s (the limited approach only): for a controller's summarise().
  void summarise(std::vector<std::pair<std::string, double>>& metrics) const;

  // `volts` clipped to the limit; `saturated` says whether any was beyond it.
  Eigen::VectorXd clipped(const Eigen::VectorXd& volts, bool& saturated) const {
    saturated = volts.cwiseAbs().maxCoeff() > voltage_limit_;
    return volts.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
  }
  int joints() const { return kinematics_->joints(); }
  const std::vector<MotorParams>& motors() const { return motors_; }
  double voltage_limit() const { return voltage_limit_; }

 private:
  void plan(const MeasuredState& x);

  const Path* path_;
  std::shared_ptr<const ArmKinematics> kinematics_;
  const mjModel* model_;
  std::vector<MotorParams> motors_;
  double voltage_limit_, speed_limit_, acceleration_limit_;
  std::string scene_file_;
  bool limited_ = false, planned_ = false;
  double start_time_ = 0, join_time_ = 0;
  Eigen::VectorXd planned_speed_, planned_acceleration_;
  Approach approach_;
  JointReference path_reference_;  // the inverse kinematics' chain along the path, sample by sample
  JointReference reference_;       // what reference_at gave last
};

}  // namespace armsim
