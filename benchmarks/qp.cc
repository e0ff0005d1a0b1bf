// The dense QP solver (src/optim/dense_qp.h) on the problems the real-time-iteration NMPC will
// give it, against the per-solve targets that leave room in its per-sample budgets:
//
//  1. paper arm at 0.2 s (3 joints, Np 5, Nc 2): n = 6 moves, m = 15 speed rows, the voltage box:
//     median <= 5 us;
//  2. paper arm at 20 ms with a 0.5 s horizon (Np 25, 5 blocks of 5): n = 15, m = 75: <= 20 us;
//  3. PUMA (6 joints, 50 ms, Np 10, 3 blocks): n = 18, m = 60: <= 30 us.
//
// Each problem is the condensed linear MPC of three (six) motor-driven joints, tau qd' = K u - qd,
// tracking a sinusoid faster than the speed limit (so speed rows and the voltage box are active
// on part of the path), in closed loop: the first move is applied and the next problem built, as
// the NMPC does. Every solve is timed alone (wall clock); medians and p99 over all samples, for
// the warm start (the NMPC's use) and for cold solves beside it.
//
// Every result is printed as measured / target = ratio with PASS or FAIL; the exit code is 0
// whatever the numbers (shared machines are noisy; people read them).
//
//   build/bench_qp [samples per case, default 4000]
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <tuple>
#include <string>
#include <vector>

#include <armsim/optim/dense_qp.h>
#include "bench_support.h"

namespace {

using namespace armsim;

struct MpcCase {
  std::string name;
  int joints;
  double sample_time;
  int horizon;  // samples predicted
  int blocks;   // moves, each held over horizon / blocks samples (the last to the horizon's end)
  double target_us;
};

// Condensed linear MPC over the moves U: predicted q = q_free + Gq U, qd = qd_free + Gv U.
class CondensedMpc {
 public:
  explicit CondensedMpc(const MpcCase& c)
      : c_(c), n_(c.joints * c.blocks), m_(c.joints * c.horizon), Gq_(m_, n_), Gv_(m_, n_), qp_(n_, m_) {
    // Unit responses: move b of joint j, the others zero, from rest.
    for (int b = 0; b < c.blocks; ++b)
      for (int j = 0; j < c.joints; ++j) {
        Eigen::VectorXd U = Eigen::VectorXd::Zero(n_);
        U(b * c.joints + j) = 1;
        Eigen::VectorXd q, qd;
        predict(Eigen::VectorXd::Zero(c.joints), Eigen::VectorXd::Zero(c.joints), U, q, qd);
        Gq_.col(b * c.joints + j) = q;
        Gv_.col(b * c.joints + j) = qd;
      }
    qp_.H = kTrackingWeight * Gq_.transpose() * Gq_ + kMoveWeight * Eigen::MatrixXd::Identity(n_, n_);
    qp_.lower.setConstant(-kVoltageLimit);
    qp_.upper.setConstant(kVoltageLimit);
    qp_.A = Gv_;
  }
  int variables() const { return n_; }
  int constraints() const { return m_; }

  // The problem at time t from the state (q, qd).
  const DenseQp& problem(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    Eigen::VectorXd q_free, qd_free;
    predict(q, qd, Eigen::VectorXd::Zero(n_), q_free, qd_free);
    Eigen::VectorXd error(m_);
    for (int k = 0; k < c_.horizon; ++k)
      for (int j = 0; j < c_.joints; ++j)
        error(k * c_.joints + j) = q_free(k * c_.joints + j) - reference(t + (k + 1) * c_.sample_time, j);
    qp_.g = kTrackingWeight * Gq_.transpose() * error;
    qp_.constraint_lower = -kSpeedLimit - qd_free.array();
    qp_.constraint_upper = kSpeedLimit - qd_free.array();
    return qp_;
  }

  // One sample of the plant under the first move.
  void step(const Eigen::VectorXd& u, Eigen::VectorXd& q, Eigen::VectorXd& qd) const {
    for (int s = 0; s < kSubsteps; ++s) {
      const double h = c_.sample_time / kSubsteps;
      q += h * qd;
      qd += h * (kGain * u - qd) / kTau;
    }
  }

 private:
  static constexpr double kTau = 0.3, kGain = 0.0283 * 3, kVoltageLimit = 24, kSpeedLimit = 0.61;
  static constexpr double kTrackingWeight = 100, kMoveWeight = 1e-3;
  static constexpr int kSubsteps = 10;

