// The dense QP solver (src/optim/dense_qp.h) on seeded random strictly convex problems of the
// sizes model predictive control gives: the KKT conditions at its answer, the same optimum as
// NLopt's SLSQP, infeasible and non-convex problems told apart, warm starts that agree with cold
// ones in fewer iterations, and bad input refused naming the field.
#include <gtest/gtest.h>

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Eigenvalues>

#include <armsim/optim/dense_qp.h>

namespace armsim {
namespace {

constexpr double kNoBound = std::numeric_limits<double>::infinity();

// What a random problem mixes in.
struct QpShape {
  int n = 6, m = 15;
  bool loose = false;       // every side far from the unconstrained optimum: no constraint active
  bool degenerate = false;  // copies of rows (exact, scaled, tighter), rows along a bound, repeated equalities
};

// A strictly convex problem with a known feasible point x_feasible: each side of each bound and
// row is drawn as absent, near x_feasible (so that many are active) or equal to it (an equality).
DenseQp random_qp(std::mt19937& rng, const QpShape& shape) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0, 1);
  const int n = shape.n, m = shape.m;
  DenseQp qp(n, m);
  const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
  qp.H = M * M.transpose() / n + 0.05 * Eigen::MatrixXd::Identity(n, n);
  qp.g = Eigen::VectorXd::NullaryExpr(n, [&] { return 3 * normal(rng); });
  const Eigen::VectorXd x_feasible = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(rng); });
  const Eigen::VectorXd unconstrained = qp.H.llt().solve(-qp.g);
  int equalities = 0;
  // Sides around `value`; equalities while fewer than n / 3 (independent rows stay feasible).
  auto sides = [&](double value, double& lower, double& upper) {
    const double draw = uniform(rng);
    if (shape.loose) {
      lower = draw < 0.3 ? -kNoBound : value - 100 - 10 * uniform(rng);
      upper = draw > 0.7 ? kNoBound : value + 100 + 10 * uniform(rng);
    } else if (draw < 0.08 && 3 * equalities < n) {
      lower = upper = value;
      ++equalities;
    } else {
      lower = draw < 0.25 ? -kNoBound : value - 1.5 * uniform(rng);
      upper = draw > 0.85 ? kNoBound : value + 1.5 * uniform(rng);
    }
  };
  for (int i = 0; i < n; ++i) sides(shape.loose ? unconstrained(i) : x_feasible(i), qp.lower(i), qp.upper(i));
  qp.A = Eigen::MatrixXd::NullaryExpr(m, n, [&] { return normal(rng); });
  for (int j = 0; j < m; ++j) {
    if (shape.degenerate && j > 0 && uniform(rng) < 0.4) {
      const int source = static_cast<int>(uniform(rng) * j);
      const double draw = uniform(rng);
      if (draw < 0.5) {  // a copy, scaled, of an earlier row, with the same or a tighter side
        const double scale = draw < 0.25 ? 1.0 : 2.5;
        qp.A.row(j) = scale * qp.A.row(source);
        qp.constraint_lower(j) = scale * qp.constraint_lower(source);
        qp.constraint_upper(j) = scale * qp.constraint_upper(source);
        if (draw > 0.4 && std::isfinite(qp.constraint_upper(j)) &&
            qp.constraint_upper(j) - 0.1 >= std::max(qp.constraint_lower(j), scale * qp.A.row(source).dot(x_feasible)))
          qp.constraint_upper(j) -= 0.1;
        continue;
      }
      if (draw < 0.75) {  // a row along a bound
        const int i = static_cast<int>(uniform(rng) * n);
        qp.A.row(j).setZero();
        qp.A(j, i) = 0.5 + uniform(rng);
      }
    }
    sides(qp.A.row(j).dot(shape.loose ? unconstrained : x_feasible), qp.constraint_lower(j), qp.constraint_upper(j));
  }
  return qp;
}

