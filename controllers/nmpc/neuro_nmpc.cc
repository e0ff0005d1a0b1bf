#include <armsim/controllers/nmpc/neuro_nmpc.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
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

namespace {

// The command that makes networks for this controller's arm and rate (docs/neural.md): the
// operating-point data the shipped networks are trained on, at the controller's sample time.
std::string retrain_command(const ControllerSetup& setup, double sample_time, const std::string& weights) {
  return fmt::format("armsim train {} --excitation operating_point --seed 1 --set training.sample_time_s={} --out {}",
                     setup.scene_file, sample_time, weights);
}

// Equal up to the rounding of a decimal number of seconds written and read back.
bool same_sample_time(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(a, b); }

// The arm's own networks for a controller sampling every `sample_time` s: ARM.neural.json when it
// was trained at that rate (or cannot be read: the load names the problem), else the file of that
// rate beside it, ARM.<T>ms.neural.json (models/arm3.20ms.neural.json for nmpc-rti's 20 ms).
std::string default_networks(const std::string& model_file, double sample_time) {
  const std::string main_file = default_weights_file(model_file);
  try {
    const double trained = NeuralModel::load(main_file).trained_for().sample_time_s;
    if (trained == 0 || same_sample_time(trained, sample_time)) return main_file;
  } catch (const ModelFileError&) {
    return main_file;
  }
  const std::string stem = main_file.substr(0, main_file.size() - std::string(".neural.json").size());
  return fmt::format("{}.{}ms.neural.json", stem, number_text(std::round(sample_time * 1e6) / 1e3));
}

}  // namespace

NeuralModel load_trained_networks(const ControllerSetup& setup, const NeuralPredictionSettings& settings,
                                  double sample_time) {
  const TableReader& p = setup.params;
  const std::string weights =
      settings.weights.empty()
          ? default_networks(setup.model_file, sample_time)
          : (std::filesystem::path(setup.scene_file).parent_path() / settings.weights).lexically_normal().string();
  std::error_code exists_error;
  if (!std::filesystem::exists(weights, exists_error))
    throw UnfitWeightsError(fmt::format(
        "{}: field '{}': {} {}does not exist yet; make it: {}", p.file(), p.field("weights"), weights,
        settings.weights.empty() ? "(the arm's default networks: the key is not set) " : "",
        retrain_command(setup, sample_time, weights)));
  NeuralModel model;
  try {
    model = NeuralModel::load(weights, setup_joints(setup));
  } catch (const ModelFileError& e) {
    setup.params.fail("weights", e.what());
  }
  const TrainedFor& trained = model.trained_for();
  const std::string rate_key = fmt::format("{} in {}", p.field("sample_time_s"), setup.scene_file);
  const auto refuse = [&](const char* field, const std::string& what, const char* remedy) {
    throw UnfitWeightsError(fmt::format("{}: field '{}': {}; {}: {}", weights, field, what, remedy,
                                        retrain_command(setup, sample_time, weights)));
  };
  const char* missing = "missing (the file was written before weights files recorded what they were trained for)";
  if (trained.sample_time_s == 0) refuse("sample_time_s", missing, "make a new one");
  if (!same_sample_time(trained.sample_time_s, sample_time))
    refuse("sample_time_s",
           fmt::format("trained at {} s, controller samples at {} s ({})", trained.sample_time_s, sample_time, rate_key),
           "retrain");
  if (!setup.model_sha256.empty()) {
    if (trained.arm_sha256.empty()) refuse("arm_sha256", missing, "make a new one");
    if (trained.arm_sha256 != setup.model_sha256)
      refuse("arm_sha256",
             fmt::format("trained on the arm file {} of SHA-256 {}, the controller's arm {} has SHA-256 {}",
                         trained.arm_file.empty() ? "(unnamed)" : trained.arm_file, trained.arm_sha256,
                         setup.model_file, setup.model_sha256),
             "retrain");
  }
  return model;
}

std::unique_ptr<NeuralPrediction> make_neural_prediction(const ControllerSetup& setup,
                                                         const NeuralPredictionSettings& neural, double sample_time) {
  return std::make_unique<NeuralPrediction>(load_trained_networks(setup, neural, sample_time), neural.online,
                                            neural.online_training);
}

std::unique_ptr<Controller> make_neuro_nmpc_with(const ControllerSetup& setup, const NmpcSettings& defaults) {
  const NmpcTable table = read_nmpc_table(setup, defaults);
  return std::make_unique<NmpcController>(setup, table.optimiser,
                                          make_neural_prediction(setup, table.neural, table.optimiser.sample_time));
}

}  // namespace armsim
