// `nmpc-rti`: nonlinear MPC as a real-time iteration (Diehl's RTI): one Gauss-Newton SQP step per
// sample instead of a solve to convergence, so that it can run at its rivals' rate.
//
// Each sample k, from the measured x = [q; qdot]:
//  - update: the prediction model learns the last measured transition (the paper's on-line LM for
//    the networks; nothing for the oracle);
//  - preparation: the previous plan U (one input per block of held samples) shifted by one sample
//    is the linearisation point; the roll-out x_{j+1} = f(x_j, u_j), j = 0..N-1, along it gives the
//    states and their sensitivities S_j = d x_j / d U from the model's A and B;
//  - feedback: one dense QP in the step dU (optim/dense_qp.h), the Gauss-Newton model of the
//    least-squares cost 1/2 |r(U)|^2 with G = d r / d U: min 1/2 dU' G'G dU + (G'r)' dU, under
//    the voltage box on U + dU and the joint speed limit at every predicted step, linearised
//    (qdot_j + S_j^qdot dU), softened by one slack s >= 0 shared by all speed rows with an exact
//    (linear) penalty; the first block's input is applied and U + dU is the next plan.
//
// The residuals r, their weights' meaning (keys of [controllers.nmpc-rti]):
//   stage j = 1..N, each divided by sqrt(N) so that the weights do not depend on the horizon:
//     sqrt(position_weight) (p(q_j) - p_ref(t_j)) in mm:  position_weight per mm^2 (1: 1 mm costs 1/2)
//     sqrt(velocity_weight) (J(q_j) qdot_j - v_ref(t_j)) in mm/s: velocity_weight per (mm/s)^2
//     sqrt(posture_weight) (q_j - q_rest) in rad: per rad^2, on the same scale; its default is 0
//       for n <= 3 (no null space) and kRtiRedundantPostureWeight above (not the NMPC's scale of
//       its projected, arm-weighted term: this one is plain, so it must stay below tracking's)
//   moves b = 0..blocks-1: sqrt(move_weight) (U_b - U_{b-1}) in V, U_{-1} the input applied last:
//     move_weight per V^2, not divided by N (it regularises the step and keeps G'G definite)
// The speed limit in the QP is lowered, joint by joint, by the model's largest one-step speed error
// over the last speed_margin_samples samples (to half the limit at most; `speed_margin`, as
// nmpc-plus): the networks' predicted speeds run below the plant's by about that much.
//   the slack: speed_penalty per rad/s of the largest predicted excess over the limit (plus
//     speed_penalty / 2 s^2, so that the QP's Hessian is definite); exact as long as it exceeds
//     the speed rows' multipliers, which the diagnostics show.
// Move blocking: the horizon of N = round(horizon_s / sample_time_s) samples in `blocks` blocks,
// the first one sample long (the applied input), the rest as equal as they divide.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/nmpc/end_effector_error.h>
#include <armsim/controllers/nmpc/nmpc.h>
#include <armsim/optim/dense_qp.h>

namespace armsim {

// nmpc-rti's posture weight on an arm of more than 3 joints (per rad^2): on the PUMA
// (puma_circle) it keeps the wrist within a few degrees of rest at no visible tracking cost.
constexpr double kRtiRedundantPostureWeight = 100;

struct NmpcRtiSettings {
  double sample_time = 0.02;  // s
  double horizon = 0.1;       // s
  int blocks = 4;
  double position_weight = 30;     // per mm^2
  double velocity_weight = 0.01;   // per (mm/s)^2
  double posture_weight = 0;       // per rad^2
  double move_weight = 0.03;       // per V^2
  double speed_penalty = 1e7;      // per rad/s
  double qdot_max = 35.0 * M_PI / 180;  // rad/s: the scene's joint speed limit, else qdot_max_deg_s
  // The limit in the QP less the model's recent one-step speed errors (SpeedMargin, nmpc.h).
  bool speed_margin = true;
  int speed_margin_samples = 10;
  int steps() const;                    // N
};

// Of [controllers.nmpc-rti] (setup.params): see models/scenes/README.md. The speed limit is the
// scene's (setup.joint_speed_limit) when it states one, else qdot_max_deg_s.
NmpcRtiSettings read_nmpc_rti_settings(const ControllerSetup& setup);

class NmpcRtiController : public Controller {
 public:
  // Sizes and the setup are checked as NmpcController's (std::invalid_argument).
  NmpcRtiController(const ControllerSetup& setup, const NmpcRtiSettings& settings, std::unique_ptr<PredictionModel> model);
  double sample_time() const override { return settings_.sample_time; }
  Eigen::VectorXd compute(const MeasuredState& x) override;
  Diagnostics diagnostics() const override;
  void summarise(const std::vector<double>& sample_times, const std::vector<std::vector<double>>& diagnostics,
                 double reach_time, std::vector<std::pair<std::string, double>>& metrics) const override;
  std::vector<std::string> timing_names() const override { return {"update_us", "prepare_us", "qp_us"}; }
  void timings(std::vector<double>& values) const override { values.assign({update_us_, prepare_us_, qp_us_}); }