// The sizes model predictive control gives: n 2..30, m 0..90.
QpShape random_shape(std::mt19937& rng) {
  std::uniform_int_distribution<int> variables(2, 30);
  QpShape shape;
  shape.n = variables(rng);
  shape.m = std::uniform_int_distribution<int>(0, std::min(90, 3 * shape.n))(rng);
  const int kind = std::uniform_int_distribution<int>(0, 9)(rng);
  shape.loose = kind == 0;
  shape.degenerate = kind >= 7;
  return shape;
}

// The largest breach of the KKT conditions in the header's convention, relative to the problem's
// scale: stationarity, primal feasibility, and each multiplier's sign against the side it holds
// (which is complementarity too: a nonzero multiplier needs its side active).
struct KktBreach {
  double stationarity = 0, feasibility = 0, complementarity = 0;
};

KktBreach kkt_breach(const DenseQp& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& mu,
                     const Eigen::VectorXd& lambda) {
  KktBreach breach;
  const Eigen::VectorXd Hx = qp.H * x;
  const Eigen::VectorXd residual = Hx + qp.g + qp.A.transpose() * lambda + mu;
  const double scale = 1 + std::max({Hx.lpNorm<Eigen::Infinity>(), qp.g.lpNorm<Eigen::Infinity>()});
  breach.stationarity = residual.lpNorm<Eigen::Infinity>() / scale;
  auto side = [&](double value, double lower, double upper, double multiplier, double norm) {
    breach.feasibility = std::max({breach.feasibility, (lower - value) / (norm + std::abs(lower)),
                                   (value - upper) / (norm + std::abs(upper))});
    // mu > 0 needs value at upper, mu < 0 at lower: the product with the distance measures it.
    const double distance = multiplier > 0 ? upper - value : value - lower;
    const double product = std::abs(multiplier) * distance / (norm + std::abs(multiplier > 0 ? upper : lower));
    if (multiplier != 0) breach.complementarity = std::max(breach.complementarity, std::isfinite(product) ? product : 1.0);
  };
  for (int i = 0; i < qp.variables(); ++i) side(x(i), qp.lower(i), qp.upper(i), mu(i), 1.0);
  const Eigen::VectorXd Ax = qp.A * x;
  for (int j = 0; j < qp.constraints(); ++j)
    side(Ax(j), qp.constraint_lower(j), qp.constraint_upper(j), lambda(j), std::max(1.0, qp.A.row(j).norm()));
  return breach;
}

// NLopt's answer: SLSQP with tight tolerances on the problem in w, x = L^-T w (H = L L'), where
// the objective's Hessian is the identity, SLSQP's own start: so its quasi-Newton model is exact
// and it converges to rounding (on x directly it stops "roundoff limited" up to 1e-2 away).
struct NloptAnswer {
  Eigen::VectorXd x;
  nlopt::result status;
};

