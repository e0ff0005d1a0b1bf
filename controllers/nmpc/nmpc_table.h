// [controllers.nmpc], the table the NMPC family shares (nmpc, nmpc-plus, nmpc-model): the
// optimiser's keys (NmpcSettings, nmpc.h) beside each prediction model's own
// (NeuralPredictionSettings, neuro_nmpc.h; MujocoPredictionSettings, model_nmpc.h). Every
// controller of the family reads the whole table, the other models' keys too, so that a key of one
// model is no typo for a controller that uses another, and every run checks and logs the table
// alike. A new prediction model adds its settings here, not to NmpcSettings.
#pragma once

#include <armsim/controllers/controller.h>
#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/controllers/nmpc/neuro_nmpc.h>
#include <armsim/controllers/nmpc/nmpc.h>

namespace armsim {

struct NmpcTable {
  NmpcSettings optimiser;
  NeuralPredictionSettings neural;
  MujocoPredictionSettings oracle;
};

// The arm's joint count n: its kinematics', else its motors'.
int setup_joints(const ControllerSetup& setup);
// The optimiser's keys with `defaults` for the absent ones (read_nmpc_settings, for the arm's
// joint count), then each prediction model's.
NmpcTable read_nmpc_table(const ControllerSetup& setup, const NmpcSettings& defaults = {});

}  // namespace armsim
