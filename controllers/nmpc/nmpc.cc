#include <armsim/controllers/nmpc/nmpc.h>

#include <fmt/format.h>
#include <mujoco/mujoco.h>
#include <nlopt.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <armsim/arm/chain_kinematics.h>
#include <armsim/arm/dynamics.h>
#include <armsim/core/units.h>

namespace armsim {
namespace {

constexpr double kDeg = kDegree;

// phi(D) of eq. (12) and its derivative. Clipped below at 0 only: clipping at 1 as well would make
// the cost flat, and its gradient zero, whenever an error exceeds the range (e.g. at the start,
// far from the path), stalling any gradient-based solver; above the range the map continues.
struct Normalised {
  double value, slope;
};
Normalised normalise(double d, double d_min, double d_max) {
  const double lo = std::exp(d_min), span = std::exp(d_max) - lo;
  const double v = (std::exp(d) - lo) / span;
  if (v <= 0) return {0, 0};
  return {v, std::exp(d) / span};
}

int index_of(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

double elapsed_us(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - since).count();
}

// The roll-out's sensitivity update A S_j, the NMPC's largest product, on the arms whose state
// size is known at compile time (the paper's arm, the PUMA): about twice as fast as Eigen's
// dynamic gemm at these sizes.
namespace sensitivity {

// out's first m columns = A times S's (R x R times R x m) for R known at compile time, in
// registers and without gemm's packing.
template <int R>
void mul_fixed(const double* A, const double* S, Eigen::Index m, double* out) {
  for (Eigen::Index j = 0; j < m; ++j) {
    double acc[R] = {};
    const double* s = S + j * R;
    for (int k = 0; k < R; ++k) {
      const double* a = A + k * R;
      const double sk = s[k];
      for (int i = 0; i < R; ++i) acc[i] += a[i] * sk;
    }
    std::copy(acc, acc + R, out + j * R);
  }
}

// out = A S (A 2n x 2n, S and out 2n x n Nc), of which only the first m columns of S may be
// non-zero: the other columns of out are left as they are (zero, as allocated).
void mul_into(const Eigen::MatrixXd& A, const Eigen::MatrixXd& S, Eigen::Index m, Eigen::MatrixXd& out) {
  switch (A.rows()) {
    case 6: {
      using Block6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;
      Eigen::Map<Block6>(out.data(), 6, m).noalias() =
          Eigen::Map<const Eigen::Matrix<double, 6, 6>>(A.data()) * Eigen::Map<const Block6>(S.data(), 6, m);
      return;
    }
    case 12: return mul_fixed<12>(A.data(), S.data(), m, out.data());
    default: out.leftCols(m).noalias() = A * S.leftCols(m);
  }
}

}  // namespace sensitivity

nlopt::algorithm algorithm_named(const TableReader& r, const std::string& name) {
  if (name == "slsqp") return nlopt::LD_SLSQP;
  if (name == "mma") return nlopt::LD_MMA;
  if (name == "ccsaq") return nlopt::LD_CCSAQ;
  if (name == "cobyla") return nlopt::LN_COBYLA;
  r.fail("algorithm", "unknown algorithm '" + name + "' (known: slsqp, mma, ccsaq, cobyla)");
}

}  // namespace

NmpcSettings read_nmpc_settings(const TableReader& r, int joints, const NmpcSettings& defaults) {
  NmpcSettings s = defaults;
  s.posture_weight = joints > 3 ? kRedundantPostureScale : 0.0;
  s.prediction_horizon = static_cast<int>(r.integer("prediction_horizon", s.prediction_horizon, 1, 50));
  s.control_horizon = static_cast<int>(r.integer("control_horizon", s.control_horizon, 1, 50));
  if (s.control_horizon > s.prediction_horizon)
    r.fail("control_horizon", "must be between 1 and prediction_horizon");
  s.sample_time = r.number("sample_time_s", s.sample_time, Range::positive(10.0));
  s.switch_distance = r.number("switch_distance_m", s.switch_distance, Range::nonnegative(1.0));
  const Eigen::VectorXd far = r.vector("weights_far", Eigen::Vector2d(s.q_far, s.r_far), Range::nonnegative(1e6));
  const Eigen::VectorXd near = r.vector("weights_near", Eigen::Vector2d(s.q_near, s.r_near), Range::nonnegative(1e6));
  s.q_far = far[0], s.r_far = far[1], s.q_near = near[0], s.r_near = near[1];
  const Eigen::VectorXd dp = r.vector("dp_range_m", Eigen::Vector2d(s.dp_min, s.dp_max));
  const Eigen::VectorXd dv = r.vector("dv_range_mps", Eigen::Vector2d(s.dv_min, s.dv_max));
  if (!(dp[0] >= 0 && dp[1] > dp[0] && dp[1] <= 10)) r.fail("dp_range_m", "must be [min, max] with 0 <= min < max <= 10");
  if (!(dv[0] >= 0 && dv[1] > dv[0] && dv[1] <= 10)) r.fail("dv_range_mps", "must be [min, max] with 0 <= min < max <= 10");
  s.dp_min = dp[0], s.dp_max = dp[1], s.dv_min = dv[0], s.dv_max = dv[1];
  s.qdot_max = r.number("qdot_max_deg_s", s.qdot_max / kDeg, Range::positive(3600.0)) * kDeg;
  s.algorithm = r.string("algorithm", s.algorithm);
  algorithm_named(r, s.algorithm);
  s.max_evaluations = static_cast<int>(r.integer("max_evaluations", s.max_evaluations, 1, 1000000));
  s.max_time = r.number("max_time_s", s.max_time, Range::nonnegative(60.0));
  s.xtol_rel = r.number("xtol_rel", s.xtol_rel, Range::positive(1.0));
  s.ftol_rel = r.number("ftol_rel", s.ftol_rel, Range::positive(1.0));
  s.posture_weight = r.number("posture_weight", s.posture_weight, Range::nonnegative(1e6));
  s.offset_free = r.boolean("offset_free", s.offset_free);
  s.offset_filter = r.number("offset_filter", s.offset_filter, Range::positive(1.0));
  s.speed_margin = r.boolean("speed_margin", s.speed_margin);
  s.speed_margin_samples = static_cast<int>(r.integer("speed_margin_samples", s.speed_margin_samples, 1, 1000));
  return s;
}

int checked_joints(const ControllerSetup& setup, const PredictionModel* model) {
  if (!setup.kinematics) throw std::invalid_argument("NMPC: the controller setup has no arm kinematics");
  if (!model) throw std::invalid_argument("NMPC: no prediction model");
  if (!setup.path) throw std::invalid_argument("NMPC: the controller setup has no path");
  const int n = setup.kinematics->joints();
  auto differs = [n](const char* what, long count) {
    return std::invalid_argument(fmt::format(
        "NMPC: the arm's kinematics has {} joints but {} has {}", n, what, count));
  };
  if (n < 1) throw std::invalid_argument(fmt::format("NMPC: the arm's kinematics has {} joints", n));
  if (!setup.nominal_model) throw std::invalid_argument("NMPC: the controller setup has no nominal model");
  if (setup.nominal_model->nu != n) throw differs("the nominal model's actuators (nu)", setup.nominal_model->nu);
  if (setup.nominal_model->nv != n) throw differs("the nominal model's degrees of freedom (nv)", setup.nominal_model->nv);
  if (static_cast<long>(setup.motors.size()) != n) throw differs("the motor list", static_cast<long>(setup.motors.size()));
  if (model->joints() != n) throw differs("the prediction model", model->joints());
  if (setup.rest_q.size() != 0 && setup.rest_q.size() != n) throw differs("the rest posture rest_q", setup.rest_q.size());
  return n;
}

SpeedMargin::SpeedMargin(int joints, double limit, int samples)
    : limit_(limit), samples_(static_cast<size_t>(samples)), limits_(Eigen::VectorXd::Constant(joints, limit)) {}

void SpeedMargin::add(ConstVectorRef measured_qdot, ConstVectorRef predicted_qdot) {
  // No allocation once the ring is full: the slots are reused.
  Eigen::VectorXd& slot = errors_.size() < samples_ ? errors_.emplace_back(limits_.size()) : errors_[next_++ % errors_.size()];
  slot = (measured_qdot - predicted_qdot).cwiseAbs();
  for (Eigen::Index i = 0; i < limits_.size(); ++i) {
    double margin = 0;
    for (const Eigen::VectorXd& e : errors_) margin = std::max(margin, e[i]);
    limits_[i] = std::max(limit_ - margin, 0.5 * limit_);
  }
}

NmpcController::NmpcController(const ControllerSetup& setup, const NmpcSettings& settings,
                               std::unique_ptr<PredictionModel> model)
    : settings_(settings),
      model_(std::move(model)),
      path_(setup.path),
      kinematics_(setup.kinematics),
      n_(checked_joints(setup, model_.get())),
      rest_q_(setup.rest_q.size() ? setup.rest_q : Eigen::VectorXd::Zero(n_)),
      voltage_limit_(setup.voltage_limit),
      algorithm_(algorithm_named(setup.params, settings.algorithm)),
      states_(settings.prediction_horizon + 1, Eigen::VectorXd::Zero(2 * n_)),
      sensitivities_(settings.prediction_horizon + 1, Eigen::MatrixXd::Zero(2 * n_, n_ * settings.control_horizon)),
      A_(Eigen::MatrixXd::Zero(2 * n_, 2 * n_)),
      B_(Eigen::MatrixXd::Zero(2 * n_, n_)),
      references_(settings.prediction_horizon + 1),
      errors_(kinematics_),
      stage_gradient_(2 * n_),
      x0_(Eigen::VectorXd::Zero(2 * n_)),
      cached_u_(n_ * settings.control_horizon),
      cached_gradient_(n_ * settings.control_horizon),
      cached_speeds_(n_ * settings.prediction_horizon),
      cached_speed_jacobian_(n_ * settings.prediction_horizon, n_ * settings.control_horizon),
      plan_(Eigen::VectorXd::Zero(n_ * settings.control_horizon)),
      shifted_(n_ * settings.control_horizon),
      solution_(n_ * settings.control_horizon),
      speeds_(n_ * settings.prediction_horizon),
      x_(2 * n_),
      u_buffer_(n_ * settings.control_horizon),
      lower_(n_ * settings.control_horizon, -setup.voltage_limit),
      upper_(n_ * settings.control_horizon, setup.voltage_limit),
      tolerances_(n_ * settings.prediction_horizon, settings.constraint_tolerance),
      initial_step_(n_ * settings.control_horizon, 1.0),
      x_prev_(Eigen::VectorXd::Zero(2 * n_)),
      u_prev_(Eigen::VectorXd::Zero(n_)),
      offset_(Eigen::VectorXd::Zero(2 * n_)),
      predicted_now_(Eigen::VectorXd::Zero(2 * n_)),
      margin_(n_, settings.qdot_max, settings.speed_margin_samples) {
  if (!(settings_.posture_weight >= 0))
    throw std::invalid_argument("NMPC: posture_weight must be >= 0");
  // The arm's own posture weights (dynamics.h); on a non-redundant arm the term is off and unused.
  if (n_ > 3) {
    posture_joint_weights_ = posture_weights(setup.nominal_model, rest_q_);
    update_posture_metric(rest_q_);
  }
}

void NmpcController::update_posture_metric(ConstVectorRef q) {
  Eigen::Matrix3Xd& J = posture_jacobian_;
  J.resize(3, n_);
  kinematics_->jacobian(q, J);
  // N = I - J^+ J, J^+ = J^T (J J^T)^-1, regularised at a singularity.
  Eigen::Matrix3d JJt = J * J.transpose();
  JJt.diagonal().array() += 1e-12 * std::max(JJt.trace(), 1e-300);
  const Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n_, n_) - J.transpose() * JJt.ldlt().solve(J);
  posture_metric_ = N.transpose() * posture_joint_weights_.asDiagonal() * N;
}

