// The NMPC calls the model thousands of times per sample: its hot paths must not touch the heap,
// nor may the dense QP solver's solve() (its storage is made in its constructor).
// Checked by interposing malloc in this test binary (glibc: the real one is __libc_malloc) and
// counting calls made by this thread while a scope is open. Test-only globals, by necessity.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <memory>

#include <armsim/neural/neural_model.h>
#include <armsim/optim/dense_qp.h>
#include <armsim/neural/neural_training.h>

// Sanitizers bring their own malloc, and __libc_malloc is glibc's: count only where it is safe.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define ARMSIM_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ARMSIM_SANITIZED 1
#endif
#if defined(__GLIBC__) && !defined(ARMSIM_SANITIZED)
#define ARMSIM_COUNT_MALLOC 1
#endif

namespace {
thread_local bool counting_allocations = false;
thread_local long allocations = 0;
}  // namespace

#ifdef ARMSIM_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  if (counting_allocations) ++allocations;
  return __libc_malloc(size);
}
#endif

namespace armsim {
namespace {

// Counts heap allocations of this thread during its lifetime.
class AllocationCounter {
 public:
  static constexpr bool kAvailable =
#ifdef ARMSIM_COUNT_MALLOC
      true;
#else
      false;
#endif
  AllocationCounter() {
    allocations = 0;
    counting_allocations = true;
  }
  ~AllocationCounter() { counting_allocations = false; }
  long count() const { return allocations; }
};

NeuralModel trained_looking_model() {
  NeuralModel m(3, 3);
  m.initialize_weights(8);
  return m;
}

class NeuralNoAlloc : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!AllocationCounter::kAvailable) GTEST_SKIP() << "malloc counting needs glibc and no sanitizer";
  }
};

TEST_F(NeuralNoAlloc, CounterSeesAllocations) {
  AllocationCounter counter;
  auto p = std::make_unique<double[]>(100);
  Eigen::VectorXd v(50);
  EXPECT_GE(counter.count(), 2);
}

TEST_F(NeuralNoAlloc, PredictionAndJacobians) {
  const NeuralModel m = trained_looking_model();
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(6, -0.5, 0.5);
  const Eigen::Vector3d u(3, -2, 7);
  Eigen::VectorXd x_next(6), dw(m.weights_per_network());
  Eigen::MatrixXd dx(6, 6), du(6, 3), rollout(6, 20);
  AllocationCounter counter;
  m.predict_into(x, u, x_next);
  m.predict_into(x, u, x_next, dx, du);
  m.predict_into(x, u, rollout.col(3));
  double sum = m.predict_state(2, x, u) + m.weight_jacobian(4, x, u, dw);
  m.predict(x, u, &dx, &du);  // returns a vector: one allocation, none for the Jacobians
  EXPECT_EQ(counter.count(), 1);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST_F(NeuralNoAlloc, OnlineUpdates) {
  for (const int window : {1, 4}) {
    NeuralModel m = trained_looking_model();
    OnlineTrainer trainer(m, {20.0, window});
    Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(6, -0.5, 0.5), x_next = x * 1.01;
    const Eigen::Vector3d u(3, -2, 7);
    AllocationCounter counter;
    for (int k = 0; k < 6; ++k) {  // window filling, then full
      x(0) += 0.01;
      EXPECT_EQ(trainer.update(m, x, u, x_next), 0);
    }
    EXPECT_EQ(counter.count(), 0) << "window " << window;
  }
}

using DenseQpNoAlloc = NeuralNoAlloc;

TEST_F(DenseQpNoAlloc, Solve) {
  const int n = 12, m = 30;
  DenseQp qp(n, m);
  const Eigen::MatrixXd M = Eigen::MatrixXd::Random(n, n);
  qp.H = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  qp.g = 5 * Eigen::VectorXd::Random(n);
  qp.A = Eigen::MatrixXd::Random(m, n);
  qp.lower.setConstant(-0.3);
  qp.upper.setConstant(0.3);
  qp.constraint_lower.setConstant(-0.2);
  qp.constraint_upper.setConstant(0.2);
  qp.constraint_lower(0) = qp.constraint_upper(0) = 0.1;  // an equality
  DenseQp infeasible = qp;
  infeasible.constraint_lower(1) = 50;  // |A x| <= 12 * 0.3 within the bounds
  infeasible.constraint_upper(1) = 60;
  DenseQp not_convex = qp;
  not_convex.H(0, 0) = -1;
  DenseQpSolver solver(n, m);
  Eigen::VectorXd x(n);
  AllocationCounter counter;
  const QpResult cold = solver.solve(qp, x);
  qp.g(0) += 0.01;
  const QpResult warm = solver.solve(qp, x);
  const QpResult none = solver.solve(infeasible, x);
  const QpResult bad = solver.solve(not_convex, x);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(cold.status, QpStatus::kSolved);
  EXPECT_GT(cold.iterations, 5);  // an active set was built and factorised
  EXPECT_GT(warm.warm_start_constraints, 5);
  EXPECT_EQ(none.status, QpStatus::kInfeasible);
  EXPECT_EQ(bad.status, QpStatus::kNotConvex);
}

}  // namespace
}  // namespace armsim
