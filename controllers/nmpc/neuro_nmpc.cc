#include <armsim/controllers/nmpc/neuro_nmpc.h>

#include <fmt/format.h>

#include <filesystem>

#include <armsim/controllers/nmpc/nmpc_table.h>
#include <armsim/core/errors.h>

namespace armsim {

NeuralPrediction::NeuralPrediction(NeuralModel model, const OnlineOptions& online, bool adapt)
    : model_(std::move(model)), trainer_(model_, online), adapt_(adapt), predicted_(model_.states()) {}

void NeuralPrediction::step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) {
  if (A && B)
    model_.predict_into(x, u, x_next, *A, *B);
  else
    model_.predict_into(x, u, x_next);
}

void NeuralPrediction::observe(ConstVectorRef x_prev, ConstVectorRef u_prev, ConstVectorRef x_now) {
  model_.predict_into(x_prev, u_prev, predicted_);
  one_step_error_ = (x_now - predicted_).norm();
  rejected_ = adapt_ ? trainer_.update(model_, x_prev, u_prev, x_now) : 0;
}

Diagnostics NeuralPrediction::diagnostics() const {
  // Fig. 19: three weights of the network predicting the last joint's angle (nn3 on the paper's
  // arm; nnN on an N-joint arm).
  const int last = model_.joints();
  Diagnostics list = {
      // The norm of a state of angles (rad) and velocities (rad/s).
      {"nn_one_step_error", "1", [this] { return one_step_error_; }},
      {"nn_rejected_updates", "count", [this] { return static_cast<double>(rejected_); }}};
  for (int k = 0; k < 3; ++k)
    list.push_back({fmt::format("nn{}_w{}", last, k), "1", [this, last, k] { return model_.weights_data(last - 1)[k]; }});
  return list;
}

NeuralPredictionSettings read_neural_prediction_settings(const TableReader& r) {
  NeuralPredictionSettings s;
  s.weights = r.string("weights", s.weights);
  s.online.mu = r.number("online_mu", s.online.mu, Range::positive(1e12));
  s.online.window = static_cast<int>(r.integer("online_window", s.online.window, 1, 100));
  s.online_training = r.boolean("online_training", s.online_training);
  return s;
}

std::unique_ptr<Controller> make_neuro_nmpc(const ControllerSetup& setup) { return make_neuro_nmpc_with(setup, {}); }

std::unique_ptr<NeuralPrediction> make_neural_prediction(const ControllerSetup& setup,
                                                         const NeuralPredictionSettings& neural) {
  const std::string weights =
      neural.weights.empty()
          ? default_weights_file(setup.model_file)
          : (std::filesystem::path(setup.scene_file).parent_path() / neural.weights).lexically_normal().string();
  NeuralModel model;
  try {
    model = NeuralModel::load(weights, setup_joints(setup));
  } catch (const ModelFileError& e) {
    setup.params.fail("weights", e.what());
  }
  return std::make_unique<NeuralPrediction>(std::move(model), neural.online, neural.online_training);
}

std::unique_ptr<Controller> make_neuro_nmpc_with(const ControllerSetup& setup, const NmpcSettings& defaults) {
  const NmpcTable table = read_nmpc_table(setup, defaults);
  return std::make_unique<NmpcController>(setup, table.optimiser, make_neural_prediction(setup, table.neural));
}

}  // namespace armsim
