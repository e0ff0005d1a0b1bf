// Nonlinear model predictive control for hybrid position/velocity tracking (paper secs. 2.2-4), for
// an arm of any number n of joints (the paper's has n = 3).
//
// At each sample k (0.2 s) the controller measures x = [q; qdot] (2n), lets its prediction model
// adapt to the newest measured transition, and solves
//   min_U  sum_{j=1..Np}  Q phi_p(D_p(k+j|k)) + R phi_v(D_v(k+j|k)) + w_p |q(k+j|k) - q_rest|^2   (12)
//   U = [u_0 .. u_{Nc-1}] (n Nc volts), u_j = u_{Nc-1} for j >= Nc,  |u| <= 12 V,
//   |qdot_i(k+j|k)| <= 35 deg/s on every joint i (n Np constraints)
// with phi(D) = (e^D - e^Dmin) / (e^Dmax - e^Dmin), clipped below at 0 (our reading of the garbled
// eq. 12; see nmpc.cc for why not above), D_p / D_v the end-effector's position / velocity distance to the reference at the
// predicted time (eqs. 9-10, through the arm's ArmKinematics), and the weights switched by eq. (41) on the
// measured D_p. NLopt solves it with analytic gradients through the roll-out (forward
// sensitivities), warm-started from the shifted previous plan; a failed solve falls back to that
// plan, clipped, and is counted.
//
// The posture term (ours, not the paper's): the end-effector task fixes 3 of the n joint
// coordinates, so on a redundant arm (n > 3) nothing in the paper's cost holds the other n - 3 and
// they drift along the null space (issue 26 measured the PUMA's wrist swivel through 140 degrees on
// puma_circle with a constant 0.1 / rad^2). The term is
//   w_p (q - q_rest)^T N^T W N (q - q_rest),   W = diag(posture_weights(arm, q_rest)) (dynamics.h),
// q_rest the scene's rest posture and N = I - J^+ J the projector on the null space of the hand's
// position Jacobian at the measured posture (fixed over one sample's horizon, so the term stays
// quadratic in q). W comes from the arm: each joint's error as a fraction of its half-range,
// weighted by its inertia at rest relative to the arm's average joint (dynamics.h says why). N
// keeps the term out of the directions that move the hand, so it never trades tracking for
// posture (to first order) and can be strong: w_p (`posture_weight` in [controllers.nmpc],
// dimensionless) defaults to kRedundantPostureScale for n > 3 and to 0 for n <= 3, so that the
// paper's cost is unchanged. At 1e5 the PUMA's wrist swivel (W about 0.004 / rad^2) held 5
// degrees off rest costs about 3 per stage, a joint of average inertia and a +-90 degree range
// about 300, against 0.29 for a 1 mm position error far from the path: on puma_circle the wrist
// then stays within 2.3, 3.2 and 1.0 degrees of rest (41 degrees on the swivel at 1e3, 105 at 30).
//
// The prediction model is pluggable: the paper's 2n neural networks with on-line LM (`nmpc`), or
// the controller's nominal MuJoCo model (`nmpc-model`, an oracle that separates the networks'
// error from the optimiser's).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/nmpc/end_effector_error.h>

namespace armsim {

using VectorRef = Eigen::Ref<Eigen::VectorXd>;
using ConstVectorRef = const Eigen::Ref<const Eigen::VectorXd>&;

// Posture weight w_p (dimensionless: it scales the arm's own posture_weights) for an arm of more
// than 3 joints when the scene sets none (see above).
constexpr double kRedundantPostureScale = 1e5;

// x_{k+1} = f(x_k, u_k) over one controller sample, with its Jacobians when it has them. For an
// n-joint arm x and x_next have 2n entries, u has n.
class PredictionModel {
 public:
  virtual ~PredictionModel() = default;
  virtual int joints() const = 0;
  // A and B (d x_next / d x, 2n x 2n, and d x_next / d u, 2n x n) are filled when non-null; the
  // caller passes them already of those sizes (an implementation must not resize them).
  virtual void step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A,
                    Eigen::MatrixXd* B) = 0;
  // The newest measured transition x_prev --u_prev--> x_now, once per sample (adaptation).
  virtual void observe(ConstVectorRef /*x_prev*/, ConstVectorRef /*u_prev*/, ConstVectorRef /*x_now*/) {}
  // Logged after the controller's own (Controller::diagnostics()).
  virtual Diagnostics diagnostics() const { return {}; }
};

