// Path kind "helix": a circle about an axis rising by the pitch per turn, for a number of turns
// (open: the reference stops at its end).
#include <Eigen/Geometry>

#include <cmath>

#include <armsim/task/arc_length.h>
#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;

// Table intervals and distance chords per turn (chord sag 1e-5 of the radius, refined anyway).
constexpr int kTableNodesPerTurn = 64, kDistanceChordsPerTurn = 1024;
constexpr double kMaxTurns = 100.0;

}  // namespace

std::unique_ptr<Path> make_helix(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                                 const Eigen::Vector3d& start_direction, double radius, double pitch, double turns,
                                 double speed) {
  require(center.allFinite(), "make_helix: center must be finite");
  require_positive(radius, "make_helix: radius must be a finite value > 0");
  require(std::isfinite(pitch), "make_helix: pitch must be finite");
  require(std::isfinite(turns) && turns > 0.0 && turns <= kMaxTurns, "make_helix: turns must be in (0, 100]");
  const Eigen::Vector3d n = unit_or_throw(axis, "make_helix: axis must be finite and non-zero");
  const Eigen::Vector3d e1 = orthogonal_unit_or_throw(
      start_direction, n, "make_helix: start_direction must be finite, non-zero and not parallel to the axis");
  const Eigen::Vector3d e2 = n.cross(e1);  // counter-clockwise about the axis
  const double rise = pitch / (2.0 * kPi);  // per radian
  const auto curve = [=](double u) -> CurvePoint {
    const Eigen::Vector3d radial = std::cos(u) * e1 + std::sin(u) * e2;
    const Eigen::Vector3d tangent = -std::sin(u) * e1 + std::cos(u) * e2;
    return {center + radius * radial + rise * u * n, radius * tangent + rise * n, -radius * radial};
  };
  const double end = 2.0 * kPi * turns;
  return make_arc_length_path("helix", curve, uniform_nodes(end, static_cast<int>(std::ceil(turns * kTableNodesPerTurn))),
                              uniform_nodes(end, static_cast<int>(std::ceil(turns * kDistanceChordsPerTurn))), false,
                              speed, "make_helix: radius must be > 0");
}

// [path] keys: center, axis, start_direction (3 numbers each), radius_m (m, in (0, 5]), pitch_m
// (m per turn, in [-5, 5]), turns (in (0, 100]).
std::unique_ptr<Path> read_helix(const TableReader& r, double speed) {
  return make_helix(r.vector("center", 3), r.vector("axis", 3), r.vector("start_direction", 3),
                    r.number("radius_m", Range::positive(kMaxPathSizeM)),
                    r.number("pitch_m", Range::between(-kMaxPathSizeM, kMaxPathSizeM)),
                    r.number("turns", Range::positive(kMaxTurns)), speed);
}

}  // namespace armsim
