// Path kind "rectangle": the paper's planar rectangle (sec. 6, 1 cm/s).
#include <Eigen/Geometry>

#include <algorithm>
#include <array>

#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;

class Rectangle final : public Path {
 public:
  Rectangle(const Eigen::Vector3d& corner, const Eigen::Vector3d& u, const Eigen::Vector3d& v, double size_u,
            double size_v, double speed)
      : speed_(speed) {
    require(corner.allFinite(), "make_rectangle: corner must be finite");
    require_positive(size_u, "make_rectangle: size_u must be a finite value > 0");
    require_positive(size_v, "make_rectangle: size_v must be a finite value > 0");
    require_positive(speed, "make_rectangle: speed must be a finite value > 0");
    const Eigen::Vector3d unit_u = unit_or_throw(u, "make_rectangle: u must be finite and non-zero");
    const Eigen::Vector3d unit_v =
        orthogonal_unit_or_throw(v, unit_u, "make_rectangle: v must be finite, non-zero and not parallel to u");
    directions_ = {unit_u, unit_v, -unit_u, -unit_v};
    side_lengths_ = {size_u, size_v, size_u, size_v};
    // Each side starts where the previous ends; accumulating keeps the corners consistent.
    side_starts_[0] = corner;
    for (int i = 1; i < 4; ++i) side_starts_[i] = side_starts_[i - 1] + side_lengths_[i - 1] * directions_[i - 1];
    length_ = 2.0 * (size_u + size_v);
  }

  // Sides are half-open in time: at a corner time the reference already moves along the next side.
  PathSample sample(double t) const override {
    if (t < 0.0) return {side_starts_[0], Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    double along = speed_ * time_in_lap(t, length_ / speed_);
    int side = 0;
    // The last side also takes any rounding overshoot past the lap length.
    while (side < 3 && along >= side_lengths_[side]) along -= side_lengths_[side++];
    return {side_starts_[side] + along * directions_[side], speed_ * directions_[side], Eigen::Vector3d::Zero()};
  }

  double distance(const Eigen::Vector3d& p) const override {
    double nearest = distance_to_segment(p, side_starts_[0], directions_[0], side_lengths_[0]);
    for (int i = 1; i < 4; ++i)
      nearest = std::min(nearest, distance_to_segment(p, side_starts_[i], directions_[i], side_lengths_[i]));
    return nearest;
  }

  double length() const override { return length_; }
  double speed() const override { return speed_; }
  std::string kind() const override { return "rectangle"; }

 private:
  std::array<Eigen::Vector3d, 4> side_starts_;
  std::array<Eigen::Vector3d, 4> directions_;
  std::array<double, 4> side_lengths_;
  double length_;
  double speed_;
};

}  // namespace

std::unique_ptr<Path> make_rectangle(const Eigen::Vector3d& corner, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                     double size_u, double size_v, double speed) {
  return std::make_unique<Rectangle>(corner, u, v, size_u, size_v, speed);
}

// [path] keys: corner, u, v (3 numbers each), size_u_m, size_v_m (m, in (0, 5]).
std::unique_ptr<Path> read_rectangle(const TableReader& r, double speed) {
  return make_rectangle(r.vector("corner", 3), r.vector("u", 3), r.vector("v", 3),
                        r.number("size_u_m", Range::positive(kMaxPathSizeM)),
                        r.number("size_v_m", Range::positive(kMaxPathSizeM)), speed);
}

}  // namespace armsim
