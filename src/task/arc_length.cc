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
  if (unknowns <= 0) return;  // two knots, natural: a straight segment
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

CurvePoint CubicSpline::at(double u) const {
  const double start = knots_.front(), end = knots_.back();
  if (periodic_) {
    u = start + std::fmod(u - start, end - start);
    if (u < start) u += end - start;
  }
  u = std::clamp(u, start, end);
  const size_t i = interval_of(knots_, u);
  const double h = knots_[i + 1] - knots_[i], a = (knots_[i + 1] - u) / h, b = (u - knots_[i]) / h;
  const Eigen::Vector3d y0 = values_.row(i).transpose(), y1 = values_.row(i + 1).transpose();
  const Eigen::Vector3d m0 = second_.row(i).transpose(), m1 = second_.row(i + 1).transpose();
  return {a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0),
          (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * (h / 6.0), a * m0 + b * m1};
}

// ---- arc length ------------------------------------------------------------------------------

ArcLengthTable::ArcLengthTable(Curve curve, std::vector<double> nodes)
    : curve_(std::move(curve)), nodes_(std::move(nodes)), min_rate_(std::numeric_limits<double>::infinity()) {
  require(nodes_.size() >= 2, "ArcLengthTable: at least two nodes");
  cumulative_.assign(nodes_.size(), 0.0);
  for (size_t i = 0; i + 1 < nodes_.size(); ++i) {
    cumulative_[i + 1] = cumulative_[i] + integral(nodes_[i], nodes_[i + 1]);
    const double mid = 0.5 * (nodes_[i] + nodes_[i + 1]), half = 0.5 * (nodes_[i + 1] - nodes_[i]);
    for (double x : kGaussNodes) min_rate_ = std::min(min_rate_, curve_(mid + half * x).first.norm());
    min_rate_ = std::min(min_rate_, curve_(nodes_[i]).first.norm());
  }
  min_rate_ = std::min(min_rate_, curve_(nodes_.back()).first.norm());
}

double ArcLengthTable::integral(double from, double to) const {
  const double mid = 0.5 * (from + to), half = 0.5 * (to - from);
  double sum = 0.0;
  for (size_t k = 0; k < kGaussNodes.size(); ++k) sum += kGaussWeights[k] * curve_(mid + half * kGaussNodes[k]).first.norm();
  return half * sum;
}

double ArcLengthTable::parameter_at(double s) const {
  s = std::clamp(s, 0.0, length());
  const size_t i = interval_of(cumulative_, s);
  double lo = nodes_[i], hi = nodes_[i + 1];
  const double s_lo = cumulative_[i], s_hi = cumulative_[i + 1];
  if (!(s_hi > s_lo)) return lo;
  double u = lo + (hi - lo) * (s - s_lo) / (s_hi - s_lo);  // the chord's guess
  // Newton on S(u) = s, kept within a bracket that shrinks on each step (S increases with u).
  for (int iteration = 0; iteration < 60; ++iteration) {
    const double residual = s_lo + integral(nodes_[i], u) - s;
    if (residual > 0.0) hi = u; else lo = u;
    if (std::abs(residual) <= 1e-15 * std::max(1.0, length())) break;
    const double rate = curve_(u).first.norm();
    double next = rate > 0.0 ? u - residual / rate : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == u) break;
    u = next;
  }
  return u;
}

// ---- distance ----------------------------------------------------------------------------------

CurveDistance::CurveDistance(Curve curve, std::vector<double> nodes) : curve_(std::move(curve)), nodes_(std::move(nodes)) {
  double max_second_derivative = 0.0, widest = 0.0;
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const CurvePoint c = curve_(nodes_[i]);
    points_.push_back(c.position);
    max_second_derivative = std::max(max_second_derivative, c.second.norm());
    if (i + 1 < nodes_.size()) {
      widest = std::max(widest, nodes_[i + 1] - nodes_[i]);
      max_second_derivative = std::max(max_second_derivative, curve_(0.5 * (nodes_[i] + nodes_[i + 1])).second.norm());
    }
  }
  // A chord strays at most h^2/8 max|r''| from its arc; twice that for |r''| between the samples.
  sag_ = 2.0 * widest * widest / 8.0 * max_second_derivative;
}

double CurveDistance::operator()(const Eigen::Vector3d& p) const {
  const size_t chords = points_.size() - 1;
  std::vector<std::pair<double, size_t>> near(chords);
  double nearest = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < chords; ++i) {
    const Eigen::Vector3d chord = points_[i + 1] - points_[i];
    const double length = chord.norm();
    const double d = length > 0.0 ? distance_to_segment(p, points_[i], chord / length, length) : (p - points_[i]).norm();
    near[i] = {d, i};
    nearest = std::min(nearest, d);
  }
  // The curve's nearest point lies on an arc whose chord is within 2 sags of the nearest chord.
  const auto last = std::partition(near.begin(), near.end(), [&](const auto& c) { return c.first <= nearest + 2.0 * sag_; });
  const size_t candidates = std::min<size_t>(static_cast<size_t>(last - near.begin()), kDistanceCandidates);
  std::partial_sort(near.begin(), near.begin() + candidates, last);
  const auto squared = [&](double u) { return (curve_(u).position - p).squaredNorm(); };
  double best = std::numeric_limits<double>::infinity();
  constexpr double kGolden = 0.6180339887498949;
  for (size_t c = 0; c < candidates; ++c) {
    double a = nodes_[near[c].second], b = nodes_[near[c].second + 1];
    best = std::min({best, squared(a), squared(b)});
    double x1 = b - kGolden * (b - a), x2 = a + kGolden * (b - a), f1 = squared(x1), f2 = squared(x2);
    // Golden section on |r(u) - p|^2, unimodal on one short arc; 80 steps shrink it by 1e-17.
    for (int step = 0; step < 80 && x1 < x2; ++step) {
      if (f1 < f2) {
        b = x2, x2 = x1, f2 = f1, x1 = b - kGolden * (b - a), f1 = squared(x1);
      } else {
        a = x1, x1 = x2, f1 = f2, x2 = a + kGolden * (b - a), f2 = squared(x2);
      }
    }
    best = std::min({best, f1, f2});
  }
  // (Chords are no bound: on the inside of a bend they are nearer than the curve.)
  return std::sqrt(best);
}

// ---- constant speed along the arc length ------------------------------------------------------

namespace {

class ArcLengthPath final : public Path {
 public:
  ArcLengthPath(std::string kind, Curve curve, std::vector<double> table_nodes, std::vector<double> distance_nodes,
                bool closed, double speed, const char* cusp_message)
      : kind_(std::move(kind)),
        curve_(curve),
        table_(curve, table_nodes),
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
    const CurvePoint c = curve_(table_.parameter_at(s));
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
                                           const char* cusp_message) {
  return std::make_unique<ArcLengthPath>(std::move(kind), std::move(curve), std::move(table_nodes),
                                         std::move(distance_nodes), closed, speed, cusp_message);
}

}  // namespace armsim::path_detail