double NmpcController::stage_cost(ConstVectorRef x, const PathSample& ref, Eigen::RowVectorXd* gradient) {
  const int n = n_;
  const auto q = x.head(n), qd = x.tail(n);
  // The partials d J / d q serve the velocity term's gradient only.
  EndEffectorError& e = errors_;
  e.evaluate(q, qd, ref, gradient && r_ > 0);
  const Eigen::Vector3d& dp_vec = e.position_error();
  const Eigen::Vector3d& dv_vec = e.velocity_error();
  const double dp = dp_vec.norm(), dv = dv_vec.norm();
  const Normalised fp = normalise(dp, settings_.dp_min, settings_.dp_max);
  const Normalised fv = normalise(dv, settings_.dv_min, settings_.dv_max);
  double cost = q_ * fp.value + r_ * fv.value;
  const double wp = settings_.posture_weight;
  const bool posture = wp > 0 && posture_metric_.size() != 0;
  if (posture) cost += wp * (q - rest_q_).dot(posture_metric_ * (q - rest_q_));
  if (!gradient) return cost;
  Eigen::RowVectorXd& g = *gradient;
  g.setZero();
  if (q_ > 0 && fp.slope > 0 && dp > 1e-12) g.head(n).noalias() += (q_ * fp.slope / dp) * dp_vec.transpose() * e.jacobian();
  if (r_ > 0 && fv.slope > 0 && dv > 1e-12) {
    const Eigen::RowVector3d w = r_ * fv.slope / dv * dv_vec.transpose();
    g.head(n).noalias() += w * e.velocity_error_dq();
    g.segment(n, n).noalias() += w * e.jacobian();
  }
  // d/dq of wp (q - q_rest)^T P (q - q_rest), P symmetric.
  if (posture) g.head(n) += (2 * wp) * (posture_metric_ * (q - rest_q_)).transpose();
  return cost;
}

