#include <armsim/optim/dense_qp.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace armsim {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A new normal whose part outside the active normals' span is below this share of its length
// is taken as dependent on them (parallel or redundant rows).
constexpr double kDependence = 1e-12;
// H whose Cholesky pivots spread more than this (condition number above ~1e12) is not convex
// for our purposes: a singular H factorises with pivots of rounding size, and steps would be noise.
constexpr double kPivotRatio = 1e-6;

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("DenseQpSolver::solve: " + what);
}

std::string size_text(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

void check_size(const char* field, Eigen::Index size, int expected) {
  if (size != expected)
    invalid(std::string(field) + " has " + std::to_string(size) + " entries, the solver's size is " +
            std::to_string(expected));
}

void check_sides(const char* lower_field, const Eigen::VectorXd& lower, const char* upper_field,
                 const Eigen::VectorXd& upper) {
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    const double lo = lower(i), hi = upper(i);
    if (lo <= hi && lo != kInfinity && hi != -kInfinity) continue;  // also false on NaN
    const std::string at = "(" + std::to_string(i) + ")";
    if (std::isnan(lo)) invalid(lower_field + at + " is NaN");
    if (std::isnan(hi)) invalid(upper_field + at + " is NaN");
    if (lo == kInfinity) invalid(lower_field + at + " is +infinity");
    if (hi == -kInfinity) invalid(upper_field + at + " is -infinity");
    invalid(lower_field + at + " = " + std::to_string(lo) + " exceeds " + upper_field + at + " = " +
            std::to_string(hi));
  }
}

// Rotates columns a and b of M by (c, s): a <- c a + s b, b <- -s a + c b.
void rotate_columns(Eigen::MatrixXd& M, Eigen::Index a, Eigen::Index b, double c, double s) {
  double* ca = M.col(a).data();
  double* cb = M.col(b).data();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    const double va = ca[i], vb = cb[i];
    ca[i] = c * va + s * vb;
    cb[i] = c * vb - s * va;
  }
}

}  // namespace

DenseQp::DenseQp(int n, int m)
    : H(Eigen::MatrixXd::Identity(n, n)),
      g(Eigen::VectorXd::Zero(n)),
      lower(Eigen::VectorXd::Constant(n, -kInfinity)),
      upper(Eigen::VectorXd::Constant(n, kInfinity)),
      A(Eigen::MatrixXd::Zero(m, n)),
      constraint_lower(Eigen::VectorXd::Constant(m, -kInfinity)),
      constraint_upper(Eigen::VectorXd::Constant(m, kInfinity)) {}

const char* to_string(QpStatus status) {
  switch (status) {
    case QpStatus::kSolved: return "solved";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kIterationLimit: return "iteration limit";
    case QpStatus::kNotConvex: return "not convex";
  }
  return "unknown";
}

DenseQpSolver::DenseQpSolver(int variables, int constraints, const QpSettings& settings)
    : n_(variables), m_(constraints), settings_(settings) {
  if (variables < 0 || constraints < 0)
    throw std::invalid_argument("DenseQpSolver: variables (" + std::to_string(variables) + ") and constraints (" +
                                std::to_string(constraints) + ") must not be negative");
  if (settings.max_iterations < 0)
    throw std::invalid_argument("DenseQpSolver: max_iterations must not be negative");
  if (!(settings.tolerance > 0) || !std::isfinite(settings.tolerance))
    throw std::invalid_argument("DenseQpSolver: tolerance must be positive and finite");
  bound_multipliers_.setZero(n_);
  constraint_multipliers_.setZero(m_);
  cholesky_.resize(n_, n_);
  J_.resize(n_, n_);
  R_.setZero(n_, n_);
  for (Eigen::VectorXd* v : {&x_, &d_, &z_, &r_, &u_, &y_}) v->setZero(n_);
  row_norm_.setZero(m_);
  Ax_.setZero(m_);
  active_.assign(n_, 0);
  active_side_.assign(n_, 0);
  is_equality_.assign(n_, 0);
  side_of_.assign(n_ + m_, 0);
  previous_.reserve(n_);
  previous_side_.reserve(n_);
}

void DenseQpSolver::reset() {
  previous_.clear();
  previous_side_.clear();
}

