#include <armsim/controllers/adaptive.h>

#include <Eigen/Cholesky>
#include <fmt/format.h>
#include <stdexcept>
#include <string>

namespace armsim {
namespace {

// A scale for the payload's weight in the adaptation gain, whatever the model's gravity.
constexpr double kStandardGravity = 9.81;  // m/s^2

// The nominal arm carrying only a 1 kg payload: every other body massless, no armature, no
// friction, so that its torques are the payload's own.
ModelPtr payload_only_model(const mjModel* nominal) {
  ModelPtr m = copy_model(nominal);
  for (int b = 0; b < m->nbody; ++b) {
    m->body_mass[b] = 0;
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] = 0;
  }
  for (int i = 0; i < m->nv; ++i) m->dof_armature[i] = m->dof_damping[i] = m->dof_frictionloss[i] = 0;
  set_payload_mass(m.get(), 1.0);
  return m;
}

}  // namespace

AdaptiveRegressor::AdaptiveRegressor(const mjModel* nominal)
    : joints_(nominal->nv), payload_model_(payload_only_model(nominal)), payload_data_(make_data(payload_model_.get())) {}

void AdaptiveRegressor::compute(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, const Eigen::VectorXd& qdot_r,
                                const Eigen::VectorXd& qddot_r, Eigen::MatrixXd& Y) {
  Y.setZero(joints_, parameters());
  // M_p qdd_r + C_p(q, qd) qd_r + g_p = [M_p qdd_r + C_p(q, qd) qd + g_p] - C_p(q, qd) (qd - qd_r).
  const mjModel* m = payload_model_.get();
  mjData* d = payload_data_.get();
  Y.col(0) = nominal_joint_torques(m, d, q, qdot, qddot_r) - coriolis_product(m, d, q, qdot, qdot - qdot_r);
  Y.rightCols(joints_).setIdentity();
}

Eigen::MatrixXd AdaptiveRegressor::payload_inertia(const Eigen::VectorXd& q) {
  return joint_space_inertia(payload_model_.get(), payload_data_.get(), q);
}

AdaptiveController::AdaptiveController(const ControllerSetup& s)
    : model_(s.nominal_model),
      data_(make_data(s.nominal_model)),
      lambda_(s.params.number(kLambda)),
      kd_(s.params.number(kKd)),
      gamma_payload_(s.params.number(kGammaPayload)),
      gamma_offset_(s.params.number(kGammaOffset)),
      max_payload_(s.params.number(kMaxPayload)),
      sample_time_(s.params.number(kMillisecondSampleTime)),
      task_(s),
      regressor_(s.nominal_model) {
  // Gains normalised at the path's start posture (see the header).
  const int n = regressor_.joints();
  const Eigen::VectorXd& q0 = task_.reference().q;
  const std::vector<MotorParams>& motors = task_.motors();
  Eigen::MatrixXd damping = kd_ * joint_space_inertia(model_, data_.get(), q0);
  for (int i = 0; i < n; ++i) damping(i, i) += motors[i].joint_damping();
  const Eigen::MatrixXd mobility = damping.ldlt().solve(Eigen::MatrixXd::Identity(n, n));  // D^-1
  const double payload_weight = kStandardGravity * kStandardGravity * (mobility * regressor_.payload_inertia(q0)).trace() / 3;
  if (!(payload_weight > 0)) throw std::invalid_argument("adaptive: the payload does not move with the joints");
  gamma_.resize(regressor_.parameters());
  gamma_[0] = gamma_payload_ / payload_weight;
  for (int i = 0; i < n; ++i) gamma_[1 + i] = gamma_offset_ / mobility(i, i);

  lower_.resize(regressor_.parameters());
  upper_.resize(regressor_.parameters());
  lower_[0] = 0;
  upper_[0] = max_payload_;
  for (int i = 0; i < n; ++i) {
    upper_[1 + i] = motors[i].joint_stall_torque(task_.voltage_limit());
    lower_[1 + i] = -upper_[1 + i];
  }
  estimate_ = Eigen::VectorXd::Zero(regressor_.parameters());
}

std::string AdaptiveController::summary() {
  return fmt::format("adaptive computed torque (Slotine-Li): ctc's nominal model plus on-line payload mass and joint "
                     "torque offsets; lambda {}, kd {} (x M), gamma {} / {}, {}",
                     kLambda.fallback, kKd.fallback, kGammaPayload.fallback, kGammaOffset.fallback,
                     sample_rate_text(kMillisecondSampleTime.fallback));
}

Eigen::VectorXd AdaptiveController::compute(const MeasuredState& x) {
  const JointReference& reference = task_.reference_at(x);
  const Eigen::VectorXd qdot_r = reference.qdot - lambda_ * (x.q - reference.q);
  const Eigen::VectorXd qddot_r = reference.qddot - lambda_ * (x.qdot - reference.qdot);
  const Eigen::VectorXd s = x.qdot - qdot_r;
  regressor_.compute(x.q, x.qdot, qdot_r, qddot_r, Y_);
  // One forward-Euler step of the adaptation, then back into the box. Held while the last voltages
  // were saturated: the torque asked for was not delivered, so s says nothing about theta (this
  // keeps the initial reach from winding the estimates up).
  if (!saturated_)
    estimate_ = (estimate_ - sample_time_ * gamma_.cwiseProduct(Y_.transpose() * s)).cwiseMax(lower_).cwiseMin(upper_);
  const Eigen::VectorXd qddot_cmd = qddot_r - kd_ * s;
  const Eigen::VectorXd tau = nominal_joint_torques(model_, data_.get(), x.q, x.qdot, qddot_cmd, &qdot_r) -
                              coriolis_product(model_, data_.get(), x.q, x.qdot, s) + Y_ * estimate_;
  // The motor's back-EMF and viscous torque compensated along qd_r, not qd (Slotine-Li's viscous
  // friction): the motors' own damping then acts on s, as further passive damping.
  return task_.clipped(voltages_for_joint_torques(task_.motors(), tau, qdot_r), saturated_);
}

Diagnostics AdaptiveController::diagnostics() const {
  Diagnostics list{{"payload_kg_est", "kg", [this] { return estimate_[0]; }}};
  for (int i = 1; i <= regressor_.joints(); ++i)
    list.push_back({"offset" + std::to_string(i) + "_nm", "N m", [this, i] { return estimate_[i]; }});
  list.push_back(flag_diagnostic("saturated", saturated_));
  return list;
}

void AdaptiveController::summarise(const std::vector<double>& /*sample_times*/,
                                   const std::vector<std::vector<double>>& diagnostics, double /*reach_time*/,
                                   std::vector<std::pair<std::string, double>>& metrics) const {
  if (!diagnostics.empty()) metrics.emplace_back("payload_estimate_end_kg", diagnostics.back()[0]);
  task_.summarise(metrics);
}

}  // namespace armsim
