// `nmpc`: the paper's adaptive neuro-predictive controller. The NMPC of nmpc.h predicting with
// 2n small MLPs (neural_model.h; six on the paper's 3-joint arm) trained off-line on the
// approximate dynamics and updated on-line by Levenberg-Marquardt with a fixed mu on every newly
// measured transition.
#pragma once

#include <armsim/neural/neural_model.h>
#include <armsim/neural/neural_training.h>
#include <armsim/controllers/nmpc/nmpc.h>

namespace armsim {

// The networks' keys of [controllers.nmpc].
struct NeuralPredictionSettings {
  // Relative to the scene file; empty: the arm's own, beside its model (arm3.xml -> arm3.neural.json).
  std::string weights;
  OnlineOptions online;  // online_mu, online_window
  bool online_training = true;
};
NeuralPredictionSettings read_neural_prediction_settings(const TableReader& params);

class NeuralPrediction : public PredictionModel {
 public:
  NeuralPrediction(NeuralModel model, const OnlineOptions& online, bool adapt);
  int joints() const override { return model_.joints(); }
  void step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) override;
  void observe(ConstVectorRef x_prev, ConstVectorRef u_prev, ConstVectorRef x_now) override;
  Diagnostics diagnostics() const override;
  const NeuralModel& model() const { return model_; }

 private:
  NeuralModel model_;
  OnlineTrainer trainer_;
  bool adapt_;
  Eigen::VectorXd predicted_;  // 2n: observe()'s one-step prediction (allocated once)
  double one_step_error_ = NAN;  // |x_now - f(x_prev, u_prev)| before the update (rad, rad/s)
  int rejected_ = 0;
};

// The networks `settings` name (the scene's `weights`, else the arm's own file beside its model),
// for a controller of `setup` that predicts one sample of `sample_time` s per network step.
// InputError naming the weights file and the field when the file cannot be read, has another
// joint count, or was trained at another sample time or on another arm file (TrainedFor; a file
// that does not record them is refused the same way); each message gives the `armsim train`
// command that makes a file that fits. The arm is checked when setup.model_sha256 is known.
NeuralModel load_trained_networks(const ControllerSetup& setup, const NeuralPredictionSettings& settings,
                                  double sample_time);
// Those networks with their on-line learning, as a prediction model.
std::unique_ptr<NeuralPrediction> make_neural_prediction(const ControllerSetup& setup,
                                                         const NeuralPredictionSettings& neural, double sample_time);

std::unique_ptr<Controller> make_neuro_nmpc(const ControllerSetup& setup);
// The same with other defaults for the keys the scene's table leaves out (nmpc-plus).
std::unique_ptr<Controller> make_neuro_nmpc_with(const ControllerSetup& setup, const NmpcSettings& defaults);

}  // namespace armsim
