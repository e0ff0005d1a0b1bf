// Path kind "polyline": straight segments through waypoints, open or closed, corners optionally
// rounded by circular arcs; exact arc lengths, so constant speed and distance are closed forms.
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;

// A straight segment (from `start` along `direction`) or an arc of `radius` about `center` from
// center + radius e1 towards e2, through `angle`.
struct Piece {
  bool arc = false;
  Eigen::Vector3d start = Eigen::Vector3d::Zero(), direction = Eigen::Vector3d::Zero(), center = Eigen::Vector3d::Zero(),
                  e1 = Eigen::Vector3d::Zero(), e2 = Eigen::Vector3d::Zero();
  double radius = 0.0, angle = 0.0, length = 0.0;
};

// Angles this close to 0 are straight on (no arc); this close to pi the path reverses, where no
// arc tangent to both segments exists.
constexpr double kStraightAngle = 1e-12, kReversalMargin = 1e-9;

class Polyline final : public Path {
 public:
  Polyline(const Eigen::MatrixX3d& waypoints, bool closed, double blend_radius, double speed)
      : closed_(closed), speed_(speed) {
    const int n = static_cast<int>(waypoints.rows());
    require(n >= (closed ? 3 : 2), closed ? "make_polyline: waypoints must be at least 3 for a closed polyline"
                                          : "make_polyline: waypoints must be at least 2");
    require(waypoints.allFinite(), "make_polyline: waypoints must be finite");
    require(std::isfinite(blend_radius) && blend_radius >= 0.0, "make_polyline: blend_radius_m must be finite and >= 0");
    require_positive(speed, "make_polyline: speed must be a finite value > 0");
    const int segments = closed ? n : n - 1;
    std::vector<Eigen::Vector3d> from(segments), along(segments);
    std::vector<double> lengths(segments);
    for (int i = 0; i < segments; ++i) {
      from[i] = waypoints.row(i).transpose();
      const Eigen::Vector3d to = waypoints.row((i + 1) % n).transpose();
      lengths[i] = (to - from[i]).norm();
      if (!(lengths[i] > 0.0))
        throw std::invalid_argument("make_polyline: waypoints must not repeat: waypoints " + std::to_string(i) +
                                    " and " + std::to_string((i + 1) % n) + " coincide");
      along[i] = (to - from[i]) / lengths[i];
    }
    // Corner k joins segment k - 1 to segment k (an open polyline has none at its ends). trim[i]
    // is how much of segment i its start and end arcs take.
    std::vector<Piece> arcs(segments);
    std::vector<double> trim_start(segments, 0.0), trim_end(segments, 0.0);
    for (int k = closed ? 0 : 1; k < (closed ? n : n - 1) && blend_radius > 0.0; ++k) {
      const int in = (k + segments - 1) % segments, out = k;
      const double angle = std::atan2(along[in].cross(along[out]).norm(), along[in].dot(along[out]));
      if (angle < kStraightAngle) continue;
      if (angle > kPi - kReversalMargin)
        throw std::invalid_argument("make_polyline: blend_radius_m must be 0 where the path turns back (waypoint " +
                                    std::to_string(k) + ")");
      const double tangent_length = blend_radius * std::tan(0.5 * angle);
      trim_end[in] = trim_start[out] = tangent_length;
      Piece& arc = arcs[k];
      arc.arc = true;
      arc.radius = blend_radius;
      arc.angle = angle;
      arc.length = blend_radius * angle;
      const Eigen::Vector3d inward = (along[out] - along[out].dot(along[in]) * along[in]).normalized();
      arc.start = waypoints.row(k).transpose() - tangent_length * along[in];
      arc.center = arc.start + blend_radius * inward;
      arc.e1 = -inward;
      arc.e2 = along[in];
    }
    for (int i = 0; i < segments; ++i)
      if (trim_start[i] + trim_end[i] > lengths[i] * (1.0 + 1e-12))
        throw std::invalid_argument(fmt::format("make_polyline: blend_radius_m must let the corner arcs fit: segment "
                                                "{} (waypoints {} to {}) is {:g} m long, its arcs take {:g} m",
                                                i, i, (i + 1) % n, lengths[i], trim_start[i] + trim_end[i]));
    // Segment i (trimmed), then the arc at its end waypoint; a closed lap ends with waypoint 0's arc.
    for (int i = 0; i < segments; ++i) {
      Piece segment;
      segment.start = from[i] + trim_start[i] * along[i];
      segment.direction = along[i];
      segment.length = std::max(0.0, lengths[i] - trim_start[i] - trim_end[i]);
      if (segment.length > 0.0) pieces_.push_back(segment);
      const Piece& arc = arcs[(i + 1) % segments];
      if (arc.arc && (closed || i + 1 < segments)) pieces_.push_back(arc);
    }
    starts_.push_back(0.0);
    for (const Piece& p : pieces_) starts_.push_back(starts_.back() + p.length);
    length_ = starts_.back();
    starts_.pop_back();
    start_ = pieces_.front().arc ? pieces_.front().center + pieces_.front().radius * pieces_.front().e1
                                 : pieces_.front().start;
    end_ = waypoints.row(n - 1).transpose();
  }

