#include <armsim/neural/neural_training.h>

#include <fmt/format.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armsim {
namespace {

// Network i of a model as a least-squares problem in its standardised units. The scaled inputs and
// targets are computed once: they do not depend on the weights.
class NetworkFit : public LeastSquaresProblem {
 public:
  NetworkFit(const NeuralModel& model, int network, const TransitionData& data)
      : model_(model), inputs_(model.inputs(), data.size()), targets_(data.size()), buffer_(model.weights_per_network()) {
    for (Eigen::Index k = 0; k < data.size(); ++k) {
      model.scaled_input(network, data.x.col(k), data.u.col(k), inputs_.col(k));
      targets_(k) = model.scaled_target(network, data.x.col(k), data.x_next.col(k));
    }
  }
  Eigen::Index num_params() const override { return model_.weights_per_network(); }
  Eigen::Index num_samples() const override { return targets_.size(); }
  void evaluate(const Eigen::VectorXd& w, const SampleIndices& samples, Eigen::VectorXd& residuals,
                Eigen::MatrixXd* jacobian) const override {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Eigen::Index q = samples[k];
      const auto row = static_cast<Eigen::Index>(k);
      const double y = model_.network_output(w.data(), inputs_.col(q).data(), jacobian ? buffer_.data() : nullptr);
      residuals(row) = targets_(q) - y;
      if (jacobian) jacobian->row(row) = buffer_.transpose();
    }
  }

 private:
  const NeuralModel& model_;
  Eigen::MatrixXd inputs_;  // inputs() x K
  Eigen::VectorXd targets_;
  mutable Eigen::VectorXd buffer_;  // one Jacobian row; evaluate() is not called concurrently
};

void check_data(const NeuralModel& model, const TransitionData& data) {
  if (data.x.rows() != model.states() || data.x_next.rows() != model.states() || data.u.rows() != model.joints() ||
      data.u.cols() != data.size() || data.x_next.cols() != data.size())
    throw std::invalid_argument(fmt::format("TransitionData: expected x, x_next {0} x K and u {1} x K for {1} joints",
                                            model.states(), model.joints()));
}

// Mean and standard deviation of each row (scale 1 for a constant row, so it can be divided by).
void row_stats(const Eigen::MatrixXd& m, Eigen::VectorXd& mean, Eigen::VectorXd& scale) {
  mean = m.rowwise().mean();
  scale = ((m.colwise() - mean).array().square().rowwise().sum() / std::max<Eigen::Index>(m.cols() - 1, 1)).sqrt();
  for (Eigen::Index r = 0; r < scale.size(); ++r)
    if (!(scale(r) > 1e-12 * std::max(1.0, std::abs(mean(r))))) scale(r) = 1.0;
}

}  // namespace

TransitionData transitions_from_trajectory(const Eigen::MatrixXd& states, const Eigen::MatrixXd& voltages) {
  if (states.cols() != voltages.cols() + 1 || states.rows() != 2 * voltages.rows())
    throw std::invalid_argument(fmt::format("transitions_from_trajectory: states {}x{} need voltages {}x{}, got {}x{}",
                                            states.rows(), states.cols(), states.rows() / 2, states.cols() - 1,
                                            voltages.rows(), voltages.cols()));
  const Eigen::Index K = voltages.cols();
  return {states.leftCols(K), voltages, states.rightCols(K)};
}

ModelScaling fit_scaling(const TransitionData& data) {
  if (data.size() == 0) throw std::invalid_argument("fit_scaling: no transitions");
  ModelScaling s;
  row_stats(data.x, s.state_offset, s.state_scale);
  row_stats(data.u, s.voltage_offset, s.voltage_scale);
  row_stats(data.x_next - data.x, s.delta_offset, s.delta_scale);
  return s;
}

double network_mse(const NeuralModel& model, int network, const TransitionData& data, const SampleIndices& samples) {
  check_data(model, data);
  if (samples.empty()) return 0.0;
  double sum = 0.0;
  for (const Eigen::Index k : samples) {
    const double err = model.predict_state(network, data.x.col(k), data.u.col(k)) - data.x_next(network, k);
    sum += err * err;
  }
  return sum / static_cast<double>(samples.size());
}