void NmpcController::rollout(ConstVectorRef x0, const Eigen::VectorXd& U, bool with_sensitivities) {
  const int nc = settings_.control_horizon, n = n_;
  states_[0] = x0;
  for (int j = 0; j < settings_.prediction_horizon; ++j) {
    const int block = std::min(j, nc - 1);  // moves after Nc repeat the last one
    model_->step(states_[j], U.segment(n * block, n), states_[j + 1], with_sensitivities ? &A_ : nullptr,
                 with_sensitivities ? &B_ : nullptr);
    if (settings_.offset_free) states_[j + 1] += offset_;  // a constant: A and B are unchanged
    if (with_sensitivities) {
      // S_j depends on the first min(j, Nc) moves only: its other columns are zero (as allocated)
      // and A S_j needs only the first ones (none for S_0 = 0).
      if (j > 0) sensitivity::mul_into(A_, sensitivities_[j], n * std::min(j, nc), sensitivities_[j + 1]);
      auto move = sensitivities_[j + 1].middleCols(n * block, n);  // d x_{j+1} / d u_block
      if (j < nc)
        move = B_;  // u_j's first appearance: A S_j has zeros there
      else
        move += B_;
    }
  }
}

void NmpcController::sample_references(double t0) {
  if (t0 == references_t0_) return;
  for (int j = 1; j <= settings_.prediction_horizon; ++j) references_[j] = path_->sample(t0 + j * settings_.sample_time);
  references_t0_ = t0;
}