  // The pieces of a sample, public for the tests. Plans have n blocks() entries.
  // The QP of a Gauss-Newton step from plan U at state x0 (2n), time t0, after input u_last (n):
  // variables [dU; s], 2 n N speed rows (upper row j: qdot + S dU - s <= limit; lower: >= -limit).
  const DenseQp& linearise(ConstVectorRef x0, double t0, const Eigen::VectorXd& U, ConstVectorRef u_last);
  // The least-squares cost 1/2 |r(U)|^2 (without the slack's penalty) and the residuals r.
  double cost(ConstVectorRef x0, double t0, const Eigen::VectorXd& U, ConstVectorRef u_last);
  const Eigen::VectorXd& residuals() const { return r_; }
  const DenseQp& qp() const { return qp_; }  // of the last linearise()
  // d r / d U of the last linearise() (rows of r, n blocks() columns).
  const Eigen::MatrixXd& residual_jacobian() const { return G_; }
  // Predicted joint speeds (n N: step 1's joints first) along U.
  Eigen::VectorXd predicted_speeds(ConstVectorRef x0, const Eigen::VectorXd& U);
  // One SQP step from the current plan at (x0, t0): the plan becomes its solution. compute() is
  // update, shift, iterate.
  void iterate(ConstVectorRef x0, double t0);
  // The plan shifted by one sample (the warm start of the next sample), clipped to the box.
  Eigen::VectorXd shifted(const Eigen::VectorXd& U) const;
  const Eigen::VectorXd& plan() const { return plan_; }
  void set_plan(const Eigen::VectorXd& U, ConstVectorRef u_last) { plan_ = U, u_last_ = u_last; }
  const NmpcRtiSettings& settings() const { return settings_; }
  int joints() const { return n_; }
  int steps() const { return steps_; }
  int blocks() const { return settings_.blocks; }
  int block_of_step(int j) const { return block_of_step_[j]; }
  long fallbacks() const { return fallbacks_; }
  const Eigen::VectorXd& speed_limits() const { return margin_.limits(); }  // in the QP (rad/s, n)

 private:
  // States and sensitivities of U from x0 into states_, sensitivities_.
  void rollout(ConstVectorRef x0, const Eigen::VectorXd& U, bool sensitivities);
  // r (and G when `jacobian`) from the last roll-out's states.
  void assemble(double t0, const Eigen::VectorXd& U, ConstVectorRef u_last, bool jacobian);

  NmpcRtiSettings settings_;
  std::unique_ptr<PredictionModel> model_;
  const Path* path_;
  EndEffectorError errors_;
  int n_, steps_;
  Eigen::VectorXd rest_q_;
  double voltage_limit_;
  std::vector<int> block_of_step_;  // N entries
  std::vector<int> block_start_;    // blocks entries: each block's first step

  std::vector<Eigen::VectorXd> states_;         // N + 1, 2n each
  std::vector<Eigen::MatrixXd> sensitivities_;  // N + 1, 2n x n blocks each
  Eigen::MatrixXd A_, B_;
  Eigen::VectorXd r_;   // residuals
  Eigen::MatrixXd G_;   // d r / d U
  int stage_rows_;      // residual rows per stage: 6, + n with a posture term
  DenseQp qp_;
  DenseQpSolver solver_;
  Eigen::VectorXd step_;  // [dU; s]

  SpeedMargin margin_;
  Eigen::VectorXd plan_, u_last_, x_, x_prev_, predicted_;
  bool has_previous_ = false;
  double cost_ = NAN, slack_ = 0, speed_multipliers_ = 0;
  int qp_status_ = 0, qp_iterations_ = 0;
  bool fell_back_ = false;
  long fallbacks_ = 0;
  double update_us_ = 0, prepare_us_ = 0, qp_us_ = 0;
};

// nmpc-rti (the paper's 2n networks, on-line LM) and nmpc-rti-model (the nominal MuJoCo model),
// both reading [controllers.nmpc-rti].
std::unique_ptr<Controller> make_neuro_nmpc_rti(const ControllerSetup& setup);
std::unique_ptr<Controller> make_model_nmpc_rti(const ControllerSetup& setup);

}  // namespace armsim
