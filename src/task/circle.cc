// Path kind "circle": the paper's 3-D circle (sec. 6, 2 cm/s) in any plane.
#include <Eigen/Geometry>

#include <cmath>

#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;

class Circle final : public Path {
 public:
  Circle(const Eigen::Vector3d& center, const Eigen::Vector3d& normal, const Eigen::Vector3d& start_direction,
         double radius, double speed)
      : center_(center), radius_(radius), speed_(speed) {
    require(center.allFinite(), "make_circle: center must be finite");
    require_positive(radius, "make_circle: radius must be a finite value > 0");
    require_positive(speed, "make_circle: speed must be a finite value > 0");
    normal_ = unit_or_throw(normal, "make_circle: normal must be finite and non-zero");
    e1_ = orthogonal_unit_or_throw(start_direction, normal_,
                                   "make_circle: start_direction must be finite, non-zero and "
                                   "not parallel to the normal");
    e2_ = normal_.cross(e1_);  // Right-handed (e1, e2, n): counter-clockwise about the normal.
  }

  PathSample sample(double t) const override {
    if (t < 0.0) return {center_ + radius_ * e1_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const double angle = speed_ * time_in_lap(t, length() / speed_) / radius_;
    return on_circle(center_, e1_, e2_, radius_, angle, speed_);
  }

  double distance(const Eigen::Vector3d& p) const override { return distance_to_circle(p, center_, normal_, radius_); }

  double length() const override { return 2.0 * kPi * radius_; }
  double speed() const override { return speed_; }
  std::string kind() const override { return "circle"; }

 private:
  Eigen::Vector3d center_;
  Eigen::Vector3d normal_;
  Eigen::Vector3d e1_;
  Eigen::Vector3d e2_;
  double radius_;
  double speed_;
};

}  // namespace

std::unique_ptr<Path> make_circle(const Eigen::Vector3d& center, const Eigen::Vector3d& normal,
                                  const Eigen::Vector3d& start_direction, double radius, double speed) {
  return std::make_unique<Circle>(center, normal, start_direction, radius, speed);
}

// [path] keys: center, normal, start_direction (3 numbers each), radius_m (m, in (0, 5]).
std::unique_ptr<Path> read_circle(const TableReader& r, double speed) {
  return make_circle(r.vector("center", 3), r.vector("normal", 3), r.vector("start_direction", 3),
                     r.number("radius_m", Range::positive(kMaxPathSizeM)), speed);
}

}  // namespace armsim