double NmpcController::plan_cost(ConstVectorRef x0, double t0, const Eigen::VectorXd& U, Eigen::VectorXd* gradient) {
  if (x0.size() != 2 * n_ || U.size() != decision_variables())
    throw std::invalid_argument(fmt::format("NMPC plan_cost: x0 has {} entries and U {}; expected {} and {}", x0.size(),
                                            U.size(), 2 * n_, decision_variables()));
  sample_references(t0);
  rollout(x0, U, gradient != nullptr);
  if (gradient) gradient->setZero(U.size());
  double cost = 0;
  for (int j = 1; j <= settings_.prediction_horizon; ++j) {
    cost += stage_cost(states_[j], references_[j], gradient ? &stage_gradient_ : nullptr);
    if (gradient) gradient->noalias() += (stage_gradient_ * sensitivities_[j]).transpose();
  }
  return cost;
}

void NmpcController::collect_speeds(Eigen::VectorXd& speeds, Eigen::MatrixXd* jacobian) const {
  const int np = settings_.prediction_horizon, n = n_;
  speeds.resize(n * np);
  if (jacobian) jacobian->resize(n * np, n * settings_.control_horizon);
  for (int j = 1; j <= np; ++j) {
    speeds.segment(n * (j - 1), n) = states_[j].tail(n);
    if (jacobian) jacobian->middleRows(n * (j - 1), n) = sensitivities_[j].bottomRows(n);
  }
}

