// Adaptive computed torque (Slotine & Li, 1987): the nominal model's computed torque plus on-line
// estimates of what the nominal model lacks, a payload mass at the end-effector and a constant
// torque offset per joint.
//
// Law. With q_d, qd_d, qdd_d the joint reference from inverse kinematics (joint_reference), the
// error e = q - q_d, the reference velocity qd_r = qd_d - lambda e, qdd_r = qdd_d - lambda (qd - qd_d)
// and the sliding variable s = qd - qd_r = (qd - qd_d) + lambda e:
//   tau = M(q) (qdd_r - kd s) + C(q, qd) qd_r + g(q) + f(qd, qd_r) + Y(q, qd, qd_r, qdd_r) theta^,
//   d theta^ / dt = -Gamma Y^T s, projected onto the box of plausible parameters,
// M, C, g and the friction f those of the nominal MuJoCo model, C in the Christoffel form
// (coriolis_product: C qd_r by polarisation of RNE) so that dM/dt - 2C is skew-symmetric. Then
// tau = nominal_joint_torques(q, qd, qdd_r - kd s) - C(q, qd) s + Y theta^, since
// nominal_joint_torques gives M qdd + C(q, qd) qd + g + f and qd - qd_r = s; dry friction is
// compensated along qd_r, the motion the loop wants (as ctc does along its own).
//
// Why it converges. If the plant is the nominal model plus Y theta (theta the true parameters),
// the closed loop is M s' + C s = -kd M s + Y (theta^ - theta); V = s^T M s / 2 +
// (theta^ - theta)^T Gamma^-1 (theta^ - theta) / 2 has dV/dt = -kd s^T M s <= 0 by the skew
// symmetry, so s -> 0 and then e -> 0 (e' = -lambda e + s). The damping kd M(q) is the nominal
// inertia times a rate, so that one kd suits every arm (as ctc's kp and kv act through M); any
// positive definite damping keeps dV/dt <= 0, the motors' own (below) included. With the true
// parameters inside the box, clipping theta^ to the box never increases the second term of V.
//
// Parameters, theta = [m, d_1 .. d_n]:
//  - m (kg), the payload at the end-effector: its column of Y is the Slotine-Li torque
//    M_p qdd_r + C_p(q, qd) qd_r + g_p of a 1 kg payload alone (the plant's payload, a small solid
//    sphere on body "payload", set_payload_mass), evaluated by the same functions on a copy of the
//    nominal model whose every other mass, inertia, armature and friction is zero. For a point mass
//    this is J^T (J qdd_r + Jdot qd_r - g_world) with J the position Jacobian of its centre.
//    Projected onto [0, max_payload_kg].
//  - d_i (N m), a constant torque on joint i: columns of the identity (integral action on s). It
//    absorbs what no other parameter models: motor constants off their nominal values (the
//    scenes' Ra and KT errors), friction errors, constant disturbances. Projected onto
//    +-joint stall torque at the voltage limit (more cannot be delivered anyway).
//
// Adaptation gains, normalised per arm so that one set suits every scene. Quasi-statically the
// sliding variable answers a torque error with s = D^-1 (torque error), D = kd M + B the damping
// on s (B the motors' own, see the voltages below), so an estimate's error decays at the rate
// Gamma y^T D^-1 y for its column y. Gamma is diagonal with Gamma_k = gamma_k / (y_k^T D^-1 y_k)
// at the path's start posture, i.e. gamma (1/s) is about that rate: for the payload y is its
// weight, g^2 tr(D^-1 M_p) / 3 averaged over directions (g = 9.81 m/s^2, M_p the payload's own
// inertia), for offset i it is (D^-1)_ii. The payload adapts fast and the offsets slowly, so that
// a payload is learnt as a mass and the offsets keep what no mass explains. While the last
// voltages were saturated the estimates are held (the torque asked for was not delivered).
//
// Voltages: the motor's inverse model with the back-EMF and viscous torque compensated along
// qd_r rather than qd (the Slotine-Li treatment of viscous friction: the motors' own large damping
// then acts on s, a passive term, instead of being cancelled while a payload drags the arm down),
// saturated at the limit.
//
// Scene keys ([controllers.adaptive]): lambda (1/s, > 0, default 6), kd (1/s, > 0, default 8),
// gamma_payload (1/s, >= 0, default 40), gamma_offset (1/s, >= 0, default 0.1; 0 holds an estimate
// at its start value 0), max_payload_kg (kg, default 20), sample_time_s (s, default 0.001).
//
// Tried and left out: compensating the back-EMF along the measured qd as ctc does (the 8 kg payload
// then drives the shoulder into saturation for about 5 s and the hand falls 155 mm off the path;
// 290 mm if the estimates are also held while saturated); adapting through saturation (the
// initial reach winds the offsets up: spline RMS 0.6 mm against 0.2 mm).
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/joint_space_task.h>
#include <armsim/arm/dynamics.h>
#include <armsim/arm/model.h>

namespace armsim {

// Y(q, qd, qd_r, qdd_r), n x (1 + n): how the Slotine-Li torques grow with the payload mass (column
// 0, N m per kg) and each joint's torque offset (columns 1..n, the identity).
class AdaptiveRegressor {
 public:
  explicit AdaptiveRegressor(const mjModel* nominal);
  int joints() const { return joints_; }
  int parameters() const { return 1 + joints_; }
  void compute(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, const Eigen::VectorXd& qdot_r,
               const Eigen::VectorXd& qddot_r, Eigen::MatrixXd& Y);
  // The joint-space inertia of a 1 kg payload alone at q (kg m^2 per kg).
  Eigen::MatrixXd payload_inertia(const Eigen::VectorXd& q);

 private:
  int joints_;
  ModelPtr payload_model_;  // the nominal arm with nothing but a 1 kg payload
  DataPtr payload_data_;
};

class AdaptiveController : public Controller {
 public:
  // Lambda and K_D both positive: the law needs them positive definite (and D^-1 exists).
  static constexpr NumberKey kLambda{"lambda", 6.0, Range::positive(1e4)};
  static constexpr NumberKey kKd{"kd", 8.0, Range::positive(1e4)};
  static constexpr NumberKey kGammaPayload{"gamma_payload", 40.0, Range::nonnegative(1e6)};
  static constexpr NumberKey kGammaOffset{"gamma_offset", 0.1, Range::nonnegative(1e6)};
  static constexpr NumberKey kMaxPayload{"max_payload_kg", 20.0, Range::nonnegative(1000.0)};
  static std::string summary();  // for `armsim list`, with the defaults above

  explicit AdaptiveController(const ControllerSetup& setup);
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  // payload_kg_est, offset1_nm .. offsetn_nm, saturated.
  Diagnostics diagnostics() const override;
  // payload_estimate_end_kg: the estimate at the end of the run.
  void summarise(const std::vector<double>& sample_times, const std::vector<std::vector<double>>& diagnostics,
                 double reach_time, std::vector<std::pair<std::string, double>>& metrics) const override;

  const Eigen::VectorXd& estimate() const { return estimate_; }  // theta^ = [m, d_1 .. d_n]

 private:
  const mjModel* model_;
  DataPtr data_;
  double lambda_, kd_, gamma_payload_, gamma_offset_, max_payload_, sample_time_;
  JointSpaceTask task_;
  AdaptiveRegressor regressor_;
  Eigen::VectorXd gamma_;                          // diagonal of Gamma
  Eigen::VectorXd lower_, upper_;                  // the projection's box
  Eigen::VectorXd estimate_;                       // theta^
  Eigen::MatrixXd Y_;                              // scratch
  bool saturated_ = false;
};

}  // namespace armsim
