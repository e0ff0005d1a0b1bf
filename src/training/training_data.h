// Off-line training data for the neural plant model (paper sec. 3): the *approximate* robot
// dynamics (the nominal arm with deliberate parameter errors, never the plant) driven open loop by
// the voltages of eq. (13), held over each controller sample and sampled at its rate.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/motor.h>
#include <armsim/neural/neural_training.h>
#include <armsim/scene/scene.h>

namespace armsim {

struct TrainingSettings {
  double duration = 220;        // s (eq. 13 is defined over 0-220 s)
  double sample_time = 0.2;     // s, the NMPC's
  // Sizes: one entry per joint (training_settings_for sizes them for an arm).
  // Parameter errors of the approximate model: link masses and inertias scaled per link, joint
  // friction (viscous and dry) scaled. Defaults: link 2 10 % heavier, link 3 10 % lighter (the
  // paper arm's upper arm and forearm), 50 % more friction; no payload.
  ParameterErrors errors;
  double friction_scale = 1.5;
  Eigen::VectorXd initial_q_deg;  // kPaper only: the paper's arm starts at (0, 20, -60) deg
  // What drives the approximate arm (see generate_training_trajectory):
  //   kPaper: eq. (13) open loop from initial_q_deg (the paper's data; the arm spends most of the
  //     220 s against its joint stops, far from the scenes' paths);
  //   kOperatingPoint: a weak sampled position loop holding the arm near the scene's path
  //     (joint reference of the path plus a slow wander), plus random voltage steps.
  enum class Excitation { kPaper, kOperatingPoint };
  Excitation excitation = Excitation::kPaper;
  Eigen::VectorXd wander_deg;  // kOperatingPoint: amplitude of the reference's wander (6 deg, the last joint 12)
  // kOperatingPoint: random steps uniform in +-dither_v. 8 V spans the holding voltages of the
  // circle's 8 kg payload (shoulder 8.1 V, elbow 7.3 V) around the unloaded ones: the networks
  // then know the voltages the payload needs before on-line training has to extrapolate to them.
  // On another arm: two thirds of its voltage limit.
  Eigen::VectorXd dither_v;
  std::uint64_t seed = 1;       // split and weight initialisation (and kOperatingPoint's steps)
  int hidden = 3;
  int max_epochs = 200;
  std::string output;           // default weights file (relative to the scene file)
};

// The defaults for an arm of `joints` joints and motors limited to +-voltage_limit: those above
// (the paper's arm: eq. 13 from (0, 20, -60) deg); eq. 13 drives three motors, so another arm
// defaults to kOperatingPoint.
TrainingSettings training_settings_for(int joints, double voltage_limit);
// Reads [training] of the scene (all keys optional; see models/scenes/README.md).
TrainingSettings read_training_settings(const Scene& scene);

struct TrainingTrajectory {
  Eigen::VectorXd time;    // K + 1 sample instants (s)
  Eigen::MatrixXd states;  // 2n x (K + 1): q (rad), qdot (rad/s)
  Eigen::MatrixXd volts;   // n x K, held from sample k to k + 1
  Eigen::MatrixXd ee;      // 3 x (K + 1): end-effector position (m), for fig. 3
};

TrainingTrajectory generate_training_trajectory(const Scene& scene, const TrainingSettings& settings);

// The kOperatingPoint voltages: a weak position loop sampled at settings.sample_time that keeps the
// arm near the scene's path, qdot_cmd = (r_{k+1} - r_k) / T + 0.5 (r_k - q_k) / T with r the path's
// joint reference plus a slow wander (settings.wander_deg), converted to volts by the inverse
// dynamics and motor model of `inverse_model` (gravity and friction included), plus random steps
// uniform in +-settings.dither_v (seeded by settings.seed), clipped to the scene's voltage limit.
// The random steps are what the networks learn the voltage from; the loop only keeps them from
// walking the arm away or into its stops. Also a simple sampled controller for tests.
class PathHoldingExcitation {
 public:
  PathHoldingExcitation(const Scene& scene, const TrainingSettings& settings, const mjModel* inverse_model);
  Eigen::VectorXd reference(double t);  // call with non-decreasing t (IK continues from the last)
  Eigen::VectorXd voltages(double t, const Eigen::VectorXd& q);

 private:
  std::shared_ptr<const Path> path_;
  std::shared_ptr<const ArmKinematics> kinematics_;
  double limit_, sample_time_;
  Eigen::VectorXd wander_rad_, dither_v_;
  const mjModel* model_;
  DataPtr data_;
  std::vector<MotorParams> motors_;
  std::mt19937_64 rng_;
  JointReference previous_;
};

// The approximate dynamics of `settings`: the scene's nominal arm with the link-mass and friction
// errors applied.
ModelPtr approximate_model(const Scene& scene, const TrainingSettings& settings);

// Ground truth for one-step predictions: from each state x_k (column of x, 2n x K) under voltages
// u_k (n x K) held for `sample_time`, the state `model` reaches (2n x K). Payload as in `model`.
Eigen::MatrixXd one_step_rollouts(const mjModel* model, const Eigen::MatrixXd& x, const Eigen::MatrixXd& u,
                                  double sample_time);

}  // namespace armsim
