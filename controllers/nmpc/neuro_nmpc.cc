#include <armsim/controllers/nmpc/neuro_nmpc.h>

#include <fmt/format.h>

#include <filesystem>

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

std::vector<std::string> NeuralPrediction::diagnostic_names() const {
  // Fig. 19: three weights of the network predicting the last joint's angle (nn3 on the paper's
  // arm; nnN on an N-joint arm).
  const int last = model_.joints();
  return {"nn_one_step_error", "nn_rejected_updates", fmt::format("nn{}_w0", last), fmt::format("nn{}_w1", last),
          fmt::format("nn{}_w2", last)};
}

// The one-step error is the norm of a state of angles (rad) and velocities (rad/s).
std::vector<std::string> NeuralPrediction::diagnostic_units() const { return {"1", "count", "1", "1", "1"}; }

void NeuralPrediction::diagnostics(std::vector<double>& v) const {
  const double* w = model_.weights_data(model_.joints() - 1);
  v.insert(v.end(), {one_step_error_, static_cast<double>(rejected_), w[0], w[1], w[2]});
}

std::unique_ptr<Controller> make_neuro_nmpc(const ControllerSetup& setup) { return make_neuro_nmpc_with(setup, {}); }

std::unique_ptr<Controller> make_neuro_nmpc_with(const ControllerSetup& setup, const NmpcSettings& defaults) {
  const TableReader& p = setup.params;
  const int joints = setup.kinematics ? setup.kinematics->joints() : static_cast<int>(setup.motors.size());
  const NmpcSettings settings = read_nmpc_settings(p, joints, defaults);
  const std::string weights =
      settings.weights.empty()
          ? default_weights_file(setup.model_file)
          : (std::filesystem::path(setup.scene_file).parent_path() / settings.weights).lexically_normal().string();
  OnlineOptions online;
  online.mu = settings.online_mu;
  online.window = settings.online_window;
  const bool adapt = settings.online_training;
  NeuralModel model;
  try {
    model = NeuralModel::load(weights, joints);
  } catch (const ModelFileError& e) {
    p.fail("weights", e.what());
  }
  return std::make_unique<NmpcController>(setup, settings,
                                          std::make_unique<NeuralPrediction>(std::move(model), online, adapt));
}

}  // namespace armsim