NloptAnswer nlopt_answer(const DenseQp& qp) {
  const int n = qp.variables();
  Eigen::MatrixXd to_x = Eigen::MatrixXd::Identity(n, n);
  qp.H.llt().matrixU().solveInPlace(to_x);  // L^-T
  const Eigen::VectorXd g_w = to_x.transpose() * qp.g;
  // The bounds and rows as rows over w.
  Eigen::MatrixXd C(n + qp.constraints(), n);
  C << to_x, qp.A * to_x;
  Eigen::VectorXd lower(n + qp.constraints()), upper(n + qp.constraints());
  lower << qp.lower, qp.constraint_lower;
  upper << qp.upper, qp.constraint_upper;
  // Each finite side as direction' w <= bound, the direction of unit length.
  struct Side {
    Eigen::VectorXd direction;
    double bound;
    bool equality;
  };
  std::vector<Side> candidates, sides;
  for (Eigen::Index j = 0; j < C.rows(); ++j) {
    const double norm = C.row(j).norm();
    if (norm == 0) continue;
    const Eigen::VectorXd unit = C.row(j).transpose() / norm;
    if (lower(j) == upper(j)) {
      candidates.push_back({unit, upper(j) / norm, true});
      continue;
    }
    if (std::isfinite(upper(j))) candidates.push_back({unit, upper(j) / norm, false});
    if (std::isfinite(lower(j))) candidates.push_back({-unit, -lower(j) / norm, false});
  }
  // SLSQP stalls on parallel sides (it stops "ftol reached" far from the optimum): of sides along
  // one direction only the tightest is kept, and none beside an equality along its line. The
  // problems are feasible, so the set of points is the same.
  auto parallel = [](const Side& a, const Side& b) { return std::abs(a.direction.dot(b.direction)) > 1 - 1e-13; };
  for (const Side& c : candidates) {
    bool implied = false;
    for (const Side& other : candidates) {
      if (&other == &c || !parallel(c, other)) continue;
      const bool same_way = c.direction.dot(other.direction) > 0;
      if (other.equality && (!c.equality || &other < &c)) implied = true;  // the first equality of a line stays
      if (!c.equality && !other.equality && same_way &&
          (other.bound < c.bound || (other.bound == c.bound && &other < &c)))
        implied = true;
    }
    if (!implied) sides.push_back(c);
  }
  nlopt::opt opt(nlopt::LD_SLSQP, static_cast<unsigned>(n));
  auto objective = [](unsigned size, const double* v, double* grad, void* data) {
    const Eigen::VectorXd& linear = *static_cast<const Eigen::VectorXd*>(data);
    const Eigen::Map<const Eigen::VectorXd> w(v, size);
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, size) = w + linear;
    return 0.5 * w.squaredNorm() + linear.dot(w);
  };
  opt.set_min_objective(objective, const_cast<Eigen::VectorXd*>(&g_w));
  auto constraint = [](unsigned size, const double* v, double* grad, void* data) {
    const Side& s = *static_cast<const Side*>(data);
    const Eigen::Map<const Eigen::VectorXd> w(v, size);
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, size) = s.direction;
    return s.direction.dot(w) - s.bound;
  };
  for (Side& s : sides) {
    if (s.equality)
      opt.add_equality_constraint(constraint, &s, 1e-13);
    else
      opt.add_inequality_constraint(constraint, &s, 1e-13);
  }
  opt.set_xtol_rel(1e-15);
  opt.set_ftol_rel(1e-16);
  opt.set_maxeval(5000);
  std::vector<double> w(static_cast<std::size_t>(n), 0.0);
  NloptAnswer answer;
  // On parallel rows SLSQP can stop early ("ftol reached" far from the optimum): a restart
  // from where it stopped goes on, until a restart no longer lowers the objective.
  double value = kNoBound;
  for (int round = 0; round < 8; ++round) {
    const double before = value;
    try {
      answer.status = opt.optimize(w, value);
    } catch (const nlopt::roundoff_limited&) {
      answer.status = nlopt::ROUNDOFF_LIMITED;
    } catch (const std::runtime_error&) {
      answer.status = nlopt::FAILURE;
    }
    if (!(value < before - 1e-15 * (1 + std::abs(value)))) break;
  }
  answer.x = to_x * Eigen::Map<Eigen::VectorXd>(w.data(), n);
  return answer;
}

double objective_of(const DenseQp& qp, const Eigen::VectorXd& x) { return 0.5 * x.dot(qp.H * x) + qp.g.dot(x); }