Eigen::VectorXd NmpcController::predicted_speeds(ConstVectorRef x0, const Eigen::VectorXd& U, Eigen::MatrixXd* jac) {
  if (x0.size() != 2 * n_ || U.size() != decision_variables())
    throw std::invalid_argument(fmt::format("NMPC predicted_speeds: x0 has {} entries and U {}; expected {} and {}",
                                            x0.size(), U.size(), 2 * n_, decision_variables()));
  rollout(x0, U, jac != nullptr);
  Eigen::VectorXd speeds;
  collect_speeds(speeds, jac);
  return speeds;
}

void NmpcController::evaluate_cached(const double* u, unsigned n, bool with_gradients) {
  const Eigen::Map<const Eigen::VectorXd> U(u, n);
  if (cache_valid_ && cached_u_ == U && (cache_has_gradients_ || !with_gradients)) return;
  cached_u_ = U;  // plan_cost takes a VectorXd: the cache holds the point (no allocation: same size)
  // plan_cost leaves the roll-out (and its sensitivities, with gradients) in states_.
  cached_cost_ = plan_cost(x0_, t0_, cached_u_, with_gradients ? &cached_gradient_ : nullptr);
  collect_speeds(cached_speeds_, with_gradients ? &cached_speed_jacobian_ : nullptr);
  cache_valid_ = true;
  cache_has_gradients_ = with_gradients;
}

double NmpcController::nlopt_cost(unsigned n, const double* u, double* grad, void* self) {
  auto* c = static_cast<NmpcController*>(self);
  c->evaluate_cached(u, n, grad != nullptr);
  if (grad) Eigen::Map<Eigen::VectorXd>(grad, n) = c->cached_gradient_;
  return c->cached_cost_;
}

// |qdot(k+j|k)_i| <= qdot_max on every joint i as n Np smooth constraints qdot^2 - qdot_max^2 <= 0
// (half the rows of the +-qdot pairs, which is what SLSQP's subproblem cost grows with), scaled by
// 1 / qdot_max so that they read in rad/s near the bound.
void NmpcController::nlopt_speed_constraint(unsigned m, double* result, unsigned n, const double* u, double* grad,
                                            void* self) {
  auto* c = static_cast<NmpcController*>(self);
  c->evaluate_cached(u, n, grad != nullptr);
  const Eigen::Index joints = c->n_;
  for (unsigned i = 0; i < m; ++i) {
    const double w = c->cached_speeds_[i], max = c->margin_.limits()[i % joints];  // rows: joints of stage 1, 2, ...
    result[i] = (w * w - max * max) / (2 * max);
  }
  if (grad) {  // row-major m x n
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> G(grad, m, n);
    for (unsigned i = 0; i < m; ++i)
      G.row(i) = (c->cached_speeds_[i] / c->margin_.limits()[i % joints]) * c->cached_speed_jacobian_.row(i);
  }
}

