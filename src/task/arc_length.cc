#include <armsim/task/arc_length.h>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <armsim/task/path_geometry.h>

namespace armsim::path_detail {
namespace {

// 5-point Gauss-Legendre on [-1, 1]: exact for polynomials of degree 9.
constexpr std::array<double, 5> kGaussNodes{-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                            0.9061798459386640};
constexpr std::array<double, 5> kGaussWeights{0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                              0.4786286704993665, 0.2369268850561891};

// Index i of the interval [nodes[i], nodes[i + 1]] holding x (clamped to the first and last).
size_t interval_of(const std::vector<double>& nodes, double x) {
  const auto above = std::upper_bound(nodes.begin(), nodes.end(), x);
  const size_t i = above == nodes.begin() ? 0 : static_cast<size_t>(above - nodes.begin()) - 1;
  return std::min(i, nodes.size() - 2);
}

}  // namespace

std::vector<double> uniform_nodes(double end, int count) {
  std::vector<double> nodes(count + 1);
  for (int i = 0; i <= count; ++i) nodes[i] = end * i / count;
  nodes[count] = end;
  return nodes;
}

std::vector<double> subdivided(const std::vector<double>& knots, int parts) {
  std::vector<double> nodes;
  nodes.reserve((knots.size() - 1) * parts + 1);
  for (size_t i = 0; i + 1 < knots.size(); ++i)
    for (int k = 0; k < parts; ++k) nodes.push_back(knots[i] + (knots[i + 1] - knots[i]) * k / parts);
  nodes.push_back(knots.back());
  return nodes;
}

// ---- cubic spline ------------------------------------------------------------------------------

CubicSpline::CubicSpline(std::vector<double> knots, Eigen::MatrixX3d values, bool periodic)
    : knots_(std::move(knots)), values_(std::move(values)), periodic_(periodic) {
  const int n = static_cast<int>(knots_.size());
  require(n >= (periodic ? 3 : 2) && values_.rows() == n, "CubicSpline: too few knots or values per knot");
  for (int i = 0; i + 1 < n; ++i) require(knots_[i + 1] > knots_[i], "CubicSpline: knots must increase strictly");
  require(!periodic || values_.row(n - 1) == values_.row(0), "CubicSpline: a periodic spline must end where it starts");
  second_ = Eigen::MatrixX3d::Zero(n, 3);
  // Continuity of the first derivative at knot i:
  //   h[i-1] M[i-1] + 2 (h[i-1] + h[i]) M[i] + h[i] M[i+1] = 6 (slope[i] - slope[i-1]),
  // unknowns M (second derivatives) at the interior knots (natural: M = 0 at the ends) or at
  // knots 0 .. n-2 with the neighbours taken cyclically (periodic: M[n-1] = M[0]).
  const int first = periodic ? 0 : 1, last = n - 2, unknowns = last - first + 1;
  if (unknowns > 0) {  // else two knots, natural: a straight segment
    const auto h = [&](int i) { return knots_[i + 1] - knots_[i]; };
    const auto slope = [&](int i) -> Eigen::RowVector3d { return (values_.row(i + 1) - values_.row(i)) / h(i); };
    std::vector<Eigen::Triplet<double>> entries;
    Eigen::MatrixX3d rhs(unknowns, 3);
    for (int i = first; i <= last; ++i) {
      const int row = i - first;
      const int before = i > 0 ? i - 1 : n - 2;  // the interval ending at knot i (cyclic for i = 0)
      entries.emplace_back(row, row, 2.0 * (h(before) + h(i)));
      if (periodic) {
        entries.emplace_back(row, before, h(before));
        entries.emplace_back(row, i + 1 < n - 1 ? i + 1 : 0, h(i));
      } else {  // the end knots' M are 0: their terms drop out
        if (i - 1 >= first) entries.emplace_back(row, i - 1 - first, h(before));
        if (i + 1 <= last) entries.emplace_back(row, i + 1 - first, h(i));
      }
      rhs.row(row) = 6.0 * (slope(i) - slope(before));
    }
    Eigen::SparseMatrix<double> system(unknowns, unknowns);
    system.setFromTriplets(entries.begin(), entries.end());  // sums the duplicates of a 2-unknown cycle
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(system);
    require(lu.info() == Eigen::Success, "CubicSpline: singular system (knots too close)");
    const Eigen::MatrixX3d solved = lu.solve(rhs);
    second_.middleRows(first, unknowns) = solved;
    if (periodic) second_.row(n - 1) = second_.row(0);
  }
  // Each piece's data side by side, divisions done: at() runs several times per sample.
  for (int i = 0; i + 1 < n; ++i) {
    const double h = knots_[i + 1] - knots_[i];
    Piece piece{values_.row(i).transpose(), values_.row(i + 1).transpose(), second_.row(i).transpose(),
                second_.row(i + 1).transpose(), 1.0 / h, h * h / 6.0, h / 6.0, {}, {}, {}};
    // r' as a quadratic in b = (u - knot) / h (a = 1 - b in at()'s form).
    piece.d0 = (piece.y1 - piece.y0) / h - (2.0 * piece.m0 + piece.m1) * (h / 6.0);
    piece.d1 = piece.m0 * h;
    piece.d2 = (piece.m1 - piece.m0) * (h / 2.0);
    pieces_.push_back(piece);
  }
}

size_t CubicSpline::locate(double& u) const {
  const double start = knots_.front(), end = knots_.back();
  if (periodic_ && !(u >= start && u < end)) {
    u = start + std::fmod(u - start, end - start);
    if (u < start) u += end - start;
  }
  u = std::clamp(u, start, end);
  return interval_of(knots_, u);
}

CurvePoint CubicSpline::at(double u) const {
  const size_t i = locate(u);
  const Piece& piece = pieces_[i];
  const double a = (knots_[i + 1] - u) * piece.inverse_h, b = (u - knots_[i]) * piece.inverse_h;
  return {a * piece.y0 + b * piece.y1 + ((a * a * a - a) * piece.m0 + (b * b * b - b) * piece.m1) * piece.h2_6,
          (piece.y1 - piece.y0) * piece.inverse_h + ((1.0 - 3.0 * a * a) * piece.m0 + (3.0 * b * b - 1.0) * piece.m1) * piece.h_6,
          a * piece.m0 + b * piece.m1};
}

double CubicSpline::rate(double u) const {
  const size_t i = locate(u);
  const Piece& piece = pieces_[i];
  const double b = (u - knots_[i]) * piece.inverse_h;
  return (piece.d0 + b * (piece.d1 + b * piece.d2)).norm();
}

// ---- arc length ------------------------------------------------------------------------------

ArcLengthTable::ArcLengthTable(Curve curve, std::vector<double> nodes, CurveRate rate)
    : curve_(std::move(curve)),
      rate_(rate ? std::move(rate) : CurveRate([curve = curve_](double u) { return curve(u).first.norm(); })),
      nodes_(std::move(nodes)),
      min_rate_(std::numeric_limits<double>::infinity()) {
  require(nodes_.size() >= 2, "ArcLengthTable: at least two nodes");
  cumulative_.assign(nodes_.size(), 0.0);
  // Visits a point: the extremes of |r'| and |r''|, and u'(s) = 1/|r'|, u''(s) = -(r'.r'')/|r'|^4 there.
  const auto visit = [&](double u) {
    const CurvePoint c = curve_(u);
    const double rate = c.first.norm();
    min_rate_ = std::min(min_rate_, rate);
    max_rate_ = std::max(max_rate_, rate);
    max_curvature_term_ = std::max(max_curvature_term_, c.second.norm());
    if (!(rate > 0.0)) return std::array<double, 2>{0.0, 0.0};  // a cusp: make_arc_length_path refuses the curve
    return std::array<double, 2>{1.0 / rate, -c.first.dot(c.second) / (rate * rate * rate * rate)};
  };
  for (size_t i = 0; i + 1 < nodes_.size(); ++i) {
    cumulative_[i + 1] = cumulative_[i] + integral(nodes_[i], nodes_[i + 1]);
    const double mid = 0.5 * (nodes_[i] + nodes_[i + 1]), half = 0.5 * (nodes_[i + 1] - nodes_[i]);
    for (double x : kGaussNodes) visit(mid + half * x);
    derivatives_.push_back(visit(nodes_[i]));
  }
  derivatives_.push_back(visit(nodes_.back()));
}

double ArcLengthTable::integral(double from, double to) const {
  const double mid = 0.5 * (from + to), half = 0.5 * (to - from);
  double sum = 0.0;
  for (size_t k = 0; k < kGaussNodes.size(); ++k) sum += kGaussWeights[k] * rate_(mid + half * kGaussNodes[k]);
  return half * sum;
}

CurvePoint ArcLengthTable::point_at(double s) const {
  s = std::clamp(s, 0.0, length());
  const size_t i = interval_of(cumulative_, s);
  double lo = nodes_[i], hi = nodes_[i + 1];
  const double s_lo = cumulative_[i], s_hi = cumulative_[i + 1], width = s_hi - s_lo;
  if (!(width > 0.0)) return curve_(lo);
  // Quintic Hermite guess of u(s) on the interval from u, u' and u'' at both ends (error ~ width^6).
  const double x = (s - s_lo) / width, x2 = x * x, x3 = x2 * x, x4 = x3 * x, x5 = x4 * x;
  const auto& [d0, dd0] = derivatives_[i];
  const auto& [d1, dd1] = derivatives_[i + 1];
  double u = (1 - 10 * x3 + 15 * x4 - 6 * x5) * lo + (10 * x3 - 15 * x4 + 6 * x5) * hi +
             width * ((x - 6 * x3 + 8 * x4 - 3 * x5) * d0 + (-4 * x3 + 7 * x4 - 3 * x5) * d1) +
             width * width * (0.5 * (x2 - 3 * x3 + 3 * x4 - x5) * dd0 + 0.5 * (x3 - 2 * x4 + x5) * dd1);
  u = std::clamp(u, lo, hi);
  const double tolerance = 1e-15 * std::max(1.0, length());
  // Newton on S(u) = s: the error after a step is at most |S''|/(2|S'|) e^2 with |S''| <= |r''|
  // and e <= |residual|/min|S'| (times 4 for the sampled extremes).
  const double quadratic = 4.0 * max_rate_ * max_curvature_term_ / (2.0 * min_rate_ * min_rate_ * min_rate_);
  // Kept within a bracket that shrinks on each step (S increases with u).
  for (int iteration = 0; iteration < 60; ++iteration) {
    const double residual = s_lo + integral(nodes_[i], u) - s;
    if (residual > 0.0) hi = u; else lo = u;
    if (std::abs(residual) <= tolerance) break;
    const CurvePoint c = curve_(u);
    const double rate = c.first.norm();
    const double step = rate > 0.0 ? -residual / rate : 0.0;
    double next = u + step;
    const bool inside = rate > 0.0 && next > lo && next < hi;
    // A step that the bound puts within tolerance is taken without evaluating S or r again: r at
    // u + step by Taylor from u, exact to |r'''| step^3 / 6 (position) and |r'''| step (r'').
    if (inside && quadratic * residual * residual <= tolerance)
      return {c.position + step * (c.first + 0.5 * step * c.second), c.first + step * c.second, c.second};
    if (!inside) next = 0.5 * (lo + hi);
    if (next == u) break;
    u = next;
  }
  return curve_(u);
}

// ---- distance ----------------------------------------------------------------------------------

namespace {
constexpr size_t kChordsPerBlock = 16;
}

CurveDistance::CurveDistance(Curve curve, std::vector<double> nodes) : curve_(std::move(curve)), nodes_(std::move(nodes)) {
  double max_second_derivative = 0.0, widest = 0.0;
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const CurvePoint c = curve_(nodes_[i]);
    points_.push_back(c.position);
    tangents_.push_back(c.first);
    max_second_derivative = std::max(max_second_derivative, c.second.norm());
    if (i + 1 < nodes_.size()) {
      widest = std::max(widest, nodes_[i + 1] - nodes_[i]);
      max_second_derivative = std::max(max_second_derivative, curve_(0.5 * (nodes_[i] + nodes_[i + 1])).second.norm());
    }
  }
  // A chord strays at most h^2/8 max|r''| from its arc; twice that for |r''| between the samples.
  sag_ = 2.0 * widest * widest / 8.0 * max_second_derivative;
  const size_t chords = points_.size() - 1;
  for (size_t i = 0; i < chords; ++i) {
    const Eigen::Vector3d chord = points_[i + 1] - points_[i];
    const double length = chord.norm();
    chord_lengths_.push_back(length);
    chord_units_.push_back(length > 0.0 ? Eigen::Vector3d(chord / length) : Eigen::Vector3d::Zero());
  }
  for (size_t first = 0; first < chords; first += kChordsPerBlock) {
    const size_t count = std::min(kChordsPerBlock, chords - first);
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    for (size_t k = first; k <= first + count; ++k) center += points_[k];
    center /= static_cast<double>(count + 1);
    double radius = 0.0;
    for (size_t k = first; k <= first + count; ++k) radius = std::max(radius, (points_[k] - center).norm());
    blocks_.push_back({center, radius, first, count});
  }
}

