#include <armsim/task/approach.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armsim {
namespace {

// Speeds at the limit up to rounding count as within it (a target cruising exactly at the limit).
constexpr double kSpeedSlack = 1e-12;

// Distance covered in `duration` by the three phases through cruise speed vc at acceleration a.
double distance_through(double vc, double v0, double v1, double a, double duration) {
  return vc * duration - (vc - v0) * std::abs(vc - v0) / (2 * a) - (vc - v1) * std::abs(vc - v1) / (2 * a);
}

}  // namespace

void TransferProfile::sample(double t, double& position, double& speed, double& acceleration) const {
  t = std::clamp(t, 0.0, duration());
  const double t1 = std::min(t, first_time);
  position = start + start_speed * t1 + 0.5 * first_acceleration * t1 * t1;
  speed = start_speed + first_acceleration * t1;
  acceleration = first_acceleration;
  if (t <= first_time) return;
  const double t2 = std::min(t - first_time, cruise_time);
  position += cruise_speed * t2;
  speed = cruise_speed;
  acceleration = 0;
  if (t <= first_time + cruise_time) return;
  const double t3 = t - first_time - cruise_time;
  position += cruise_speed * t3 + 0.5 * last_acceleration * t3 * t3;
  speed = cruise_speed + last_acceleration * t3;
  acceleration = last_acceleration;
}

bool transfer_in_time(double distance, double v0, double v1, double speed_limit, double acceleration_limit,
                      double duration, TransferProfile* profile) {
  const double a = acceleration_limit, T = duration;
  if (!(T >= 0) || std::abs(v1) > speed_limit * (1 + kSpeedSlack) || std::abs(v0 - v1) > a * T) return false;
  // The cruise speeds whose two speed changes fit in T, within the speed limit.
  double lo = std::max(-speed_limit, 0.5 * (v0 + v1 - a * T));
  double hi = std::min(speed_limit, 0.5 * (v0 + v1 + a * T));
  if (lo > hi) return false;
  const double least = distance_through(lo, v0, v1, a, T), most = distance_through(hi, v0, v1, a, T);
  // The ends are exact profiles: within rounding of one of them is that one.
  const double slack = 1e-12 * (1 + std::abs(least) + std::abs(most));
  if (distance < least - slack || distance > most + slack) return false;
  if (!profile) return true;
  double vc;
  if (distance <= least) {
    vc = lo;
  } else if (distance >= most) {
    vc = hi;
  } else {
    // D(vc) rises with vc: bisect until the bracket is one floating-point step wide.
    for (;;) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      (distance_through(mid, v0, v1, a, T) < distance ? lo : hi) = mid;
    }
    vc = std::abs(distance_through(lo, v0, v1, a, T) - distance) < std::abs(distance_through(hi, v0, v1, a, T) - distance)
             ? lo
             : hi;
  }
  profile->start = 0;
  profile->start_speed = v0;
  profile->cruise_speed = vc;
  profile->first_acceleration = vc >= v0 ? a : -a;
  profile->last_acceleration = v1 >= vc ? a : -a;
  profile->first_time = std::abs(vc - v0) / a;
  profile->last_time = std::abs(v1 - vc) / a;
  profile->cruise_time = std::max(0.0, T - profile->first_time - profile->last_time);
  return true;
}

void Approach::sample(double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot, Eigen::VectorXd& qddot) const {
  const int n = joints();
  q.resize(n);
  qdot.resize(n);
  qddot.resize(n);
  for (int i = 0; i < n; ++i) joints_[static_cast<size_t>(i)].sample(t, q[i], qdot[i], qddot[i]);
}

bool plan_approach(const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0, const JointTarget& target,
                   const Eigen::VectorXd& speed_limit, const Eigen::VectorXd& acceleration_limit,
                   const ApproachSearch& search, Approach& plan) {
  const Eigen::Index n = q0.size();
  if (qdot0.size() != n || speed_limit.size() != n || acceleration_limit.size() != n)
    throw std::invalid_argument("plan_approach: q0, qdot0 and the limits must have one entry per joint");
  if (!(speed_limit.minCoeff() > 0) || !(acceleration_limit.minCoeff() > 0))
    throw std::invalid_argument("plan_approach: the speed and acceleration limits must be positive");
  if (!(search.scan_step > 0) || !(search.horizon >= 0) || !(search.time_tolerance > 0))
    throw std::invalid_argument("plan_approach: scan_step and time_tolerance must be positive, horizon >= 0");
  Eigen::VectorXd q(n), qdot(n), join_q, join_qdot;  // the target now, and where the latest join found meets it
  auto every_joint_arrives = [&](double T) {
    target(T, q, qdot);
    if (q.size() != n || qdot.size() != n) throw std::invalid_argument("plan_approach: the target has the wrong size");
    for (Eigen::Index i = 0; i < n; ++i)
      if (!transfer_in_time(q[i] - q0[i], qdot0[i], qdot[i], speed_limit[i], acceleration_limit[i], T)) return false;
    join_q = q;
    join_qdot = qdot;
    return true;
  };
  // Scan for the first join time that works, then bisect the step before it.
  double late = 0;
  bool found = false;
  for (long k = 0; !found; ++k) {
    late = static_cast<double>(k) * search.scan_step;
    if (late > search.horizon) return false;
    found = every_joint_arrives(late);
  }
  if (late > 0) {
    double early = late - search.scan_step;
    while (late - early > search.time_tolerance) {
      const double mid = 0.5 * (early + late);
      if (mid <= early || mid >= late) break;
      (every_joint_arrives(mid) ? late : early) = mid;
    }
  }
  std::vector<TransferProfile> profiles(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    TransferProfile& p = profiles[static_cast<size_t>(i)];
    if (!transfer_in_time(join_q[i] - q0[i], qdot0[i], join_qdot[i], speed_limit[i], acceleration_limit[i], late, &p))
      throw std::logic_error("plan_approach: the join time found admits no profile");  // cannot happen
    p.start = q0[i];
  }
  plan = Approach(late, std::move(profiles));
  return true;
}

}  // namespace armsim
