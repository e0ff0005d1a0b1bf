// The trapezoid speed profile (`profile = "trapezoid"`): any constant-speed path, started from
// rest with a bounded acceleration, as a real robot would. The wrapped path is re-timed: at time t
// the reference is where the constant-speed one is at tau(t) = s(t) / speed, s(t) the distance
// travelled; by the chain rule velocity = v(tau) tau' and acceleration = a(tau) tau'^2 + v(tau) tau''.
#include <algorithm>
#include <cmath>

#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;

class Trapezoid final : public Path {
 public:
  Trapezoid(std::unique_ptr<Path> path, double acceleration) : path_(std::move(path)), acceleration_(acceleration) {
    require(path_ != nullptr, "make_trapezoid: path must not be null");
    require_positive(acceleration, "make_trapezoid: accel_mps2 must be a finite value > 0");
    const double speed = path_->speed(), length = path_->length();
    // An open path too short to reach the speed: accelerate over half, decelerate over the other.
    peak_speed_ = path_->closed() ? speed : std::min(speed, std::sqrt(acceleration * length));
    ramp_time_ = peak_speed_ / acceleration;
    ramp_length_ = 0.5 * peak_speed_ * ramp_time_;
    cruise_end_ = ramp_time_ + (path_->closed() ? 0.0 : std::max(0.0, length - 2.0 * ramp_length_) / peak_speed_);
  }

  PathSample sample(double t) const override {
    if (t < 0.0) return path_->sample(t);
    // Distance travelled s, its rate and acceleration.
    double s, rate, accel;
    const double length = path_->length();
    if (t < ramp_time_) {
      s = 0.5 * acceleration_ * t * t, rate = acceleration_ * t, accel = acceleration_;
    } else if (path_->closed() || t < cruise_end_) {
      s = ramp_length_ + peak_speed_ * (t - ramp_time_), rate = peak_speed_, accel = 0.0;
    } else if (t < cruise_end_ + ramp_time_) {
      const double left = cruise_end_ + ramp_time_ - t;  // time to rest
      s = length - 0.5 * acceleration_ * left * left, rate = acceleration_ * left, accel = -acceleration_;
    } else {
      s = length, rate = 0.0, accel = 0.0;
    }
    const double speed = path_->speed();
    // The constant-speed path at tau = s / speed: an open one stays at its end from tau = length / speed.
    const double tau = path_->closed() ? s / speed : std::min(s, length) / speed;
    const PathSample at = path_->sample(tau);
    const double dtau = rate / speed, ddtau = accel / speed;
    return {at.position, dtau * at.velocity, dtau * dtau * at.acceleration + ddtau * at.velocity};
  }

  double distance(const Eigen::Vector3d& p) const override { return path_->distance(p); }
  double length() const override { return path_->length(); }
  double speed() const override { return path_->speed(); }
  std::string kind() const override { return path_->kind(); }
  bool closed() const override { return path_->closed(); }
  const Path& constant_speed() const override { return path_->constant_speed(); }

 private:
  std::unique_ptr<Path> path_;
  double acceleration_, peak_speed_, ramp_time_, ramp_length_, cruise_end_;
};

}  // namespace

std::unique_ptr<Path> make_trapezoid(std::unique_ptr<Path> constant_speed_path, double acceleration) {
  return std::make_unique<Trapezoid>(std::move(constant_speed_path), acceleration);
}

}  // namespace armsim
