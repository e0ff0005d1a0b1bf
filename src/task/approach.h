// The approach: a joint reference from the measured start state onto a moving joint reference
// q_r(t) (the inverse kinematics of the path's reference), time-optimal under per-joint speed and
// acceleration limits and synchronised across joints: every joint joins q_r at the same time T,
// with no jump in position or speed. Before T the approach's profile is the reference, after T
// q_r itself.
//
// One joint goes from (p0, v0) to (p1, v1) in exactly T by three phases at full acceleration a:
// from v0 to a cruise speed vc, cruise, from vc to v1. Over the cruise speeds the phases fit in T
// (|vc - v0| + |vc - v1| <= a T, |vc| <= v) the distance covered,
//   D(vc) = vc T - (vc - v0)|vc - v0| / 2a - (vc - v1)|vc - v1| / 2a,
// rises monotonically (dD/dvc is the cruise time), from the least distance any profile under the
// limits covers in T (lowest vc) to the most (highest vc: bang-coast-bang); every distance in
// between is one vc, found by bisection. So a joint can arrive exactly at T if and only if its
// distance lies in that interval, and T is the earliest time at which every joint's does (scanned,
// then bisected). The acceleration is piecewise constant (+-a or 0), the speed continuous.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace armsim {

// One joint's motion over [0, duration]: from (start, start_speed) at `first_acceleration` to
// cruise_speed, cruise, then at `last_acceleration` to the end speed.
struct TransferProfile {
  double start = 0, start_speed = 0, cruise_speed = 0;
  double first_acceleration = 0, last_acceleration = 0;  // signed (rad/s^2)
  double first_time = 0, cruise_time = 0, last_time = 0;  // phase lengths (s)
  double duration() const { return first_time + cruise_time + last_time; }
  // Position, speed and acceleration at time t (clamped to [0, duration]; at the end the
  // acceleration is that of the last phase).
  void sample(double t, double& position, double& speed, double& acceleration) const;
};

// The profile that moves one joint by `distance` from speed v0 to speed v1 in exactly `duration`
// under |speed| <= speed_limit (v0 may exceed it: it is brought down first) and |acceleration| <=
// acceleration_limit; false when no motion under the limits does (v1 beyond the speed limit, a
// speed change too large for the time, a distance outside what the time allows).
bool transfer_in_time(double distance, double v0, double v1, double speed_limit, double acceleration_limit,
                      double duration, TransferProfile* profile = nullptr);

// The joint reference the approach joins: position and speed at time t >= 0. The search asks for
// times in increasing order while it scans, then for times within its last step.
using JointTarget = std::function<void(double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot)>;

struct ApproachSearch {
  double scan_step = 0.01;  // s: the candidate join times scanned before the bisection
  double horizon = 120;     // s: no join later than this
  double time_tolerance = 1e-9;  // s: the bisection's final bracket
};

// The planned approach: one profile per joint, all of duration join_time.
class Approach {
 public:
  Approach() = default;
  Approach(double join_time, std::vector<TransferProfile> joints) : join_time_(join_time), joints_(std::move(joints)) {}
  double join_time() const { return join_time_; }
  int joints() const { return static_cast<int>(joints_.size()); }
  const TransferProfile& joint(int i) const { return joints_[static_cast<size_t>(i)]; }
  // The reference at time t <= join_time() (sized to joints()).
  void sample(double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot, Eigen::VectorXd& qddot) const;

 private:
  double join_time_ = 0;
  std::vector<TransferProfile> joints_;
};

// The time-optimal synchronised approach from (q0, qdot0) onto `target` under per-joint limits
// (all sizes n = q0.size(); limits > 0). Returns false when no join time up to search.horizon
// works (the target moves faster than the speed limit all that time). Throws std::invalid_argument
// on mismatched sizes or non-positive limits.
bool plan_approach(const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0, const JointTarget& target,
                   const Eigen::VectorXd& speed_limit, const Eigen::VectorXd& acceleration_limit,
                   const ApproachSearch& search, Approach& plan);

}  // namespace armsim
