#include <armsim/controllers/nmpc/nmpc_table.h>

namespace armsim {

int setup_joints(const ControllerSetup& setup) {
  return setup.kinematics ? setup.kinematics->joints() : static_cast<int>(setup.motors.size());
}

NmpcTable read_nmpc_table(const ControllerSetup& setup, const NmpcSettings& defaults) {
  NmpcTable t;
  t.optimiser = read_nmpc_settings(setup.params, setup_joints(setup), defaults);
  t.neural = read_neural_prediction_settings(setup.params);
  t.oracle = read_mujoco_prediction_settings(setup.params, t.optimiser.sample_time);
  return t;
}

}  // namespace armsim
