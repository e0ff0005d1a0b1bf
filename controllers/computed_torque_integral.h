// Computed torque with integral action (issue 11's second baseline): ctc's law (computed_torque.h)
// with a PID outer loop on the same exact nominal dynamics,
//   qdd_cmd = qdd_r + Kv (qd_r - qd) + Kp e + Ki int(e),  e = q_r - q,
//   tau = M(q) qdd_cmd + c(q, qd) + g(q) + f(qd),
// through the motor's inverse model to voltages, clipped to the limit. The integral absorbs what
// the nominal model misses (a payload, motors off their data sheet, a constant disturbance).
//
// Defaults (kp 1600 1/s^2, kv 80 1/s, ki 8000 1/s^3, 1 kHz), chosen once for every shipped scene:
// the PD part alone is critically damped at 40 rad/s (kp = 40^2, kv = 2 x 40) and ki / kp = 5 rad/s
// puts the integral's pole below it. ctc's own gains (12, 7) are far too soft here: the paper's
// 8 kg at the hand makes the true elbow about 9 times heavier than the nominal model's (and the
// shoulder 2.5 times), which roughly divides the feedback gains by as much; the cubic
// s^3 + a (kv s^2 + kp s + ki) stays stable only for a > ki / (kv kp), 1/16 here (a triple pole
// would give 1/9 whatever its speed, too little for the elbow).
//
// Anti-windup: conditional integration (controllers/anti_windup_integral.h) on each joint's
// voltage.
#pragma once

#include <mujoco/mujoco.h>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/model.h>
#include <armsim/controllers/anti_windup_integral.h>
#include <armsim/controllers/controller.h>
#include <armsim/controllers/joint_space_task.h>

namespace armsim {

class ComputedTorqueIntegralController : public Controller {
 public:
  static constexpr NumberKey kKp{"kp", 1600.0, Range::nonnegative(1e6)};
  static constexpr NumberKey kKv{"kv", 80.0, Range::nonnegative(1e4)};
  static constexpr NumberKey kKi{"ki", 8000.0, Range::nonnegative(1e8)};
  static std::string summary();  // for `armsim list`, with the defaults above

  explicit ComputedTorqueIntegralController(const ControllerSetup& setup);
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  // approach_join_time_s when the reference began with the limited approach.
  void summarise(const std::vector<double>& /*sample_times*/, const std::vector<std::vector<double>>& /*diagnostics*/,
                 double /*reach_time*/, std::vector<std::pair<std::string, double>>& metrics) const override {
    task_.summarise(metrics);
  }
  Diagnostics diagnostics() const override;

 private:
  const mjModel* model_;
  DataPtr data_;
  double kp_, kv_, ki_, sample_time_;
  JointSpaceTask task_;
  AntiWindupIntegral integral_;
  bool saturated_ = false;
};

}  // namespace armsim