Eigen::VectorXd NmpcController::compute(const MeasuredState& measured) {
  if (measured.q.size() != n_ || measured.qdot.size() != n_)
    throw std::invalid_argument(fmt::format("NMPC: measured q and qdot have {} and {} entries for an arm of {} joints",
                                            measured.q.size(), measured.qdot.size(), n_));
  Eigen::VectorXd& x = x_;
  x << measured.q, measured.qdot;
  const int nc = settings_.control_horizon, n = n_ * nc;

  // Adapt the prediction model to what the last move really did.
  const auto t_update = std::chrono::steady_clock::now();
  if (has_previous_) {
    if (settings_.speed_margin) {
      // The model's one-step speed error before it learns from this transition.
      model_->step(x_prev_, u_prev_, predicted_now_, nullptr, nullptr);
      margin_.add(x.tail(n_), predicted_now_.tail(n_));
    }
    model_->observe(x_prev_, u_prev_, x);
    if (settings_.offset_free) {
      model_->step(x_prev_, u_prev_, predicted_now_, nullptr, nullptr);
      offset_ += settings_.offset_filter * ((x - predicted_now_) - offset_);
    }
  }
  update_us_ = elapsed_us(t_update);

  // Eq. (41): far from the path, position only; near it, velocity only.
  const PathSample now = path_->sample(measured.time);
  const double dp_now = (kinematics_->position(measured.q) - now.position).norm();
  const bool far = dp_now >= settings_.switch_distance;
  q_ = far ? settings_.q_far : settings_.q_near;
  r_ = far ? settings_.r_far : settings_.r_near;
  if (posture_joint_weights_.size() != 0) update_posture_metric(measured.q);

  // Warm start: the previous plan shifted by one sample (its last move repeated).
  shifted_ = plan_;
  if (nc > 1) shifted_.head(n - n_) = plan_.tail(n - n_);
  shifted_ = shifted_.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);

  x0_ = x;
  t0_ = measured.time;
  cache_valid_ = false;
  const auto t_solve = std::chrono::steady_clock::now();
  nlopt::opt opt(static_cast<nlopt::algorithm>(algorithm_), n);
  opt.set_lower_bounds(lower_);
  opt.set_upper_bounds(upper_);
  opt.set_min_objective(&NmpcController::nlopt_cost, this);
  opt.add_inequality_mconstraint(&NmpcController::nlopt_speed_constraint, this, tolerances_);
  opt.set_maxeval(settings_.max_evaluations);
  if (settings_.max_time > 0) opt.set_maxtime(settings_.max_time);
  opt.set_xtol_rel(settings_.xtol_rel);
  opt.set_ftol_rel(settings_.ftol_rel);
  if (algorithm_ == nlopt::LN_COBYLA) opt.set_initial_step(initial_step_);

  std::copy(shifted_.data(), shifted_.data() + n, u_buffer_.begin());
  double best = NAN;
  fell_back_ = false;
  try {
    status_ = static_cast<int>(opt.optimize(u_buffer_, best));
  } catch (const std::exception&) {
    status_ = static_cast<int>(nlopt::FAILURE);
  }
  evaluations_ = opt.get_numevals();
  solution_ = Eigen::Map<const Eigen::VectorXd>(u_buffer_.data(), n);
  if (status_ < 0 || !solution_.allFinite() || !std::isfinite(best)) {
    fell_back_ = true;
    ++fallbacks_;
    solution_ = shifted_;
  }
  solution_ = solution_.cwiseMax(-voltage_limit_).cwiseMin(voltage_limit_);
  solve_us_ = elapsed_us(t_solve);

  cache_valid_ = false;  // plan_cost below overwrites the roll-out storage
  // Diagnostics of the applied plan: V(k) = J*, the bound (39) L_Np - L_1 on dV, the predicted
  // speed-constraint violation.
  previous_cost_ = cost_;
  cost_ = plan_cost(x, measured.time, solution_, nullptr);
  const int np = settings_.prediction_horizon;
  bound_ = stage_cost(states_[np], references_[np], nullptr) - stage_cost(states_[1], references_[1], nullptr);
  collect_speeds(speeds_, nullptr);
  violation_ = std::max(0.0, speeds_.cwiseAbs().maxCoeff() - settings_.qdot_max);

  plan_ = solution_;
  x_prev_ = x;
  u_prev_ = solution_.head(n_);
  has_previous_ = true;
  return u_prev_;
}

