// Path kind "spline": a C2 cubic spline through waypoints (natural when open, periodic when
// closed), parameterised by chord length, traversed at constant speed along its arc length.
#include <armsim/task/arc_length.h>
#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

#include <algorithm>
#include <memory>
#include <string>

namespace armsim {
namespace {

using namespace path_detail;

// Table intervals per spline piece (|r'| is smooth within a piece, only C1 across knots: the
// table's nodes include every knot); chords per piece for the distance.
constexpr int kTablePartsPerPiece = 16, kMaxDistanceChords = 40000, kMaxDistancePartsPerPiece = 64;

}  // namespace

std::unique_ptr<Path> make_spline(const Eigen::MatrixX3d& waypoints, bool closed, double speed) {
  const int n = static_cast<int>(waypoints.rows());
  require(n >= (closed ? 3 : 2), closed ? "make_spline: waypoints must be at least 3 for a closed spline"
                                        : "make_spline: waypoints must be at least 2");
  require(waypoints.allFinite(), "make_spline: waypoints must be finite");
  // A closed spline runs back to its first waypoint: that point once more, one chord further.
  Eigen::MatrixX3d values(closed ? n + 1 : n, 3);
  values.topRows(n) = waypoints;
  if (closed) values.row(n) = waypoints.row(0);
  std::vector<double> knots{0.0};
  for (int i = 0; i + 1 < values.rows(); ++i) {
    const double chord = (values.row(i + 1) - values.row(i)).norm();
    if (!(chord > 0.0))
      throw std::invalid_argument("make_spline: waypoints must not repeat: waypoints " + std::to_string(i) + " and " +
                                  std::to_string((i + 1) % n) + " coincide");
    knots.push_back(knots.back() + chord);
  }
  const auto spline = std::make_shared<CubicSpline>(knots, values, closed);
  const int pieces = static_cast<int>(knots.size()) - 1;
  const int distance_parts = std::clamp(kMaxDistanceChords / pieces, 1, kMaxDistancePartsPerPiece);
  return make_arc_length_path("spline", [spline](double u) { return spline->at(u); },
                              subdivided(knots, kTablePartsPerPiece), subdivided(knots, distance_parts), closed, speed,
                              "make_spline: waypoints must not make the spline stop (a cusp where it turns back)",
                              [spline](double u) { return spline->rate(u); });
}

// [path] keys: waypoints ([[x, y, z], ...], m), closed (default false).
std::unique_ptr<Path> read_spline(const TableReader& r, double speed) {
  const bool closed = r.boolean("closed", false);
  return make_spline(r.rows("waypoints", 3, closed ? 3 : 2, kMaxWaypoints), closed, speed);
}

}  // namespace armsim