TEST(DenseQp, RandomProblemsMeetTheKktConditions) {
  std::mt19937 rng(26);
  int active_bounds = 0, active_rows = 0, equalities = 0, with_no_active = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const QpShape shape = random_shape(rng);
    const DenseQp qp = random_qp(rng, shape);
    DenseQpSolver solver(shape.n, shape.m);
    Eigen::VectorXd x;
    const QpResult result = solver.solve(qp, x);
    ASSERT_EQ(result.status, QpStatus::kSolved) << "trial " << trial;
    const KktBreach breach = kkt_breach(qp, x, solver.bound_multipliers(), solver.constraint_multipliers());
    EXPECT_LT(breach.stationarity, 1e-9) << "trial " << trial;
    EXPECT_LT(breach.feasibility, 1e-9) << "trial " << trial;
    EXPECT_LT(breach.complementarity, 1e-9) << "trial " << trial;
    EXPECT_NEAR(result.objective, objective_of(qp, x), 1e-9 * (1 + std::abs(result.objective)));
    const int active = static_cast<int>((solver.bound_multipliers().array() != 0).count() +
                                        (solver.constraint_multipliers().array() != 0).count());
    active_bounds += static_cast<int>((solver.bound_multipliers().array() != 0).count());
    active_rows += static_cast<int>((solver.constraint_multipliers().array() != 0).count());
    equalities += static_cast<int>((qp.constraint_lower.array() == qp.constraint_upper.array()).count());
    with_no_active += active == 0;
    if (shape.loose) {
      EXPECT_EQ(active, 0) << "trial " << trial;
      EXPECT_LT((x - qp.H.llt().solve(-qp.g)).norm(), 1e-9 * (1 + x.norm())) << "trial " << trial;
    }
  }
  // The problems exercised the active set: bounds, rows and equalities active in many of them.
  EXPECT_GT(active_bounds, 300);
  EXPECT_GT(active_rows, 600);
  EXPECT_GT(equalities, 100);
  EXPECT_GT(with_no_active, 20);
}

TEST(DenseQp, SameOptimumAsNlopt) {
  std::mt19937 rng(2026);
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const QpShape shape = random_shape(rng);
    const DenseQp qp = random_qp(rng, shape);
    DenseQpSolver solver(shape.n, shape.m);
    Eigen::VectorXd x;
    ASSERT_EQ(solver.solve(qp, x).status, QpStatus::kSolved) << "trial " << trial;
    const NloptAnswer reference = nlopt_answer(qp);
    // SLSQP ends "roundoff limited" at these tolerances once it has converged.
    ASSERT_TRUE(reference.status > 0 || reference.status == nlopt::ROUNDOFF_LIMITED) << "trial " << trial << ": NLopt failed";
    EXPECT_LT((x - reference.x).lpNorm<Eigen::Infinity>(), 1e-8 * (1 + reference.x.lpNorm<Eigen::Infinity>()))
        << "trial " << trial << " (n " << shape.n << ", m " << shape.m << (shape.degenerate ? ", degenerate" : "")
        << "), NLopt status " << reference.status << ", NLopt's breach of the sides "
        << kkt_breach(qp, reference.x, Eigen::VectorXd::Zero(shape.n), Eigen::VectorXd::Zero(shape.m)).feasibility;
    const KktBreach breach = kkt_breach(qp, x, solver.bound_multipliers(), solver.constraint_multipliers());
    EXPECT_LT(std::max({breach.stationarity, breach.feasibility, breach.complementarity}), 1e-9);
    // The optimum, not just a nearby point: ours is never worse than NLopt's.
    EXPECT_LE(objective_of(qp, x), objective_of(qp, reference.x) + 1e-10 * (1 + std::abs(objective_of(qp, x))));
    ++compared;
  }
  EXPECT_EQ(compared, 200);
}

