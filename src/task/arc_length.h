// Machinery shared by the path kinds whose geometry is a parametric curve r(u) (spline, helix,
// lissajous, trajectory): a C2 cubic spline, the numerical arc length s(u) and its inverse, the
// distance from a point to the curve, and the curve traversed at constant speed along its arc
// length. Not part of the task layer's interface (see path.h).
//
// Tolerances (checked by tests/test_path.cc against closed forms):
//  - arc length: 5-point Gauss-Legendre on each table interval; the kinds choose intervals small
//    enough (a few hundred per lap) that s(u) is exact to ~1e-12 m on their curves. Inverting
//    s(u) = s by safeguarded Newton to 1e-15 m. Since u'(s) = 1/|r'(u)| at the computed u, the
//    reference's speed equals speed_mps to rounding whatever the table's error; only where along
//    the curve it is at a given time carries the arc-length error.
//  - distance: the nearest chords of dense samples (found through bounding spheres of blocks of
//    chords, so a call visits a few blocks, not every chord), each refined by safeguarded Newton
//    on d/du |r(u) - p|^2 = 0; exact to ~1e-12 m (at worst a few chord sags, ~1e-7 m at the kinds'
//    densities, when more than kDistanceCandidates chords are equally near, e.g. a point on a
//    helix's axis). It runs at the log rate.
//  - inverse: a quintic Hermite guess of u(s) from u' and u'' at the table's nodes, then Newton;
//    a step that the quadratic-convergence bound already puts within tolerance is taken unchecked,
//    and r there is Taylor's from the last evaluation (the reference's acceleration then carries
//    |r'''| times that step, ~1e-10 relative). Both matter: the loop samples the path every step
//    (the spline scene's ctc run loop within 5 % of the rectangle's, benchmarks/run_loop.cc).
#pragma once

#include <Eigen/Core>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <armsim/task/path.h>

namespace armsim::path_detail {

// Position r(u) of a curve and its first two derivatives with respect to the parameter u.
struct CurvePoint {
  Eigen::Vector3d position, first, second;
};
// A closed curve must accept any u (it is periodic); an open one is evaluated within its nodes.
using Curve = std::function<CurvePoint(double u)>;
// |r'(u)| alone, where a kind has it cheaper than Curve (the arc length integrates it).
using CurveRate = std::function<double(double u)>;

// 0, end / count, ..., end (count + 1 nodes).
std::vector<double> uniform_nodes(double end, int count);
// Each interval between consecutive knots split into `parts` equal intervals.
std::vector<double> subdivided(const std::vector<double>& knots, int parts);

// Cubic spline through one row of `values` per knot (knots strictly increasing), C2: natural
// (zero second derivative at both ends) or periodic (the last row must equal the first; value,
// first and second derivative continuous across the end). Eigen's sparse LU solves for the
// second derivatives at the knots.
class CubicSpline {
 public:
  CubicSpline(std::vector<double> knots, Eigen::MatrixX3d values, bool periodic);
  // Natural: u clamped to the knots' range; periodic: u wrapped into it.
  CurvePoint at(double u) const;
  double rate(double u) const;  // |at(u).first| to rounding, at a third of the cost
  const std::vector<double>& knots() const { return knots_; }

 private:
  struct Piece {
    Eigen::Vector3d y0, y1, m0, m1;  // values and second derivatives at the piece's two knots
    double inverse_h, h2_6, h_6;     // 1/h, h^2/6 and h/6 for its width h
    Eigen::Vector3d d0, d1, d2;      // r' = d0 + b d1 + b^2 d2, b = (u - knot) / h
  };
  // u wrapped (periodic) or clamped into the knots' range; returns the index of its piece.
  size_t locate(double& u) const;
  std::vector<double> knots_;
  Eigen::MatrixX3d values_, second_;
  std::vector<Piece> pieces_;
  bool periodic_;
};

// s(u) = integral of |r'| from nodes.front(), tabulated at the nodes, and its inverse.
class ArcLengthTable {
 public:
  // `rate` defaults to |curve(u).first|.
  ArcLengthTable(Curve curve, std::vector<double> nodes, CurveRate rate = {});
  double length() const { return cumulative_.back(); }
  CurvePoint point_at(double s) const;  // r at u(s), s clamped to [0, length()]
  // Smallest |r'| at the quadrature points: 0 (or nearly) means a cusp, where u(s) is singular.
  double min_rate() const { return min_rate_; }

 private:
  double integral(double from, double to) const;
  Curve curve_;
  CurveRate rate_;
  std::vector<double> nodes_, cumulative_;
  std::vector<std::array<double, 2>> derivatives_;  // u'(s) and u''(s) at the nodes
  double min_rate_, max_rate_ = 0.0, max_curvature_term_ = 0.0;  // max_curvature_term_: max |r''|
};

// More chords than this within the sag of the nearest are not all refined (see above).
constexpr int kDistanceCandidates = 16;

class CurveDistance {
 public:
  // Samples the curve at `nodes` (for a closed curve the last node's point is the first's again,
  // so the chords close the lap).
  CurveDistance(Curve curve, std::vector<double> nodes);
  double operator()(const Eigen::Vector3d& p) const;

 private:
  // Chords [first, first + count) lie within the ball (center, radius): their endpoints do.
  struct Block {
    Eigen::Vector3d center;
    double radius;
    size_t first, count;
  };
  // The smallest |r(u) - p|^2 on the chord's arc [nodes_[i], nodes_[i + 1]].
  double nearest_on_arc(const Eigen::Vector3d& p, size_t i) const;

  Curve curve_;
  std::vector<double> nodes_;
  std::vector<Eigen::Vector3d> points_, tangents_;  // r and r' at the nodes
  std::vector<Eigen::Vector3d> chord_units_;       // unit direction of each chord (zero if it has no length)
  std::vector<double> chord_lengths_;
  std::vector<Block> blocks_;
  double sag_;  // bound on how far the curve strays from its chords (m)
};

// The curve r(u), u in [nodes.front(), nodes.back()], traversed at constant `speed` along its
// arc length from r(nodes.front()); closed: lap after lap, open: stopping at the end. Throws
// std::invalid_argument(cusp_message) if the curve stops anywhere (|r'| below 1e-3 of its mean).
std::unique_ptr<Path> make_arc_length_path(std::string kind, Curve curve, std::vector<double> table_nodes,
                                           std::vector<double> distance_nodes, bool closed, double speed,
                                           const char* cusp_message, CurveRate rate = {});

}  // namespace armsim::path_detail