void DenseQpSolver::check(const DenseQp& qp) const {
  if (qp.H.rows() != n_ || qp.H.cols() != n_)
    invalid("H is " + size_text(qp.H.rows(), qp.H.cols()) + ", the solver's size is " + size_text(n_, n_));
  if (qp.A.rows() != m_ || qp.A.cols() != n_)
    invalid("A is " + size_text(qp.A.rows(), qp.A.cols()) + ", the solver's size is " + size_text(m_, n_));
  check_size("g", qp.g.size(), n_);
  check_size("lower", qp.lower.size(), n_);
  check_size("upper", qp.upper.size(), n_);
  check_size("constraint_lower", qp.constraint_lower.size(), m_);
  check_size("constraint_upper", qp.constraint_upper.size(), m_);
  if (!qp.H.allFinite()) invalid("H has a non-finite entry");
  if (!qp.g.allFinite()) invalid("g has a non-finite entry");
  if (!qp.A.allFinite()) invalid("A has a non-finite entry");
  const double scale = n_ > 0 ? qp.H.cwiseAbs().maxCoeff() : 0.0;
  for (int j = 0; j < n_; ++j)
    for (int i = j + 1; i < n_; ++i)
      if (std::abs(qp.H(i, j) - qp.H(j, i)) > 1e-12 * scale)
        invalid("H is not symmetric (H(" + std::to_string(i) + ", " + std::to_string(j) + ") != H(" +
                std::to_string(j) + ", " + std::to_string(i) + "))");
  check_sides("lower", qp.lower, "upper", qp.upper);
  check_sides("constraint_lower", qp.constraint_lower, "constraint_upper", qp.constraint_upper);
}

double DenseQpSolver::row_dot(const DenseQp& qp, int k, const Eigen::VectorXd& v) const {
  return k < n_ ? v(k) : qp.A.row(k - n_).dot(v);
}

double DenseQpSolver::bound_of(const DenseQp& qp, int k, int side) const {
  if (k < n_) return side > 0 ? qp.upper(k) : qp.lower(k);
  return side > 0 ? qp.constraint_upper(k - n_) : qp.constraint_lower(k - n_);
}

// The normal of side +1 (a'x <= upper) is -a, of side -1 (a'x >= lower) +a: n'x >= b either way.
void DenseQpSolver::set_direction(const DenseQp& qp, int k, int side) {
  if (k < n_)
    d_ = J_.row(k).transpose();
  else
    d_.noalias() = J_.transpose() * qp.A.row(k - n_).transpose();
  if (side > 0) d_ = -d_;
}

bool DenseQpSolver::add_to_active_set(double dependence_tolerance) {
  const double length = d_.norm();
  for (int j = n_ - 1; j > q_; --j) {
    if (d_(j) == 0) continue;
    const double h = std::hypot(d_(j - 1), d_(j));
    const double c = d_(j - 1) / h, s = d_(j) / h;
    d_(j - 1) = h;
    d_(j) = 0;
    rotate_columns(J_, j - 1, j, c, s);
  }
  if (q_ >= n_ || std::abs(d_(q_)) <= dependence_tolerance * length) return false;
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
  ++q_;
  return true;
}

void DenseQpSolver::drop_from_active_set(int position) {
  side_of_[active_[position]] = 0;
  for (int i = position; i + 1 < q_; ++i) {
    R_.col(i).head(i + 2) = R_.col(i + 1).head(i + 2);
    active_[i] = active_[i + 1];
    active_side_[i] = active_side_[i + 1];
    is_equality_[i] = is_equality_[i + 1];
    u_(i) = u_(i + 1);
  }
  --q_;
  // R is now upper Hessenberg from column `position` on: rotate its rows (and J's columns) back.
  for (int j = position; j < q_; ++j) {
    const double a = R_(j, j), b = R_(j + 1, j);
    if (b == 0) continue;
    const double h = std::hypot(a, b);
    const double c = a / h, s = b / h;
    R_(j, j) = h;
    R_(j + 1, j) = 0;
    for (int col = j + 1; col < q_; ++col) {
      const double top = R_(j, col), bottom = R_(j + 1, col);
      R_(j, col) = c * top + s * bottom;
      R_(j + 1, col) = c * bottom - s * top;
    }
    rotate_columns(J_, j, j + 1, c, s);
  }
}

// With x = J y: the active rows fix y1 = R^-T b, the objective gives y2 = -J2' g, and the
// multipliers of H x + g = N u are u = R^-1 (y1 + J1' g).
void DenseQpSolver::equality_constrained_point(const DenseQp& qp) {
  z_.noalias() = J_.transpose() * qp.g;
  for (int i = 0; i < q_; ++i) y_(i) = -active_side_[i] * bound_of(qp, active_[i], active_side_[i]);
  auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
  R.transpose().solveInPlace(y_.head(q_));
  y_.tail(n_ - q_) = -z_.tail(n_ - q_);
  x_.noalias() = J_ * y_;
  u_.head(q_) = y_.head(q_) + z_.head(q_);
  R.solveInPlace(u_.head(q_));
}