TEST(DenseQp, InfeasibleProblemsAreReported) {
  std::mt19937 rng(7);
  int trials = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const QpShape shape{static_cast<int>(2 + trial % 20), static_cast<int>(3 + trial % 30), false, trial % 2 == 0};
    DenseQp qp = random_qp(rng, shape);
    const int n = shape.n;
    switch (trial % 4) {
      case 0:  // two parallel rows with sides that exclude each other
        qp.A.row(1) = -2 * qp.A.row(0);
        qp.constraint_lower(0) = 1;
        qp.constraint_upper(1) = -2.5;  // -2 a x <= -2.5: a x >= 1.25, consistent so far
        qp.constraint_lower(1) = -2.5;
        qp.constraint_upper(0) = 1.1;  // a x <= 1.1 against a x = 1.25
        break;
      case 1:  // the bounds [0, 1] against a row asking for a sum above n
        qp.lower.setZero();
        qp.upper.setOnes();
        qp.A.row(0).setOnes();
        qp.constraint_lower(0) = n + 0.5;
        qp.constraint_upper(0) = kNoBound;
        break;
      case 2:  // more independent equalities than variables, with random sides
        qp.A.topRows(std::min(n + 1, shape.m)) = Eigen::MatrixXd::NullaryExpr(std::min(n + 1, shape.m), n, [&] {
          return std::normal_distribution<double>()(rng);
        });
        for (int j = 0; j < std::min(n + 1, shape.m); ++j)
          qp.constraint_lower(j) = qp.constraint_upper(j) = std::normal_distribution<double>()(rng) + 3;
        if (shape.m < n + 1) continue;
        break;
      case 3:  // a zero row whose sides exclude 0
        qp.A.row(0).setZero();
        qp.constraint_lower(0) = 0.5;
        qp.constraint_upper(0) = 1;
        break;
    }
    DenseQpSolver solver(n, shape.m);
    Eigen::VectorXd x;
    EXPECT_EQ(solver.solve(qp, x).status, QpStatus::kInfeasible) << "trial " << trial << " case " << trial % 4;
    ++trials;
  }
  EXPECT_GT(trials, 30);
}

TEST(DenseQp, NonPositiveDefiniteHessianIsNotConvex) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    DenseQp qp = random_qp(rng, {4 + trial, 2 * trial, false, false});
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(qp.H);
    Eigen::VectorXd values = eigen.eigenvalues();
    values(trial % values.size()) = trial % 2 == 0 ? -0.5 : 0.0;  // indefinite, or singular
    qp.H = eigen.eigenvectors() * values.asDiagonal() * eigen.eigenvectors().transpose();
    qp.H = (0.5 * (qp.H + qp.H.transpose())).eval();
    DenseQpSolver solver(qp.variables(), qp.constraints());
    Eigen::VectorXd x;
    EXPECT_EQ(solver.solve(qp, x).status, QpStatus::kNotConvex) << "trial " << trial;
  }
}

TEST(DenseQp, WarmStartAgreesWithColdInFewerIterations) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  long warm_iterations = 0, cold_iterations = 0;
  int warm_started = 0;
  for (int sequence = 0; sequence < 40; ++sequence) {
    QpShape shape = random_shape(rng);
    shape.loose = false;
    DenseQp qp = random_qp(rng, shape);
    DenseQpSolver warm(shape.n, shape.m);
    QpSettings cold_settings;
    cold_settings.warm_start = false;
    DenseQpSolver cold(shape.n, shape.m, cold_settings);
    Eigen::VectorXd x_warm, x_cold;
    ASSERT_EQ(warm.solve(qp, x_warm).status, QpStatus::kSolved);
    // A receding horizon: the next problems differ a little in g and in the sides.
    for (int step = 0; step < 5; ++step) {
      // The sides move as if the feasible point moved by `shift`: the problem stays feasible.
      const Eigen::VectorXd shift = Eigen::VectorXd::NullaryExpr(shape.n, [&] { return 0.01 * normal(rng); });
      for (int i = 0; i < shape.n; ++i) qp.g(i) += 0.02 * normal(rng);
      qp.lower += shift;
      qp.upper += shift;
      qp.constraint_lower += qp.A * shift;
      qp.constraint_upper += qp.A * shift;
      const QpResult w = warm.solve(qp, x_warm);
      const QpResult c = cold.solve(qp, x_cold);
      ASSERT_EQ(w.status, QpStatus::kSolved) << "sequence " << sequence << " step " << step << " iterations " << w.iterations << " re-added " << w.warm_start_constraints;
      ASSERT_EQ(c.status, QpStatus::kSolved);
      EXPECT_LT((x_warm - x_cold).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + x_cold.lpNorm<Eigen::Infinity>()))
          << "sequence " << sequence << " step " << step;
      // The multipliers of parallel rows are not unique: those of the warm start meet the KKT conditions.
      const KktBreach breach = kkt_breach(qp, x_warm, warm.bound_multipliers(), warm.constraint_multipliers());
      EXPECT_LT(std::max({breach.stationarity, breach.feasibility, breach.complementarity}), 1e-9);
      EXPECT_EQ(c.warm_start_constraints, 0);
      warm_iterations += w.iterations;
      cold_iterations += c.iterations;
      warm_started += w.warm_start_constraints > 0;
    }
    // reset() forgets the active set: the next solve is a cold one.
    warm.reset();
    const QpResult after_reset = warm.solve(qp, x_warm);
    EXPECT_EQ(after_reset.warm_start_constraints, 0);
    EXPECT_EQ(after_reset.iterations, cold.solve(qp, x_cold).iterations);
  }
  EXPECT_GT(warm_started, 150);
  EXPECT_LT(2 * warm_iterations, cold_iterations) << "warm " << warm_iterations << ", cold " << cold_iterations;
}