double CurveDistance::nearest_on_arc(const Eigen::Vector3d& p, size_t i) const {
  const double a = nodes_[i], b = nodes_[i + 1];
  const Eigen::Vector3d da = points_[i] - p, db = points_[i + 1] - p;
  double best = std::min(da.squaredNorm(), db.squaredNorm());
  // g(u) = (r - p) . r' is half the derivative of |r - p|^2: an interior minimum of the (short,
  // unimodal) arc needs g < 0 at its start and g > 0 at its end; otherwise an end is nearest.
  const double ga = da.dot(tangents_[i]), gb = db.dot(tangents_[i + 1]);
  if (!(ga < 0.0 && gb > 0.0)) return best;
  double lo = a, hi = b, u = a + (b - a) * ga / (ga - gb), step = b - a;
  for (int iteration = 0; iteration < 60; ++iteration) {
    const CurvePoint c = curve_(u);
    const Eigen::Vector3d d = c.position - p;
    best = std::min(best, d.squaredNorm());
    const double g = d.dot(c.first);
    // Converged when the last step was tiny: |r(u) - p| is then within |r'| step of the minimum
    // (~1e-13 m at the kinds' densities), or far closer where p is off the curve.
    if (g == 0.0 || std::abs(step) <= 1e-10 * (b - a)) break;
    if (g < 0.0) lo = u; else hi = u;
    const double slope = c.first.squaredNorm() + d.dot(c.second);
    double next = slope > 0.0 ? u - g / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == u) break;
    step = next - u;
    u = next;
  }
  return best;
}

