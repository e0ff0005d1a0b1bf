// Checks and helpers shared by the path kinds' files (src/task/rectangle.cc, circle.cc, ...);
// not part of the task layer's interface.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <armsim/task/path.h>

namespace armsim::path_detail {

// A direction whose component orthogonal to the reference is below this fraction of its own
// length is treated as parallel: normalising such a residue would amplify rounding noise into an
// arbitrary direction, so the caller almost certainly made a mistake.
constexpr double kParallelTolerance = 1e-9;
constexpr double kPi = 3.141592653589793238462643383279502884;  // M_PI is not standard C++.

// The factories' messages read "make_KIND: NAME must ...", NAME being the argument (read_path
// reports them on the scene's field of that name).
inline void require(bool condition, const char* message) {
  if (!condition) throw std::invalid_argument(message);
}

// isfinite rejects NaN and infinity, which would otherwise slip through "> 0" or poison every sample.
inline void require_positive(double value, const char* message) {
  require(std::isfinite(value) && value > 0.0, message);
}

inline Eigen::Vector3d unit_or_throw(const Eigen::Vector3d& vector, const char* message) {
  const double norm = vector.norm();
  require(vector.allFinite() && norm > 0.0 && std::isfinite(norm), message);
  return vector / norm;
}

// The part of `vector` orthogonal to the unit vector `axis`, normalised; throws if it is zero or
// (nearly) parallel to the axis, as then no direction is left.
inline Eigen::Vector3d orthogonal_unit_or_throw(const Eigen::Vector3d& vector, const Eigen::Vector3d& axis,
                                                const char* message) {
  require(vector.allFinite(), message);
  const Eigen::Vector3d residue = vector - vector.dot(axis) * axis;
  require(residue.norm() > kParallelTolerance * vector.norm(), message);
  return residue.normalized();
}

// Time into the current lap: the paths repeat, and reducing t first keeps the sides and angles
// as accurate after many laps as in the first one.
inline double time_in_lap(double t, double lap_time) { return std::fmod(t, lap_time); }

// Distance from p to the segment from `start` along the unit direction, `segment_length` long.
inline double distance_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& start,
                                  const Eigen::Vector3d& unit_direction, double segment_length) {
  const double along = std::clamp((p - start).dot(unit_direction), 0.0, segment_length);
  return (p - (start + along * unit_direction)).norm();
}

// The reference on the circle center + radius (cos(angle) e1 + sin(angle) e2) (e1, e2 orthonormal),
// moving towards e2 at `speed`: velocity tangent, acceleration centripetal.
inline PathSample on_circle(const Eigen::Vector3d& center, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2,
                            double radius, double angle, double speed) {
  const Eigen::Vector3d radial = std::cos(angle) * e1 + std::sin(angle) * e2;
  const Eigen::Vector3d tangent = -std::sin(angle) * e1 + std::cos(angle) * e2;
  return {center + radius * radial, speed * tangent, -(speed * speed / radius) * radial};
}

// Distance from p to the full circle of `radius` about `center` in the plane of unit `normal`:
// the nearest point lies in the half-plane through the axis and p, so it is the distance from
// (rho, h) to (r, 0) in that half-plane; on the axis (rho = 0) every point is nearest.
inline double distance_to_circle(const Eigen::Vector3d& p, const Eigen::Vector3d& center,
                                 const Eigen::Vector3d& normal, double radius) {
  const Eigen::Vector3d offset = p - center;
  const double height = offset.dot(normal);
  const double rho = (offset - height * normal).norm();
  return std::hypot(height, rho - radius);
}

// Upper bound of a path's sizes (m) in a scene: far beyond any arm's reach, but finite so that a
// typo like 1e300 is named as a size before the workspace check.
constexpr double kMaxPathSizeM = 5.0;

// Most waypoints a [path] table may list: a path, not a data file (kind "trajectory" reads those).
constexpr int kMaxWaypoints = 10000;

}  // namespace armsim::path_detail