TEST(DenseQp, IterationLimitIsReported) {
  std::mt19937 rng(3);
  const DenseQp qp = random_qp(rng, {20, 60, false, false});
  DenseQpSolver unlimited(20, 60);
  Eigen::VectorXd x;
  const QpResult full = unlimited.solve(qp, x);
  ASSERT_EQ(full.status, QpStatus::kSolved);
  ASSERT_GT(full.iterations, 3);
  QpSettings settings;
  settings.max_iterations = full.iterations - 1;
  DenseQpSolver limited(20, 60, settings);
  const QpResult cut = limited.solve(qp, x);
  EXPECT_EQ(cut.status, QpStatus::kIterationLimit);
  EXPECT_EQ(cut.iterations, full.iterations - 1);
}

// The nmpc-rti controller's problem (controllers/nmpc/nmpc_rti.cc): 3 joints x 4 blocks of input
// steps in a voltage box, one slack s >= 0 with H = g = 1e7, and per joint and step the speed rows
// S dU - s <= limit - qd and S dU + s >= -limit - qd; drifting from sample to sample.
class RtiLikeSequence {
 public:
  static constexpr int kJoints = 3, kInputs = 12, kSteps = 5;
  static constexpr int kN = kInputs + 1, kM = 2 * kJoints * kSteps;
  explicit RtiLikeSequence(unsigned seed) : rng_(seed), qp_(kN, kM), G_(40, kInputs), S_(kM / 2, kInputs) {
    G_ = random(40, kInputs, 30);
    S_ = random(kM / 2, kInputs, 0.5);
    r_ = random(40, 1, 50);
    qd_ = random(kM / 2, 1, 0.5);
  }
  const DenseQp& next(const Eigen::VectorXd& applied) {
    G_ += random(40, kInputs, 3 * uniform_(rng_));
    S_ += random(kM / 2, kInputs, 0.05);
    r_ += random(40, 1, 20);
    qd_ += random(kM / 2, 1, 0.2);
    qp_.H.setZero();
    qp_.H.topLeftCorner(kInputs, kInputs) = G_.transpose() * G_ + 1e-3 * Eigen::MatrixXd::Identity(kInputs, kInputs);
    qp_.H(kInputs, kInputs) = qp_.g(kInputs) = 1e7;
    qp_.g.head(kInputs) = G_.transpose() * r_;
    qp_.lower.head(kInputs) = (-12.0 - applied.array()).matrix();
    qp_.upper.head(kInputs) = (12.0 - applied.array()).matrix();
    qp_.lower(kInputs) = 0, qp_.upper(kInputs) = kNoBound;
    for (int j = 0; j < kSteps; ++j) {
      const int row = 2 * kJoints * j;
      for (int half = 0; half < 2; ++half) {
        qp_.A.block(row + half * kJoints, 0, kJoints, kInputs) = S_.middleRows(kJoints * j, kJoints);
        qp_.A.block(row + half * kJoints, kInputs, kJoints, 1).setConstant(half ? 1 : -1);
      }
      const Eigen::ArrayXd qd = qd_.segment(kJoints * j, kJoints).array();
      qp_.constraint_upper.segment(row, kJoints) = (0.6 - qd).matrix();
      qp_.constraint_lower.segment(row, kJoints).setConstant(-kNoBound);
      qp_.constraint_lower.segment(row + kJoints, kJoints) = (-0.6 - qd).matrix();
      qp_.constraint_upper.segment(row + kJoints, kJoints).setConstant(kNoBound);
    }
    return qp_;
  }

