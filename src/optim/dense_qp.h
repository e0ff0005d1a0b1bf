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
#pragma once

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
  kIterationLimit,  // x is the last iterate; it satisfies the bounds and constraints, not optimal
  kNotConvex,       // H is not positive definite (its Cholesky factorisation failed)
};
const char* to_string(QpStatus status);

struct QpSettings {
  int max_iterations = 0;  // active-set changes; 0: 5 (n + m) + 10
  double tolerance = 1e-10;  // on constraint violation and on the multipliers' signs (relative)
};

struct QpResult {
  QpStatus status = QpStatus::kInfeasible;
  int iterations = 0;
  double objective = 0;  // 1/2 x' H x + g' x at the returned x
};

class DenseQpSolver {
 public:
  DenseQpSolver(int variables, int constraints, const QpSettings& settings = {});
  // Solves `qp` (of the solver's sizes, else std::invalid_argument); `x` (n) gets the solution.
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
  int n_, m_;
  QpSettings settings_;
  Eigen::VectorXd bound_multipliers_, constraint_multipliers_;
  // The implementation's own storage (allocated once in the constructor) goes here.
};

}  // namespace armsim