struct NmpcSettings {
  int prediction_horizon = 5;  // Np
  int control_horizon = 2;     // Nc
  double sample_time = 0.2;    // s
  double switch_distance = 1.4e-3;  // eq. (41): D_p threshold (m)
  double q_far = 30, r_far = 0, q_near = 0, r_near = 30;
  double dp_min = 0, dp_max = 0.1;   // normalisation ranges of eq. (12): m
  double dv_min = 0, dv_max = 0.05;  // m/s
  double qdot_max = 35.0 * M_PI / 180;  // rad/s
  std::string algorithm = "slsqp";  // slsqp | mma | ccsaq (gradient-based) | cobyla (derivative-free)
  int max_evaluations = 200;
  double max_time = 0;  // s per sample; 0 = none (a time budget makes runs machine-dependent)
  double xtol_rel = 1e-3, ftol_rel = 1e-4;  // on volts: 1 mV at 1 V, far below what matters
  double constraint_tolerance = 1e-6;  // rad/s
  // Posture term's scale w_p (see the header comment). read_nmpc_settings sets the default by
  // the joint count: 0 for n <= 3, kRedundantPostureScale above.
  double posture_weight = 0;
  // Beyond the paper (off by default, so that the reproduction is unchanged): offset-free
  // prediction, every predicted step corrected by the model's last one-step error (the measured
  // state minus the updated model's prediction of it), filtered with factor offset_filter in
  // (0, 1] (1: the last error as it is). Measured for nmpc-plus and left off (nmpc_plus.h).
  bool offset_free = false;
  double offset_filter = 1.0;
  // The speed limit in the predictions tightened, joint by joint, by the largest one-step error of
  // the model's predicted joint speed over the last speed_margin_samples samples (measured before
  // each on-line update), down to half of qdot_max at most: the limit then holds on the plant
  // as far as the recent errors say. Off by default; nmpc-plus turns it on.
  bool speed_margin = false;
  int speed_margin_samples = 10;
};

// Reads the optimiser's keys of [controllers.nmpc] (see models/scenes/README.md); the prediction
// models read theirs (nmpc_table.h). `joints` (the arm's n) chooses the default of posture_weight.
// `defaults` are the values of absent keys (nmpc-plus passes its own; posture_weight's default is
// the joint count's, as above).
NmpcSettings read_nmpc_settings(const TableReader& params, int joints = 3, const NmpcSettings& defaults = {});

// The joint speed limit in the predictions, joint by joint, less the largest one-step error of the
// model's predicted joint speed over the last `samples` samples, down to half the limit at most
// (NmpcSettings::speed_margin): the limit then holds on the plant as far as the recent errors say.
class SpeedMargin {
 public:
  SpeedMargin(int joints, double limit, int samples);
  // The newest transition's measured speeds and the model's prediction of them, made before the
  // model learns from it (n each).
  void add(ConstVectorRef measured_qdot, ConstVectorRef predicted_qdot);
  const Eigen::VectorXd& limits() const { return limits_; }  // rad/s, n

 private:
  double limit_;
  size_t samples_;
  Eigen::VectorXd limits_;
  std::vector<Eigen::VectorXd> errors_;  // |one-step speed error| (n) of the last samples, a ring
  size_t next_ = 0;
};

// The arm's joint count n from the setup, checked against everything else that has one (the
// nominal model's nu and nv, the motors, the prediction model, rest_q): std::invalid_argument
// naming what differs.
int checked_joints(const ControllerSetup& setup, const PredictionModel* model);