double CurveDistance::operator()(const Eigen::Vector3d& p) const {
  // The kDistanceCandidates nearest chords seen, ascending by (squared distance, index).
  std::array<std::pair<double, size_t>, kDistanceCandidates> near;
  size_t held = 0;
  double nearest = std::numeric_limits<double>::infinity();  // squared
  const auto scan = [&](const Block& block) {
    for (size_t i = block.first; i < block.first + block.count; ++i) {
      const Eigen::Vector3d offset = p - points_[i];
      const double along = std::clamp(offset.dot(chord_units_[i]), 0.0, chord_lengths_[i]);
      const double d = (offset - along * chord_units_[i]).squaredNorm();
      nearest = std::min(nearest, d);
      const std::pair<double, size_t> entry{d, i};
      if (held == near.size() && !(entry < near.back())) continue;
      size_t at = held < near.size() ? held++ : near.size() - 1;
      for (; at > 0 && entry < near[at - 1]; --at) near[at] = near[at - 1];
      near[at] = entry;
    }
  };
  // The curve's nearest point lies on an arc whose chord is within 2 sags of the nearest chord,
  // and a block's chords are no nearer than |p - center| - radius. The block whose center is
  // nearest goes first, so that `nearest` then excludes most others.
  size_t first = 0;
  double first_squared = (p - blocks_[0].center).squaredNorm();
  for (size_t b = 1; b < blocks_.size(); ++b)
    if (const double d = (p - blocks_[b].center).squaredNorm(); d < first_squared) first = b, first_squared = d;
  scan(blocks_[first]);
  const double reach = std::sqrt(nearest) + 2.0 * sag_;
  for (size_t b = 0; b < blocks_.size(); ++b) {
    const double within = reach + blocks_[b].radius;
    if (b != first && (p - blocks_[b].center).squaredNorm() <= within * within) scan(blocks_[b]);
  }
  const double limit = std::sqrt(nearest) + 2.0 * sag_, limit_squared = limit * limit;
  double best = std::numeric_limits<double>::infinity();
  for (size_t c = 0; c < held && near[c].first <= limit_squared; ++c) best = std::min(best, nearest_on_arc(p, near[c].second));
  // (Chords are no bound: on the inside of a bend they are nearer than the curve.)
  return std::sqrt(best);
}