 private:
  Eigen::MatrixXd random(int rows, int cols, double scale) {
    return Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return scale * normal_(rng_); });
  }
  std::mt19937 rng_;
  std::normal_distribution<double> normal_;
  std::uniform_real_distribution<double> uniform_;
  DenseQp qp_;
  Eigen::MatrixXd G_, S_;
  Eigen::VectorXd r_, qd_;
};

// The largest breach of a bound or row at x in units of the solver's own test (the tolerance
// relative to the side's size over the normal's length): above 1, x is not feasible to it.
double breach_in_tolerances(const DenseQp& qp, const Eigen::VectorXd& x, double tolerance) {
  double worst = 0;
  auto side = [&](double value, double lower, double upper, double norm) {
    if (std::isfinite(upper)) worst = std::max(worst, (value - upper) / norm / (tolerance * (1 + std::abs(upper) / norm)));
    if (std::isfinite(lower)) worst = std::max(worst, (lower - value) / norm / (tolerance * (1 + std::abs(lower) / norm)));
  };
  for (int i = 0; i < qp.variables(); ++i) side(x(i), qp.lower(i), qp.upper(i), 1.0);
  const Eigen::VectorXd Ax = qp.A * x;
  for (int j = 0; j < qp.constraints(); ++j)
    if (qp.A.row(j).norm() > 0) side(Ax(j), qp.constraint_lower(j), qp.constraint_upper(j), qp.A.row(j).norm());
  return worst;
}