// The cost and its bound weigh squared errors in m and m/s and voltages in V: no single unit.
Diagnostics NmpcController::diagnostics() const {
  Diagnostics list = {{"cost", "1", [this] { return cost_; }},
                      {"delta_v", "1", [this] { return cost_ - previous_cost_; }},
                      {"bound", "1", [this] { return bound_; }},
                      {"q_weight", "1", [this] { return q_; }},
                      {"r_weight", "1", [this] { return r_; }},
                      {"solver_status", "code", [this] { return static_cast<double>(status_); }},
                      {"evaluations", "count", [this] { return static_cast<double>(evaluations_); }},
                      flag_diagnostic("fallback", fell_back_),
                      {"speed_violation", "rad/s", [this] { return violation_; }}};
  for (Diagnostic& d : model_->diagnostics()) list.push_back(std::move(d));
  return list;
}

// Figures the paper reports from an NMPC's diagnostics: how often dV(k) <= 0 after the transition
// (figs. 12-13), how often the solver fell back, the worst predicted constraint violation.
void NmpcController::summarise(const std::vector<double>& sample_times, const std::vector<std::vector<double>>& diagnostics,
                               double reach, std::vector<std::pair<std::string, double>>& metrics) const {
  std::vector<std::string> names;
  for (const Diagnostic& d : this->diagnostics()) names.push_back(d.name);
  const int dv = index_of(names, "delta_v"), fb = index_of(names, "fallback"), viol = index_of(names, "speed_violation");
  const int bound = index_of(names, "bound");
  if (dv >= 0) {
    long after = 0, nonpositive = 0;
    for (size_t i = 0; i < diagnostics.size(); ++i) {
      const double v = diagnostics[i][dv];
      if (sample_times[i] < reach || !std::isfinite(v)) continue;
      ++after;
      nonpositive += v <= 0;
    }
    metrics.emplace_back("samples_after_reach", static_cast<double>(after));
    metrics.emplace_back("fraction_delta_v_nonpositive_after_reach", after ? double(nonpositive) / after : NAN);
    long before = 0, decreasing = 0, within_bound = 0, all = 0;
    for (size_t i = 0; i < diagnostics.size(); ++i) {
      const double v = diagnostics[i][dv];
      if (!std::isfinite(v)) continue;
      ++all;
      // Eq. (39) bounds dV(k) by L_Np - L_0 of the previous sample's plan.
      if (bound >= 0 && i > 0 && v <= diagnostics[i - 1][bound] + 1e-12) ++within_bound;
      if (sample_times[i] < reach) ++before, decreasing += v <= 0;
    }
    metrics.emplace_back("fraction_delta_v_nonpositive_before_reach", before ? double(decreasing) / before : NAN);
    if (bound >= 0) metrics.emplace_back("fraction_delta_v_within_bound_39", all ? double(within_bound) / all : NAN);
  }
  if (fb >= 0) {
    double count = 0;
    for (const auto& d : diagnostics) count += d[fb] > 0;
    metrics.emplace_back("solver_fallbacks", count);
  }
  if (viol >= 0) {
    double worst = 0;
    for (const auto& d : diagnostics) worst = std::max(worst, d[viol]);
    metrics.emplace_back("max_predicted_speed_violation_rad_s", worst);
  }
}

}  // namespace armsim
