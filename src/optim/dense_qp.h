// A small dense convex quadratic program and its solver, for model predictive control at
// microseconds per sample (Debian 12 packages no OSQP, qpOASES or HPIPM):
//
//   min_x  1/2 x' H x + g' x
//   s.t.   lower <= x <= upper                    (n bounds; +-infinity: none)
//          constraint_lower <= A x <= constraint_upper   (m general constraints; +-infinity: none)
//
// H is symmetric positive definite (n x n). Sizes: n variables, m constraints, fixed when the
// solver is made, so that solve() allocates nothing.
//
// Multipliers (for the KKT conditions):  H x + g + A' lambda + mu = 0, with
//   mu_i >= 0 where x_i = upper_i, mu_i <= 0 where x_i = lower_i, mu_i = 0 where neither is active,
//   and the same for lambda_j on A_j x against constraint_upper_j / constraint_lower_j.
//   Where lower == upper (an equality) the multiplier has either sign.
//
// The method (dense_qp.cc): the dual active-set method of Goldfarb and Idnani. It starts at the
// unconstrained minimum and adds the most violated constraint (relative to its row's norm) until
// none is violated, dropping a constraint when its multiplier would change sign; each iterate is
// optimal for the constraints in its active set, so that infeasibility is detected without a
// phase 1. H is factorised (Cholesky) once per solve; the active set's normals are kept as
// J = L^-T Q and R (J' N = [R; 0]), updated by Givens rotations as constraints come and go.
// The two sides of a bound or row are one constraint, never both active. A warm start re-adds
// the previous solve's active set, drops those whose multiplier has the wrong sign, and goes on
// from that point. The point returned is recomputed from the final active set and checked
// against every bound and row: kSolved only if it is feasible to the tolerance.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace armsim {

struct DenseQp {
  Eigen::MatrixXd H;                                     // n x n, symmetric positive definite
  Eigen::VectorXd g;                                     // n
  Eigen::VectorXd lower, upper;                          // n
  Eigen::MatrixXd A;                                     // m x n
  Eigen::VectorXd constraint_lower, constraint_upper;    // m
  // A problem of n variables and m constraints: H = I, g = 0, no bounds, A = 0, no constraint.
  DenseQp(int n = 0, int m = 0);
  int variables() const { return static_cast<int>(g.size()); }
  int constraints() const { return static_cast<int>(A.rows()); }
};

enum class QpStatus {
  kSolved,          // x satisfies the KKT conditions to the tolerance
  kInfeasible,      // no x satisfies the bounds and constraints
  kIterationLimit,  // x is the last iterate: optimal for the active set, may violate other constraints
                    // (also when rounding leaves it beyond the tolerance on an active one)
  kNotConvex,       // H is not positive definite (its Cholesky factorisation failed)
};
const char* to_string(QpStatus status);

struct QpSettings {
  int max_iterations = 0;  // active-set changes; 0: 5 (n + m) + 10
  double tolerance = 1e-10;  // on constraint violation and on the multipliers' signs (relative)
  bool warm_start = true;    // begin from the previous solve's active set (false: always cold)
};

struct QpResult {
  QpStatus status = QpStatus::kInfeasible;
  int iterations = 0;          // active-set changes of the search (adds and drops)
  int warm_start_constraints = 0;  // re-added from the previous solve's active set (not in iterations)
  double objective = 0;  // 1/2 x' H x + g' x at the returned x
};

class DenseQpSolver {
 public:
  DenseQpSolver(int variables, int constraints, const QpSettings& settings = {});
  // Solves `qp` (of the solver's sizes, else std::invalid_argument); `x` (n) gets the solution.
  // Also std::invalid_argument (naming the field) on a non-finite H, g or A, a non-symmetric H, a
  // NaN bound, or lower > upper. `x` is resized to n if it is not n already (then it allocates).
  // The active set of the previous solve is the starting guess (a warm start: a receding-horizon
  // problem changes little from one sample to the next); reset() forgets it.
  QpResult solve(const DenseQp& qp, Eigen::VectorXd& x);
  void reset();
  // Of the last solve (see the header comment for their signs).
  const Eigen::VectorXd& bound_multipliers() const { return bound_multipliers_; }            // mu, n
  const Eigen::VectorXd& constraint_multipliers() const { return constraint_multipliers_; }  // lambda, m
  int variables() const { return n_; }
  int constraints() const { return m_; }

 private:
  // Constraint k < n is the bound on x_k, k >= n the row A_(k-n); side +1 its upper, -1 its lower.
  void check(const DenseQp& qp) const;
  QpStatus start(const DenseQp& qp, QpResult& counts);  // factorise H, the (warm) starting point
  double violation(const DenseQp& qp, int k, double value, double norm, int& side) const;
  bool most_violated(const DenseQp& qp, int& p, int& side);  // also sets Ax_ = A x_
  bool primal_feasible(const DenseQp& qp) const;  // x_ against every bound and row (Ax_ current)
  QpStatus add_constraint(const DenseQp& qp, int p, int side, QpResult& counts);
  void activate(const DenseQp& qp, int k, int side);     // the last column of R_ is (k, side)
  double row_dot(const DenseQp& qp, int k, const Eigen::VectorXd& v) const;
  void set_direction(const DenseQp& qp, int k, int side);  // d = J' n for the normal n of (k, side)
  bool add_to_active_set(double dependence_tolerance);     // rotates d_ into J_, appends to R_
  void drop_from_active_set(int position);
  double bound_of(const DenseQp& qp, int k, int side) const;
  void equality_constrained_point(const DenseQp& qp);      // x_ and u_ from the active set
  QpResult finish(const DenseQp& qp, QpStatus status, Eigen::VectorXd& x);

  int n_, m_;
  QpSettings settings_;
  Eigen::VectorXd bound_multipliers_, constraint_multipliers_;
  Eigen::MatrixXd cholesky_;        // L (lower triangle), n x n
  Eigen::MatrixXd J_;               // L^-T Q, n x n
  Eigen::MatrixXd R_;               // upper triangular, first q_ columns used
  Eigen::VectorXd x_, d_, z_, r_, u_, y_, row_norm_, Ax_;
  std::vector<int> active_, active_side_;  // the active set, in the order of R_'s columns
  std::vector<char> is_equality_;          // of each active entry
  std::vector<int> side_of_;               // of each constraint: 0 inactive, else its active side
  std::vector<int> previous_, previous_side_;  // the last solve's active set (warm start)
  int q_ = 0;
};

}  // namespace armsim