// kSolved promises an x feasible to the tolerance, whatever the tolerance: the point returned (the
// active set's, recomputed without the steps' rounding) is checked too, not only the last iterate.
// Before that, at 1e-15 most solves of this sequence reported kSolved beyond it. At the default
// tolerance every solve is kSolved, the warm start agreeing with the cold one.
TEST(DenseQp, SolvedMeansFeasibleToTheToleranceOnRtiLikeSequences) {
  for (const double tolerance : {1e-10, 1e-14, 1e-15}) {
    int solved = 0, solves = 0;
    for (unsigned seed = 0; seed < 6; ++seed) {
      RtiLikeSequence sequence(seed);
      QpSettings warm_settings, cold_settings;
      warm_settings.tolerance = cold_settings.tolerance = tolerance;
      cold_settings.warm_start = false;
      DenseQpSolver warm(RtiLikeSequence::kN, RtiLikeSequence::kM, warm_settings);
      DenseQpSolver cold(RtiLikeSequence::kN, RtiLikeSequence::kM, cold_settings);
      Eigen::VectorXd applied = Eigen::VectorXd::Zero(RtiLikeSequence::kInputs), x_warm, x_cold;
      for (int sample = 0; sample < 60; ++sample) {
        const DenseQp& qp = sequence.next(applied);
        const QpResult w = warm.solve(qp, x_warm), c = cold.solve(qp, x_cold);
        solves += 2;
        for (const auto& [result, x, name] : {std::tuple(w, x_warm, "warm"), std::tuple(c, x_cold, "cold")}) {
          if (result.status != QpStatus::kSolved) continue;
          ++solved;
          EXPECT_LE(breach_in_tolerances(qp, x, tolerance), 1.0)
              << name << ", tolerance " << tolerance << ", seed " << seed << ", sample " << sample << ", slack " << x(RtiLikeSequence::kInputs);
        }
        if (tolerance == 1e-10) {
          ASSERT_EQ(w.status, QpStatus::kSolved) << "seed " << seed << " sample " << sample;
          ASSERT_EQ(c.status, QpStatus::kSolved) << "seed " << seed << " sample " << sample;
          EXPECT_LT((x_warm - x_cold).lpNorm<Eigen::Infinity>(), 1e-9 * (1 + x_cold.lpNorm<Eigen::Infinity>()));
        }
        if (w.status != QpStatus::kSolved) warm.reset();  // as the controller does
        // The controller applies the first block and shifts the plan.
        applied = (applied + x_warm.head(RtiLikeSequence::kInputs)).cwiseMax(-12).cwiseMin(12);
        applied.head(RtiLikeSequence::kInputs - 3) = applied.tail(RtiLikeSequence::kInputs - 3).eval();
      }
    }
    if (tolerance == 1e-10) {
      EXPECT_EQ(solved, solves);
    }
    EXPECT_GT(solved, solves / 2) << "tolerance " << tolerance;  // the guard is not all it does
  }
}

// The message names the field.
void expect_refused(const DenseQp& qp, int n, int m, const std::string& field) {
  DenseQpSolver solver(n, m);
  Eigen::VectorXd x;
  try {
    solver.solve(qp, x);
    ADD_FAILURE() << "accepted a problem with a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(DenseQp, BadInputIsRefusedNamingTheField) {
  const DenseQp good(3, 2);
  DenseQpSolver solver(3, 2);
  Eigen::VectorXd x;
  ASSERT_EQ(solver.solve(good, x).status, QpStatus::kSolved);
  expect_refused(DenseQp(4, 2), 3, 2, "H is 4 x 4");
  expect_refused(DenseQp(3, 3), 3, 2, "A is 3 x 3");
  DenseQp bad = good;
  bad.g.resize(2);
  expect_refused(bad, 3, 2, "g has 2 entries");
  bad = good;
  bad.upper.resize(4);
  expect_refused(bad, 3, 2, "upper has 4 entries");
  bad = good;
  bad.constraint_lower.resize(1);
  expect_refused(bad, 3, 2, "constraint_lower has 1 entries");
  bad = good;
  bad.H(0, 1) = std::nan("");
  expect_refused(bad, 3, 2, "H has a non-finite entry");
  bad = good;
  bad.H(0, 1) = 0.3;
  expect_refused(bad, 3, 2, "H is not symmetric");
  bad = good;
  bad.g(2) = kNoBound;
  expect_refused(bad, 3, 2, "g has a non-finite entry");
  bad = good;
  bad.A(1, 0) = -kNoBound;
  expect_refused(bad, 3, 2, "A has a non-finite entry");
  bad = good;
  bad.lower(1) = 2;
  bad.upper(1) = 1;
  expect_refused(bad, 3, 2, "lower(1) = 2.000000 exceeds upper(1)");
  bad = good;
  bad.constraint_upper(0) = std::nan("");
  expect_refused(bad, 3, 2, "constraint_upper(0) is NaN");
  bad = good;
  bad.constraint_lower(1) = kNoBound;
  expect_refused(bad, 3, 2, "constraint_lower(1) is +infinity");
  EXPECT_THROW(DenseQpSolver(-1, 2), std::invalid_argument);
  QpSettings settings;
  settings.tolerance = 0;
  EXPECT_THROW(DenseQpSolver(3, 2, settings), std::invalid_argument);
}

}  // namespace
}  // namespace armsim
