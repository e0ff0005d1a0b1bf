#include <armsim/optim/dense_qp.h>

#include <limits>
#include <stdexcept>

namespace armsim {

DenseQp::DenseQp(int n, int m)
    : H(Eigen::MatrixXd::Identity(n, n)),
      g(Eigen::VectorXd::Zero(n)),
      lower(Eigen::VectorXd::Constant(n, -std::numeric_limits<double>::infinity())),
      upper(Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity())),
      A(Eigen::MatrixXd::Zero(m, n)),
      constraint_lower(Eigen::VectorXd::Constant(m, -std::numeric_limits<double>::infinity())),
      constraint_upper(Eigen::VectorXd::Constant(m, std::numeric_limits<double>::infinity())) {}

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
    : n_(variables), m_(constraints), settings_(settings),
      bound_multipliers_(Eigen::VectorXd::Zero(variables)),
      constraint_multipliers_(Eigen::VectorXd::Zero(constraints)) {}

void DenseQpSolver::reset() {}

QpResult DenseQpSolver::solve(const DenseQp&, Eigen::VectorXd&) {
  throw std::logic_error("DenseQpSolver::solve: being written (issue 26)");
}

}  // namespace armsim