class NmpcController : public Controller {
 public:
  // n = setup.kinematics->joints() must equal the nominal model's nu and nv, the motor count and
  // the prediction model's joints(), and rest_q must have n entries (or be empty when the
  // posture weight is 0); else std::invalid_argument naming what differs.
  NmpcController(const ControllerSetup& setup, const NmpcSettings& settings,
                 std::unique_ptr<PredictionModel> model);
  double sample_time() const override { return settings_.sample_time; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  // cost .. speed_violation, then the prediction model's.
  Diagnostics diagnostics() const override;
  // The paper's figures from the diagnostics: how often dV(k) <= 0 before and after the transition
  // (figs. 12-13) and within the bound (39), solver fallbacks, the worst predicted speed violation.
  void summarise(const std::vector<double>& sample_times, const std::vector<std::vector<double>>& diagnostics,
                 double reach_time, std::vector<std::pair<std::string, double>>& metrics) const override;
  std::vector<std::string> timing_names() const override { return {"solve_us", "update_us"}; }
  void timings(std::vector<double>& values) const override { values.assign({solve_us_, update_us_}); }

  // The cost (12) of plan U (n Nc) from state x0 (2n) at time t0 under the current weights; fills
  // the gradient if non-null. Public for the finite-difference tests.
  double plan_cost(ConstVectorRef x0, double t0, const Eigen::VectorXd& U, Eigen::VectorXd* gradient);
  // Predicted joint speeds qdot(k+j|k), j = 1..Np (n Np), and their Jacobian (n Np x n Nc).
  Eigen::VectorXd predicted_speeds(ConstVectorRef x0, const Eigen::VectorXd& U, Eigen::MatrixXd* jacobian);
  void set_weights(double q, double r) { q_ = q, r_ = r; }
  void set_posture_weight(double w) { settings_.posture_weight = w; }
  const NmpcSettings& settings() const { return settings_; }
  int joints() const { return n_; }
  int decision_variables() const { return n_ * settings_.control_horizon; }
  int speed_constraints() const { return n_ * settings_.prediction_horizon; }
  long fallbacks() const { return fallbacks_; }
  const Eigen::VectorXd& speed_limits() const { return margin_.limits(); }  // in the predictions (rad/s, n)

 private:
  // Stage cost L(x) of state x (2n) against `ref`; d L / d x goes to `gradient` (2n, overwritten)
  // when non-null.
  double stage_cost(ConstVectorRef x, const PathSample& ref, Eigen::RowVectorXd* gradient);
  // posture_metric_ = N^T W N with N the null-space projector of the hand's Jacobian at q.
  void update_posture_metric(ConstVectorRef q);
  // Rolls the plan out, keeping states and sensitivities S_j = d x_j / d U (2n x n Nc).
  void rollout(ConstVectorRef x0, const Eigen::VectorXd& U, bool sensitivities);
  // Cost, speeds and (if `with_gradients`) their derivatives of plan U from (x0_, t0_): NLopt asks
  // for the cost and the constraints at the same point, so one roll-out serves both.
  void evaluate_cached(const double* u, unsigned n, bool with_gradients);
  // The reference at the Np predicted instants from t0 (fixed during a solve).
  void sample_references(double t0);
  // Joint speeds of the last roll-out's predicted states (n Np) and, if asked, their Jacobian.
  void collect_speeds(Eigen::VectorXd& speeds, Eigen::MatrixXd* jacobian) const;
  static double nlopt_cost(unsigned n, const double* u, double* grad, void* self);
  static void nlopt_speed_constraint(unsigned m, double* result, unsigned n, const double* u, double* grad, void* self);

  NmpcSettings settings_;
  std::unique_ptr<PredictionModel> model_;
  const Path* path_;
  std::shared_ptr<const ArmKinematics> kinematics_;
  int n_;  // joints
  Eigen::VectorXd rest_q_;  // n (zeros if the setup gave none)
  Eigen::VectorXd posture_joint_weights_;  // n: W (1/rad^2; empty while the posture weight is 0)
  Eigen::MatrixXd posture_metric_;         // n x n: N^T W N at the last measured posture
  Eigen::Matrix3Xd posture_jacobian_;      // 3 x n: the hand's Jacobian there (scratch)
  double voltage_limit_;
  int algorithm_;  // an nlopt::algorithm; NLopt stays a private dependency of this header

  // Roll-out storage (allocated once).
  std::vector<Eigen::VectorXd> states_;           // 2n each
  std::vector<Eigen::MatrixXd> sensitivities_;    // 2n x n Nc each
  Eigen::MatrixXd A_, B_;                         // the model's Jacobians of one step
  std::vector<PathSample> references_;  // at t0 + j Ts, j = 1..Np (index j)
  double references_t0_ = NAN;
  // Stage-cost scratch: the end effector's errors and their derivatives, d L / d x (2n).
  EndEffectorError errors_;
  Eigen::RowVectorXd stage_gradient_;
  Eigen::VectorXd x0_;
  double t0_ = 0;
  double q_ = 30, r_ = 0;
  Eigen::VectorXd cached_u_, cached_gradient_, cached_speeds_;
  Eigen::MatrixXd cached_speed_jacobian_;
  double cached_cost_ = NAN;
  bool cache_valid_ = false, cache_has_gradients_ = false;

  // Receding-horizon memory and diagnostics.
  Eigen::VectorXd plan_;  // n Nc
  Eigen::VectorXd shifted_, solution_, speeds_, x_;  // n Nc, n Nc, n Np, 2n
  std::vector<double> u_buffer_, lower_, upper_, tolerances_, initial_step_;
  bool has_previous_ = false;
  Eigen::VectorXd x_prev_;
  Eigen::VectorXd u_prev_;
  Eigen::VectorXd offset_, predicted_now_;  // offset-free: the filtered one-step error (2n), scratch
  SpeedMargin margin_;  // per joint (n): qdot_max, less the margin if any
  double cost_ = NAN, previous_cost_ = NAN, bound_ = NAN, violation_ = 0;
  int status_ = 0, evaluations_ = 0;
  bool fell_back_ = false;
  long fallbacks_ = 0;
  double solve_us_ = 0, update_us_ = 0;
};

}  // namespace armsim