QpResult DenseQpSolver::finish(const DenseQp& qp, QpStatus status, Eigen::VectorXd& x) {
  QpResult result;
  result.status = status;
  bound_multipliers_.setZero();
  constraint_multipliers_.setZero();
  previous_.clear();
  previous_side_.clear();
  if (status == QpStatus::kNotConvex) return result;
  if (status == QpStatus::kSolved)  // x_ and u_ are the active set's (solve): rounding's signs clipped
    for (int i = 0; i < q_; ++i)
      if (!is_equality_[i]) u_(i) = std::max(u_(i), 0.0);
  if (status != QpStatus::kInfeasible) {
    for (int i = 0; i < q_; ++i) {
      const int k = active_[i];
      const double multiplier = active_side_[i] * u_(i);
      if (k < n_)
        bound_multipliers_(k) = multiplier;
      else
        constraint_multipliers_(k - n_) = multiplier;
      previous_.push_back(k);
      previous_side_.push_back(active_side_[i]);
    }
  }
  x = x_;
  z_.noalias() = qp.H * x_;
  result.objective = 0.5 * x_.dot(z_) + qp.g.dot(x_);
  return result;
}

QpResult DenseQpSolver::solve(const DenseQp& qp, Eigen::VectorXd& x) {
  check(qp);
  if (x.size() != n_) x.resize(n_);
  QpResult counts;
  QpStatus status = start(qp, counts);
  int p = -1, side = 0;
  for (int stepped = counts.iterations;;) {
    while (status == QpStatus::kSolved && most_violated(qp, p, side)) status = add_constraint(qp, p, side, counts);
    if (status != QpStatus::kSolved || counts.iterations == stepped) break;  // start's x_ is the active set's
    // The point returned is recomputed from the active set, without the steps' rounding: the
    // search goes on from it should it violate what the iterate did not.
    stepped = counts.iterations;
    equality_constrained_point(qp);
    if (!most_violated(qp, p, side)) break;
  }
  // The guard: kSolved only for an x that meets every bound and row, active or not.
  if (status == QpStatus::kSolved && !primal_feasible(qp)) status = QpStatus::kIterationLimit;
  QpResult result = finish(qp, status, x);
  result.iterations = counts.iterations;
  result.warm_start_constraints = counts.warm_start_constraints;
  return result;
}

QpStatus DenseQpSolver::start(const DenseQp& qp, QpResult& counts) {
  cholesky_.triangularView<Eigen::Lower>() = qp.H;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(cholesky_);  // in place: no allocation
  if (n_ > 0) {
    const auto pivots = cholesky_.diagonal();
    if (llt.info() != Eigen::Success || !(pivots.minCoeff() > kPivotRatio * pivots.maxCoeff()))
      return QpStatus::kNotConvex;
  }
  J_.setIdentity();
  cholesky_.triangularView<Eigen::Lower>().transpose().solveInPlace(J_);  // J = L^-T
  q_ = 0;
  std::fill(side_of_.begin(), side_of_.end(), 0);
  for (int j = 0; j < m_; ++j) {
    row_norm_(j) = qp.A.row(j).norm();
    // A zero row holds 0 between its sides, or nothing does.
    if (row_norm_(j) == 0 &&
        (qp.constraint_lower(j) > settings_.tolerance || qp.constraint_upper(j) < -settings_.tolerance)) {
      x_.setZero();
      return QpStatus::kInfeasible;
    }
  }
  if (settings_.warm_start) {
    for (std::size_t i = 0; i < previous_.size(); ++i) {
      const int k = previous_[i], side = previous_side_[i];
      if (!std::isfinite(bound_of(qp, k, side)) || (k >= n_ && row_norm_(k - n_) == 0)) continue;
      set_direction(qp, k, side);
      if (!add_to_active_set(kDependence)) continue;
      activate(qp, k, side);
      ++counts.warm_start_constraints;
    }
  }
  // The minimum on the (re-added) active set, dropping constraints whose multipliers say the
  // point would leave them, until every inequality's multiplier is >= 0.
  for (;;) {
    equality_constrained_point(qp);
    int most_negative = -1;
    for (int i = 0; i < q_; ++i)
      if (!is_equality_[i] && u_(i) < 0 && (most_negative < 0 || u_(i) < u_(most_negative))) most_negative = i;
    if (most_negative < 0) return QpStatus::kSolved;
    drop_from_active_set(most_negative);
    ++counts.iterations;
  }
}