// ---- constant speed along the arc length ------------------------------------------------------

namespace {

class ArcLengthPath final : public Path {
 public:
  ArcLengthPath(std::string kind, Curve curve, std::vector<double> table_nodes, std::vector<double> distance_nodes,
                bool closed, double speed, const char* cusp_message, CurveRate rate)
      : kind_(std::move(kind)),
        curve_(curve),
        table_(curve, table_nodes, std::move(rate)),
        distance_(curve, std::move(distance_nodes)),
        closed_(closed),
        speed_(speed) {
    require_positive(speed, ("make_" + kind_ + ": speed must be a finite value > 0").c_str());
    const double mean_rate = table_.length() / (table_nodes.back() - table_nodes.front());
    require(std::isfinite(table_.length()) && table_.length() > 0.0 && table_.min_rate() >= 1e-3 * mean_rate,
            cusp_message);
    start_ = curve_(table_nodes.front()).position;
    end_ = curve_(table_nodes.back()).position;
  }

  PathSample sample(double t) const override {
    if (t < 0.0) return {start_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const double lap_time = table_.length() / speed_;
    if (!closed_ && t >= lap_time) return {end_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const double s = speed_ * (closed_ ? time_in_lap(t, lap_time) : t);
    const CurvePoint c = table_.point_at(s);
    // u(s): u' = 1/|r'|, u'' = -(r' . r'')/|r'|^4; then d/dt = speed d/ds.
    const double rate = c.first.norm();
    const double du = 1.0 / rate, ddu = -c.first.dot(c.second) * du * du * du * du;
    return {c.position, speed_ * du * c.first, speed_ * speed_ * (du * du * c.second + ddu * c.first)};
  }

  double distance(const Eigen::Vector3d& p) const override { return distance_(p); }
  double length() const override { return table_.length(); }
  double speed() const override { return speed_; }
  std::string kind() const override { return kind_; }
  bool closed() const override { return closed_; }

 private:
  std::string kind_;
  Curve curve_;
  ArcLengthTable table_;
  CurveDistance distance_;
  bool closed_;
  double speed_;
  Eigen::Vector3d start_, end_;
};

}  // namespace

std::unique_ptr<Path> make_arc_length_path(std::string kind, Curve curve, std::vector<double> table_nodes,
                                           std::vector<double> distance_nodes, bool closed, double speed,
                                           const char* cusp_message, CurveRate rate) {
  return std::make_unique<ArcLengthPath>(std::move(kind), std::move(curve), std::move(table_nodes),
                                         std::move(distance_nodes), closed, speed, cusp_message, std::move(rate));
}

}  // namespace armsim::path_detail
