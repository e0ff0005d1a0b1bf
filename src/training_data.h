// Off-line training data for the neural plant model (paper sec. 3): the *approximate* robot
// dynamics (the nominal arm with deliberate parameter errors, never the plant) driven open loop by
// the voltages of eq. (13), held over each controller sample and sampled at its rate.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "neural_training.h"
#include "scene.h"

namespace armsim {

struct TrainingSettings {
  double duration = 220;        // s (eq. 13 is defined over 0-220 s)
  double sample_time = 0.2;     // s, the NMPC's
  // Parameter errors of the approximate model: link masses and inertias scaled per link, joint
  // friction (viscous and dry) scaled. Defaults: a 10 % heavier upper arm, 10 % lighter forearm,
  // 50 % more friction; no payload.
  Eigen::Vector3d link_mass_scale{1.0, 1.1, 0.9};
  double friction_scale = 1.5;
  Eigen::Vector3d initial_q_deg{0, 20, -60};
  std::uint64_t seed = 1;       // split and weight initialisation
  int hidden = 3;
  int max_epochs = 200;
  std::string output;           // default weights file (relative to the scene file)
};

// Reads [training] of the scene (all keys optional; see models/scenes/README.md).
TrainingSettings read_training_settings(const Scene& scene);

struct TrainingTrajectory {
  Eigen::VectorXd time;    // K + 1 sample instants (s)
  Eigen::MatrixXd states;  // 6 x (K + 1): q (rad), qdot (rad/s)
  Eigen::MatrixXd volts;   // 3 x K, held from sample k to k + 1
  Eigen::MatrixXd ee;      // 3 x (K + 1): end-effector position (m), for fig. 3
};

TrainingTrajectory generate_training_trajectory(const Scene& scene, const TrainingSettings& settings);

}  // namespace armsim