void DenseQpSolver::activate(const DenseQp& qp, int k, int side) {
  const int i = q_ - 1;
  active_[i] = k;
  active_side_[i] = side;
  is_equality_[i] = k < n_ ? qp.lower(k) == qp.upper(k) : qp.constraint_lower(k - n_) == qp.constraint_upper(k - n_);
  side_of_[k] = side;
}

// How far `value` (of constraint k, normal length `norm`) lies beyond a side, relative to the
// normal's length; `side` the side beyond which by more than the tolerance, else 0.
double DenseQpSolver::violation(const DenseQp& qp, int k, double value, double norm, int& side) const {
  const double tolerance = settings_.tolerance;
  const double lo = k < n_ ? qp.lower(k) : qp.constraint_lower(k - n_);
  const double hi = k < n_ ? qp.upper(k) : qp.constraint_upper(k - n_);
  const double above = (value - hi) / norm, below = (lo - value) / norm;
  side = 0;
  if (above > tolerance * (1 + std::abs(hi) / norm)) {
    side = 1;
    return above;
  }
  if (below > tolerance * (1 + std::abs(lo) / norm)) side = -1;
  return below;
}

// The bounds and rows most_violated skips as active, at x_ (Ax_ its own): with its pass, every one.
bool DenseQpSolver::primal_feasible(const DenseQp& qp) const {
  int side = 0;
  for (int k = 0; k < n_ + m_ && side == 0; ++k) {
    if (side_of_[k] == 0) continue;  // most_violated has just passed these at x_
    if (k < n_)
      violation(qp, k, x_(k), 1.0, side);
    else if (row_norm_(k - n_) > 0)
      violation(qp, k, Ax_(k - n_), row_norm_(k - n_), side);
  }
  return side == 0;
}

bool DenseQpSolver::most_violated(const DenseQp& qp, int& p, int& p_side) {
  Ax_.noalias() = qp.A * x_;
  p = -1;
  double worst = 0;  // violation relative to the normal's length
  auto consider = [&](int k, double value, double norm) {
    int side = 0;
    const double excess = violation(qp, k, value, norm, side);
    if (side != 0 && excess > worst) {
      worst = excess;
      p = k;
      p_side = side;
    }
  };
  for (int k = 0; k < n_; ++k)
    if (side_of_[k] == 0) consider(k, x_(k), 1.0);
  for (int j = 0; j < m_; ++j)
    if (side_of_[n_ + j] == 0 && row_norm_(j) > 0) consider(n_ + j, Ax_(j), row_norm_(j));
  return p >= 0;
}

// Steps towards p: a partial one drops a constraint whose multiplier reaches 0, the full one
// makes p active (kSolved: go on).
QpStatus DenseQpSolver::add_constraint(const DenseQp& qp, int p, int p_side, QpResult& counts) {
  const int max_iterations = settings_.max_iterations > 0 ? settings_.max_iterations : 5 * (n_ + m_) + 10;
  const double bound = bound_of(qp, p, p_side);
  double multiplier_p = 0;
  for (;;) {
    if (counts.iterations >= max_iterations) return QpStatus::kIterationLimit;
    set_direction(qp, p, p_side);
    const int free = n_ - q_;
    const double free_part = d_.tail(free).squaredNorm();
    const bool dependent = free_part <= kDependence * kDependence * d_.squaredNorm();
    if (!dependent) z_.noalias() = J_.rightCols(free) * d_.tail(free);  // the primal step
    r_.head(q_) = d_.head(q_);                                          // the dual step
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r_.head(q_));
    double partial = kInfinity;
    int drop = -1;
    for (int i = 0; i < q_; ++i)
      if (!is_equality_[i] && r_(i) > 0 && u_(i) / r_(i) < partial) {
        partial = u_(i) / r_(i);
        drop = i;
      }
    if (drop < 0 && dependent) return QpStatus::kInfeasible;
    const double slack = -p_side * (row_dot(qp, p, x_) - bound);  // < 0: violated
    const double full = dependent ? kInfinity : -slack / free_part;
    ++counts.iterations;
    const double step = std::min(partial, full);
    if (!dependent) x_ += step * z_;
    u_.head(q_) -= step * r_.head(q_);
    multiplier_p += step;
    if (full <= partial) {
      add_to_active_set(0.0);  // independent: checked above
      activate(qp, p, p_side);
      u_(q_ - 1) = multiplier_p;
      return QpStatus::kSolved;
    }
    drop_from_active_set(drop);
  }
}

}  // namespace armsim