OfflineReport train_offline(NeuralModel& model, const TransitionData& data, const OfflineOptions& options) {
  check_data(model, data);
  if (options.fit_scaling) model.set_scaling(fit_scaling(data));
  if (options.initialize_weights) model.initialize_weights(options.seed);
  OfflineReport report;
  report.split = split_samples(data.size(), options.train_fraction, options.validation_fraction, options.seed);
  for (int i = 0; i < model.networks(); ++i) {
    const NetworkFit fit(model, i, data);
    Eigen::VectorXd w = model.weights(i);
    NetworkTrainingReport net;
    // Standardised MSE times scale^2 is the MSE of the predicted state itself.
    const double unit = std::pow(model.scaling().delta_scale(i), 2);
    LmOptions lm = options.lm;
    if (options.progress)
      lm.on_epoch = [&, i, inner = options.lm.on_epoch](const LmEpoch& e) {
        if (inner) inner(e);
        LmEpoch scaled = e;
        scaled.train_mse *= unit;
        scaled.validation_mse *= unit;
        options.progress(i, scaled);
      };
    net.lm = levenberg_marquardt(fit, w, report.split.train, report.split.validation, lm);
    model.set_weights(i, w);
    for (LmEpoch& epoch : net.lm.history) {
      epoch.train_mse *= unit;
      epoch.validation_mse *= unit;
    }
    net.train_mse = unit * mean_squared_residual(fit, w, report.split.train);
    net.validation_mse = unit * mean_squared_residual(fit, w, report.split.validation);
    net.test_mse = unit * mean_squared_residual(fit, w, report.split.test);
    report.networks.push_back(std::move(net));
  }
  return report;
}

// ---- on-line ----------------------------------------------------------------------------------

OnlineTrainer::OnlineTrainer(const NeuralModel& model, const OnlineOptions& options)
    : options_(options), joints_(model.joints()), inputs_(model.inputs()), params_(model.weights_per_network()) {
  if (!(options.mu >= 0)) throw std::invalid_argument("OnlineTrainer: mu must be >= 0");
  if (options.window < 1) throw std::invalid_argument("OnlineTrainer: window must be >= 1");
  const int W = options.window, n2 = 2 * joints_;
  x_.resize(n2, W);
  u_.resize(joints_, W);
  x_next_.resize(n2, W);
  Jt_.resize(params_, W);
  e_.resize(W);
  s_.resize(inputs_);
  dw_.resize(params_);
  w_trial_.resize(params_);
  A_.resize(W, W);
  status_.assign(static_cast<std::size_t>(n2), OnlineStatus::kNoData);
}

void OnlineTrainer::add_transition(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                   const Eigen::Ref<const Eigen::VectorXd>& x_next) {
  if (x.size() != x_.rows() || u.size() != u_.rows() || x_next.size() != x_.rows())
    throw std::invalid_argument("OnlineTrainer::add_transition: size mismatch");
  x_.col(next_) = x;
  u_.col(next_) = u;
  x_next_.col(next_) = x_next;
  next_ = (next_ + 1) % options_.window;
  fill_ = std::min(fill_ + 1, options_.window);
}

OnlineStatus OnlineTrainer::update_network(NeuralModel& model, int network) {
  if (model.joints() != joints_ || model.weights_per_network() != params_)
    throw std::invalid_argument("OnlineTrainer: model shape differs from the one it was built for");
  OnlineStatus& status = status_.at(static_cast<std::size_t>(network));
  if (fill_ == 0) return status = OnlineStatus::kNoData;
  const double* w = model.weights_data(network);
  for (int k = 0; k < fill_; ++k) {
    model.scaled_input(network, x_.col(k), u_.col(k), s_);
    const double y = model.network_output(w, s_.data(), Jt_.col(k).data());
    e_(k) = model.scaled_target(network, x_.col(k), x_next_.col(k)) - y;
  }
  const double mu = options_.mu;
  if (fill_ == 1) {
    // Closed form: J is 1 x p, so J J^T + mu is a scalar.
    dw_ = Jt_.col(0) * (e_(0) / (Jt_.col(0).squaredNorm() + mu));
  } else {
    // dw = J^T (J J^T + mu I)^-1 e: a W x W system instead of p x p.
    Eigen::Ref<Eigen::MatrixXd> A = A_.topLeftCorner(fill_, fill_);
    for (int a = 0; a < fill_; ++a)
      for (int b = 0; b <= a; ++b) A(a, b) = Jt_.col(a).dot(Jt_.col(b));  // lower half is enough
    A.diagonal().array() += mu;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);  // in place: no allocation
    if (llt.info() != Eigen::Success) return status = OnlineStatus::kRejected;
    Eigen::Ref<Eigen::VectorXd> e = e_.head(fill_);
    llt.solveInPlace(e);
    dw_.noalias() = Jt_.leftCols(fill_) * e;
  }
  w_trial_ = Eigen::Map<const Eigen::VectorXd>(w, params_) + dw_;
  if (!w_trial_.allFinite()) return status = OnlineStatus::kRejected;
  model.set_weights(network, w_trial_);
  return status = OnlineStatus::kUpdated;
}

int OnlineTrainer::update(NeuralModel& model) {
  int rejected = 0;
  for (int i = 0; i < model.networks(); ++i)
    rejected += update_network(model, i) == OnlineStatus::kRejected;
  return rejected;
}

int OnlineTrainer::update(NeuralModel& model, const Eigen::Ref<const Eigen::VectorXd>& x,
                          const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& x_next) {
  add_transition(x, u, x_next);
  return update(model);
}

}  // namespace armsim