  double reference(double t, int joint) const { return std::sin(1.5 * t + joint) * (1 + 0.2 * joint); }

  void predict(Eigen::VectorXd q, Eigen::VectorXd qd, const Eigen::VectorXd& U, Eigen::VectorXd& q_out,
               Eigen::VectorXd& qd_out) const {
    q_out.resize(m_);
    qd_out.resize(m_);
    const int block_length = c_.horizon / c_.blocks;
    for (int k = 0; k < c_.horizon; ++k) {
      const int b = std::min(k / block_length, c_.blocks - 1);
      step(U.segment(b * c_.joints, c_.joints), q, qd);
      q_out.segment(k * c_.joints, c_.joints) = q;
      qd_out.segment(k * c_.joints, c_.joints) = qd;
    }
  }

  MpcCase c_;
  int n_, m_;
  Eigen::MatrixXd Gq_, Gv_;
  DenseQp qp_;
};

struct Timings {
  std::vector<double> us, iterations;
  int unsolved = 0;
  double active = 0;  // mean active constraints
};

// A closed-loop run; `warm` solves the NMPC's way, `cold` the same problems from scratch.
void run(const MpcCase& c, int samples, Timings& warm, Timings& cold) {
  CondensedMpc mpc(c);
  QpSettings cold_settings;
  cold_settings.warm_start = false;
  DenseQpSolver warm_solver(mpc.variables(), mpc.constraints());
  DenseQpSolver cold_solver(mpc.variables(), mpc.constraints(), cold_settings);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(c.joints), qd = Eigen::VectorXd::Zero(c.joints);
  Eigen::VectorXd x(mpc.variables()), x_cold(mpc.variables());
  for (int k = 0; k < samples; ++k) {
    const DenseQp& qp = mpc.problem(k * c.sample_time, q, qd);
    for (auto [solver, out, timings] : {std::tuple{&warm_solver, &x, &warm}, std::tuple{&cold_solver, &x_cold, &cold}}) {
      const auto t0 = std::chrono::steady_clock::now();
      const QpResult r = solver->solve(qp, *out);
      const auto t1 = std::chrono::steady_clock::now();
      timings->us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      timings->iterations.push_back(r.iterations + r.warm_start_constraints);
      timings->unsolved += r.status != QpStatus::kSolved;
      timings->active += static_cast<double>((solver->bound_multipliers().array() != 0).count() +
                                             (solver->constraint_multipliers().array() != 0).count()) / samples;
    }
    mpc.step(x.head(c.joints), q, qd);
  }
}

void report(const std::string& what, double value, double target) {
  fmt::print("{:<58} {:>8.2f} us  target <= {:>5g} us  ratio {:>6.3f}  {}\n", what, value, target, value / target,
             value <= target ? "PASS" : "FAIL");
}

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 4000;
  const std::vector<MpcCase> cases = {
      {"paper arm, 0.2 s, Np 5, Nc 2", 3, 0.2, 5, 2, 5},
      {"paper arm, 20 ms, 0.5 s horizon, 5 blocks", 3, 0.02, 25, 5, 20},
      {"PUMA, 50 ms, Np 10, 3 blocks", 6, 0.05, 10, 3, 30},
  };
  for (const MpcCase& c : cases) {
    Timings warm, cold;
    run(c, samples, warm, cold);
    fmt::print("{} (n = {}, m = {} rows + {} bounds), {} closed-loop samples; active constraints {:.1f} on average; "
               "not solved: {} warm, {} cold\n",
               c.name, c.joints * c.blocks, c.joints * c.horizon, c.joints * c.blocks, samples, warm.active,
               warm.unsolved, cold.unsolved);
    report("  warm start: solve median", bench::median(warm.us), c.target_us);
    fmt::print("  {:<56} {:>8.2f} us  (ratio to median {:.1f})\n", "warm start: solve p99", bench::percentile(warm.us, 99),
               bench::percentile(warm.us, 99) / bench::median(warm.us));
    fmt::print("  {:<56} {:>8.2f} us  p99 {:.2f} us (information)\n", "cold start: solve median", bench::median(cold.us),
               bench::percentile(cold.us, 99));
    fmt::print("  {:<56} {:>8.1f} warm, {:.1f} cold (mean; warm counts the re-added ones)\n",
               "active-set changes per solve", std::accumulate(warm.iterations.begin(), warm.iterations.end(), 0.0) / samples,
               std::accumulate(cold.iterations.begin(), cold.iterations.end(), 0.0) / samples);
  }
  return 0;
}
