#include <armsim/controllers/nmpc/nmpc_rti.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/controllers/nmpc/neuro_nmpc.h>
#include <armsim/controllers/nmpc/nmpc_table.h>
#include <armsim/core/units.h>

namespace armsim {
namespace {

constexpr double kMm = 1e3;  // residuals in mm and mm/s
const NmpcRtiSettings kDefaults;
constexpr NumberKey kSampleTime{"sample_time_s", 0.02, Range::between(0.001, 0.2)};
constexpr NumberKey kHorizon{"horizon_s", 0.1, Range::between(0.001, 10.0)};
constexpr NumberKey kPositionWeight{"position_weight", 30.0, Range::positive(1e9)};
constexpr NumberKey kVelocityWeight{"velocity_weight", 0.01, Range::nonnegative(1e9)};
constexpr NumberKey kMoveWeight{"move_weight", 0.03, Range::positive(1e9)};
constexpr NumberKey kSpeedPenalty{"speed_penalty", 1e7, Range::positive(1e12)};
constexpr NumberKey kSpeedLimitDeg{"qdot_max_deg_s", 35.0, Range::positive(3600.0)};
constexpr NumberKey kSpeedLimitShare{"speed_limit_share", 0.75, Range::positive(1.0)};
constexpr int kMaxSteps = 400;

double elapsed_us(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

int NmpcRtiSettings::steps() const { return std::max(1, static_cast<int>(std::lround(horizon / sample_time))); }

NmpcRtiSettings read_nmpc_rti_settings(const ControllerSetup& setup) {
  const TableReader& r = setup.params;
  const int n = setup_joints(setup);
  NmpcRtiSettings s;
  s.sample_time = r.number(kSampleTime);
  s.horizon = r.number(kHorizon);
  if (s.horizon < s.sample_time) r.fail("horizon_s", fmt::format("must be at least sample_time_s ({})", s.sample_time));
  if (s.steps() > kMaxSteps)
    r.fail("horizon_s", fmt::format("is {} samples of {} s; at most {}", s.steps(), s.sample_time, kMaxSteps));
  s.blocks = static_cast<int>(r.integer("blocks", kDefaults.blocks, 1, kMaxSteps));
  if (s.blocks > s.steps())
    r.fail("blocks", fmt::format("must be at most the horizon's {} samples (horizon_s / sample_time_s)", s.steps()));
  s.position_weight = r.number(kPositionWeight);
  s.velocity_weight = r.number(kVelocityWeight);
  s.posture_weight = r.number("posture_weight", n > 3 ? kRtiRedundantPostureWeight : 0.0, Range::nonnegative(1e9));
  s.move_weight = r.number(kMoveWeight);
  s.speed_penalty = r.number(kSpeedPenalty);
  const double fallback = r.number(kSpeedLimitDeg) * kDegree;
  // The QP holds the speed at the sample instants only; within a held sample a joint that is
  // accelerating overshoots, so the QP plans under a share of the limit (as the approach does).
  s.qdot_max = (setup.joint_speed_limit > 0 ? setup.joint_speed_limit : fallback) * r.number(kSpeedLimitShare);
  s.speed_margin = r.boolean("speed_margin", kDefaults.speed_margin);
  s.speed_margin_samples = static_cast<int>(r.integer("speed_margin_samples", kDefaults.speed_margin_samples, 1, 1000));
  return s;
}

NmpcRtiController::NmpcRtiController(const ControllerSetup& setup, const NmpcRtiSettings& settings,
                                     std::unique_ptr<PredictionModel> model)
    : settings_(settings),
      model_(std::move(model)),
      path_(setup.path),
      errors_(setup.kinematics),
      n_(checked_joints(setup, model_.get())),
      steps_(settings.steps()),
      rest_q_(setup.rest_q.size() ? setup.rest_q : Eigen::VectorXd::Zero(n_)),
      voltage_limit_(setup.voltage_limit),
      block_of_step_(steps_),
      block_start_(settings.blocks),
      states_(steps_ + 1, Eigen::VectorXd::Zero(2 * n_)),
      sensitivities_(steps_ + 1, Eigen::MatrixXd::Zero(2 * n_, n_ * settings.blocks)),
      A_(Eigen::MatrixXd::Zero(2 * n_, 2 * n_)),
      B_(Eigen::MatrixXd::Zero(2 * n_, n_)),
      stage_rows_(6 + (settings.posture_weight > 0 ? n_ : 0)),
      qp_(n_ * settings.blocks + 1, 2 * n_ * steps_),
      solver_(n_ * settings.blocks + 1, 2 * n_ * steps_),
      step_(Eigen::VectorXd::Zero(n_ * settings.blocks + 1)),
      margin_(n_, settings.qdot_max, settings.speed_margin_samples),
      plan_(Eigen::VectorXd::Zero(n_ * settings.blocks)),
      u_last_(Eigen::VectorXd::Zero(n_)),
      x_(2 * n_),
      x_prev_(Eigen::VectorXd::Zero(2 * n_)),
      predicted_(2 * n_) {
  const int nb = settings_.blocks;
  if (nb < 1 || nb > steps_)
    throw std::invalid_argument(fmt::format("nmpc-rti: {} blocks for a horizon of {} samples", nb, steps_));
  if (!(settings_.move_weight > 0 && settings_.position_weight > 0 && settings_.velocity_weight >= 0 &&
        settings_.posture_weight >= 0 && settings_.speed_penalty > 0 && settings_.qdot_max > 0))
    throw std::invalid_argument("nmpc-rti: weights must be >= 0, move_weight, speed_penalty and the limit > 0");
  // The first block is the applied sample; the other N - 1 samples split as evenly as they go,
  // the shorter blocks first.
  block_start_[0] = 0;
  for (int b = 1; b < nb; ++b) block_start_[b] = 1 + static_cast<int>((static_cast<long>(steps_ - 1) * (b - 1)) / (nb - 1));
  for (int j = 0, b = 0; j < steps_; ++j) {
    while (b + 1 < nb && j >= block_start_[b + 1]) ++b;
    block_of_step_[j] = b;
  }
  // Before the model has been seen predicting, its speed error counts as the limit itself: the
  // first samples (from rest, the networks not yet adapted) keep to half the limit.
  if (settings_.speed_margin)
    for (int k = 0; k < settings_.speed_margin_samples; ++k)
      margin_.add(Eigen::VectorXd::Constant(n_, settings_.qdot_max), Eigen::VectorXd::Zero(n_));
  r_.setZero(steps_ * stage_rows_ + n_ * nb);
  G_.setZero(r_.size(), n_ * nb);
}

void NmpcRtiController::rollout(ConstVectorRef x0, const Eigen::VectorXd& U, bool with_sensitivities) {
  const int n = n_;
  states_[0] = x0;
  for (int j = 0; j < steps_; ++j) {
    const int b = block_of_step_[j];
    model_->step(states_[j], U.segment(n * b, n), states_[j + 1], with_sensitivities ? &A_ : nullptr,
                 with_sensitivities ? &B_ : nullptr);
    if (!with_sensitivities) continue;
    // S_{j+1} = A S_j + B on block b's columns; only blocks 0..b are non-zero.
    const int used = n * b;  // columns of the blocks before b (S_j is zero beyond block b)
    Eigen::MatrixXd& S = sensitivities_[j + 1];
    if (used > 0) S.leftCols(used).noalias() = A_ * sensitivities_[j].leftCols(used);
    S.middleCols(used, n).noalias() = A_ * sensitivities_[j].middleCols(used, n);
    S.middleCols(used, n) += B_;
  }
}

void NmpcRtiController::assemble(double t0, const Eigen::VectorXd& U, ConstVectorRef u_last, bool jacobian) {
  const int n = n_, nb = settings_.blocks;
  const double stage = 1.0 / std::sqrt(static_cast<double>(steps_));
  const double wp = kMm * std::sqrt(settings_.position_weight) * stage;
  const double wv = kMm * std::sqrt(settings_.velocity_weight) * stage;
  const double wq = std::sqrt(settings_.posture_weight) * stage;
  const double wu = std::sqrt(settings_.move_weight);
  if (jacobian) G_.setZero();
  for (int j = 1; j <= steps_; ++j) {
    const auto q = states_[j].head(n), qd = states_[j].tail(n);
    errors_.evaluate(q, qd, path_->sample(t0 + j * settings_.sample_time), jacobian && wv > 0);
    const int row = (j - 1) * stage_rows_;
    r_.segment<3>(row) = wp * errors_.position_error();
    r_.segment<3>(row + 3) = wv * errors_.velocity_error();
    if (stage_rows_ > 6) r_.segment(row + 6, n) = wq * (q - rest_q_);
    if (!jacobian) continue;
    // d r / d U = d r / d x_j S_j, S_j's blocks beyond j's being zero.
    const int cols = n * (block_of_step_[j - 1] + 1);
    const auto Sq = sensitivities_[j].topLeftCorner(n, cols), Sv = sensitivities_[j].bottomLeftCorner(n, cols);
    G_.block(row, 0, 3, cols).noalias() = wp * errors_.jacobian() * Sq;
    if (wv > 0) {
      G_.block(row + 3, 0, 3, cols).noalias() = wv * errors_.velocity_error_dq() * Sq;
      G_.block(row + 3, 0, 3, cols).noalias() += wv * errors_.jacobian() * Sv;
    }
    if (stage_rows_ > 6) G_.block(row + 6, 0, n, cols) = wq * Sq;
  }
  const int moves = steps_ * stage_rows_;
  for (int b = 0; b < nb; ++b) {
    r_.segment(moves + n * b, n) = wu * (U.segment(n * b, n) - (b ? U.segment(n * (b - 1), n) : u_last));
    if (!jacobian) continue;
    G_.block(moves + n * b, n * b, n, n).diagonal().setConstant(wu);
    if (b) G_.block(moves + n * b, n * (b - 1), n, n).diagonal().setConstant(-wu);
  }
}

double NmpcRtiController::cost(ConstVectorRef x0, double t0, const Eigen::VectorXd& U, ConstVectorRef u_last) {
  if (x0.size() != 2 * n_ || U.size() != plan_.size() || u_last.size() != n_)
    throw std::invalid_argument(fmt::format("nmpc-rti: x0, U, u_last have {}, {}, {} entries; expected {}, {}, {}",
                                            x0.size(), U.size(), u_last.size(), 2 * n_, plan_.size(), n_));
  rollout(x0, U, false);
  assemble(t0, U, u_last, false);
  return 0.5 * r_.squaredNorm();
}

const DenseQp& NmpcRtiController::linearise(ConstVectorRef x0, double t0, const Eigen::VectorXd& U,
                                            ConstVectorRef u_last) {
  if (x0.size() != 2 * n_ || U.size() != plan_.size() || u_last.size() != n_)
    throw std::invalid_argument(fmt::format("nmpc-rti: x0, U, u_last have {}, {}, {} entries; expected {}, {}, {}",
                                            x0.size(), U.size(), u_last.size(), 2 * n_, plan_.size(), n_));
  const int n = n_, nu = n_ * settings_.blocks;
  rollout(x0, U, true);
  assemble(t0, U, u_last, true);
  qp_.H.setZero();
  qp_.H.topLeftCorner(nu, nu).selfadjointView<Eigen::Lower>().rankUpdate(G_.transpose());
  qp_.H.topLeftCorner(nu, nu).triangularView<Eigen::StrictlyUpper>() =
      qp_.H.topLeftCorner(nu, nu).transpose().triangularView<Eigen::StrictlyUpper>();
  qp_.H(nu, nu) = settings_.speed_penalty;
  qp_.g.head(nu).noalias() = G_.transpose() * r_;
  qp_.g[nu] = settings_.speed_penalty;
  qp_.lower.head(nu) = (-voltage_limit_ - U.array()).matrix();
  qp_.upper.head(nu) = (voltage_limit_ - U.array()).matrix();
  qp_.lower[nu] = 0;
  qp_.upper[nu] = std::numeric_limits<double>::infinity();
  // Speed rows, two per joint and step: qdot + S dU - s <= limit, qdot + S dU + s >= -limit.
  const double inf = std::numeric_limits<double>::infinity();
  for (int j = 1; j <= steps_; ++j) {
    const int row = 2 * n * (j - 1);
    const auto Sv = sensitivities_[j].bottomRows(n);
    qp_.A.block(row, 0, n, nu) = Sv;
    qp_.A.block(row, nu, n, 1).setConstant(-1);
    qp_.A.block(row + n, 0, n, nu) = Sv;
    qp_.A.block(row + n, nu, n, 1).setConstant(1);
    const auto qd = states_[j].tail(n);
    const Eigen::VectorXd& limit = margin_.limits();
    qp_.constraint_upper.segment(row, n) = limit - qd;
    qp_.constraint_lower.segment(row, n).setConstant(-inf);
    qp_.constraint_lower.segment(row + n, n) = -limit - qd;
    qp_.constraint_upper.segment(row + n, n).setConstant(inf);
  }
  return qp_;
}

Eigen::VectorXd NmpcRtiController::predicted_speeds(ConstVectorRef x0, const Eigen::VectorXd& U) {
  rollout(x0, U, false);
  Eigen::VectorXd speeds(n_ * steps_);
  for (int j = 1; j <= steps_; ++j) speeds.segment(n_ * (j - 1), n_) = states_[j].tail(n_);
  return speeds;
}

Eigen::VectorXd NmpcRtiController::shifted(const Eigen::VectorXd& U) const {
  // Block b starts at step s_b; shifted by one sample it holds what step s_b + 1 held.
  Eigen::VectorXd out(U.size());
  for (int b = 0; b < settings_.blocks; ++b) {
    const int from = block_of_step_[std::min(block_start_[b] + 1, steps_ - 1)];
    out.segment(n_ * b, n_) = U.segment(n_ * from, n_);
  }
  return out.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
}

void NmpcRtiController::iterate(ConstVectorRef x0, double t0) {
  const int nu = n_ * settings_.blocks;
  const auto t_prepare = std::chrono::steady_clock::now();
  linearise(x0, t0, plan_, u_last_);
  cost_ = 0.5 * r_.squaredNorm();
  prepare_us_ = elapsed_us(t_prepare);
  const auto t_qp = std::chrono::steady_clock::now();
  QpResult result;
  fell_back_ = false;
  try {
    result = solver_.solve(qp_, step_);
  } catch (const std::exception&) {
    result.status = QpStatus::kInfeasible;
  }
  qp_status_ = static_cast<int>(result.status);
  qp_iterations_ = result.iterations;
  const bool usable = (result.status == QpStatus::kSolved || result.status == QpStatus::kIterationLimit) &&
                      step_.allFinite();
  if (usable) {
    plan_ = (plan_ + step_.head(nu)).cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
    slack_ = step_[nu];
    speed_multipliers_ = solver_.constraint_multipliers().cwiseAbs().sum();
  } else {
    fell_back_ = true;  // the linearisation point stays the plan
    ++fallbacks_;
    solver_.reset();
    slack_ = NAN, speed_multipliers_ = NAN;
  }
  qp_us_ = elapsed_us(t_qp);
}

Eigen::VectorXd NmpcRtiController::compute(const MeasuredState& measured) {
  if (measured.q.size() != n_ || measured.qdot.size() != n_)
    throw std::invalid_argument(fmt::format("nmpc-rti: measured q and qdot have {} and {} entries for an arm of {} joints",
                                            measured.q.size(), measured.qdot.size(), n_));
  x_ << measured.q, measured.qdot;
  const auto t_update = std::chrono::steady_clock::now();
  if (has_previous_) {
    if (settings_.speed_margin) {  // the model's error before it learns from this transition
      model_->step(x_prev_, u_last_, predicted_, nullptr, nullptr);
      margin_.add(x_.tail(n_), predicted_.tail(n_));
    }
    model_->observe(x_prev_, u_last_, x_);
  }
  update_us_ = elapsed_us(t_update);
  if (has_previous_) plan_ = shifted(plan_);
  iterate(x_, measured.time);
  u_last_ = plan_.head(n_);
  x_prev_ = x_;
  has_previous_ = true;
  return u_last_;
}

Diagnostics NmpcRtiController::diagnostics() const {
  Diagnostics list = {{"cost", "1", [this] { return cost_; }},
                      {"qp_status", "code", [this] { return static_cast<double>(qp_status_); }},
                      {"qp_iterations", "count", [this] { return static_cast<double>(qp_iterations_); }},
                      flag_diagnostic("fallback", fell_back_),
                      {"speed_slack", "rad/s", [this] { return slack_; }},
                      {"speed_multipliers", "1", [this] { return speed_multipliers_; }}};
  for (Diagnostic& d : model_->diagnostics()) list.push_back(std::move(d));
  return list;
}

void NmpcRtiController::summarise(const std::vector<double>&, const std::vector<std::vector<double>>& diagnostics,
                                  double, std::vector<std::pair<std::string, double>>& metrics) const {
  // Columns 3, 4, 5: fallback, speed_slack, speed_multipliers (diagnostics() order).
  double fallbacks = 0, slack = 0, multipliers = 0;
  for (const auto& d : diagnostics) {
    fallbacks += d[3] > 0;
    if (std::isfinite(d[4])) slack = std::max(slack, d[4]);
    if (std::isfinite(d[5])) multipliers = std::max(multipliers, d[5]);
  }
  metrics.emplace_back("solver_fallbacks", fallbacks);
  metrics.emplace_back("max_speed_slack_rad_s", slack);
  // Below speed_penalty, the soft limit was exact: the slack was used only where no input held it.
  metrics.emplace_back("max_speed_multiplier_sum", multipliers);
}

namespace {

// Every key of the table, for both prediction models: a key of one is no typo for the other.
struct RtiTable {
  NmpcRtiSettings optimiser;
  NeuralPredictionSettings neural;
  MujocoPredictionSettings oracle;
};
RtiTable read_rti_table(const ControllerSetup& setup) {
  RtiTable t;
  t.optimiser = read_nmpc_rti_settings(setup);
  t.neural = read_neural_prediction_settings(setup.params);
  // The oracle's integration step at most the sample (its default 10 ms exceeds a 1 ms sample).
  t.oracle = read_mujoco_prediction_settings(setup.params, t.optimiser.sample_time);
  t.oracle.timestep = std::min(t.oracle.timestep, t.optimiser.sample_time);
  return t;
}

}  // namespace

std::unique_ptr<Controller> make_neuro_nmpc_rti(const ControllerSetup& setup) {
  const RtiTable t = read_rti_table(setup);
  return std::make_unique<NmpcRtiController>(setup, t.optimiser, make_neural_prediction(setup, t.neural, t.optimiser.sample_time));
}

std::unique_ptr<Controller> make_model_nmpc_rti(const ControllerSetup& setup) {
  const RtiTable t = read_rti_table(setup);
  return std::make_unique<NmpcRtiController>(
      setup, t.optimiser,
      std::make_unique<MujocoPrediction>(setup.nominal_model, t.optimiser.sample_time, t.oracle.timestep));
}

}  // namespace armsim