  PathSample sample(double t) const override {
    if (t < 0.0) return {start_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const double lap_time = length_ / speed_;
    if (!closed_ && t >= lap_time) return {end_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const double along = speed_ * (closed_ ? time_in_lap(t, lap_time) : t);
    // Pieces are half-open: at a junction the reference is already on the next one.
    const size_t i = static_cast<size_t>(std::upper_bound(starts_.begin(), starts_.end(), along) - starts_.begin()) - 1;
    const Piece& p = pieces_[i];
    const double local = along - starts_[i];
    if (p.arc) return on_circle(p.center, p.e1, p.e2, p.radius, local / p.radius, speed_);
    return {p.start + local * p.direction, speed_ * p.direction, Eigen::Vector3d::Zero()};
  }

  double distance(const Eigen::Vector3d& p) const override {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Piece& piece : pieces_) nearest = std::min(nearest, piece.arc ? distance_to_arc(p, piece)
                                                                             : distance_to_segment(p, piece.start, piece.direction, piece.length));
    return nearest;
  }

  double length() const override { return length_; }
  double speed() const override { return speed_; }
  std::string kind() const override { return "polyline"; }
  bool closed() const override { return closed_; }

 private:
  // The circle's distance where p's direction from the center falls within the arc; else the
  // nearer end (where the neighbouring segments are at least as near).
  static double distance_to_arc(const Eigen::Vector3d& p, const Piece& arc) {
    const Eigen::Vector3d offset = p - arc.center;
    const double angle = std::atan2(offset.dot(arc.e2), offset.dot(arc.e1));
    if (angle >= 0.0 && angle <= arc.angle) return distance_to_circle(p, arc.center, arc.e1.cross(arc.e2), arc.radius);
    const Eigen::Vector3d end = arc.center + arc.radius * (std::cos(arc.angle) * arc.e1 + std::sin(arc.angle) * arc.e2);
    return std::min((p - (arc.center + arc.radius * arc.e1)).norm(), (p - end).norm());
  }

  std::vector<Piece> pieces_;
  std::vector<double> starts_;  // arc length at the start of each piece
  Eigen::Vector3d start_, end_;
  double length_;
  bool closed_;
  double speed_;
};

}  // namespace

std::unique_ptr<Path> make_polyline(const Eigen::MatrixX3d& waypoints, bool closed, double blend_radius, double speed) {
  return std::make_unique<Polyline>(waypoints, closed, blend_radius, speed);
}

// [path] keys: waypoints ([[x, y, z], ...], m), closed (default false), blend_radius_m (m, in
// [0, 5], default 0: sharp corners).
std::unique_ptr<Path> read_polyline(const TableReader& r, double speed) {
  const bool closed = r.boolean("closed", false);
  const Eigen::MatrixX3d waypoints = r.rows("waypoints", 3, closed ? 3 : 2, kMaxWaypoints);
  const double blend_radius = r.number("blend_radius_m", 0.0, Range::nonnegative(kMaxPathSizeM));
  return make_polyline(waypoints, closed, blend_radius, speed);
}

}  // namespace armsim
