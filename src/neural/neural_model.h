// Neural plant model of the paper (sec. 3, fig. 2). For an n-joint arm with state x = [q; qdot]
// (2n) and armature voltages u (n), 2n one-hidden-layer MLPs: network i predicts state i at the
// next sample (i < n: q_i; i >= n: qdot_{i-n}) from all 2n states and the voltage of joint i mod n.
// The paper has n = 3 and 3 tanh neurons (six networks of 7 inputs).
//
// Scaling (our choice; the paper leaves it open). A network works in standardised units:
//   s        = [(x - state_offset) ./ state_scale ; (u_j - voltage_offset_j) / voltage_scale_j]
//   y        = W2 tanh(W1 s + b1) + b2                        (j = i mod n; tanh as MATLAB's tansig)
//   x_next_i = x_i + delta_offset_i + delta_scale_i * y
// i.e. it predicts the change of its state over one sample, standardised. Predicting the change
// rather than the next value takes the identity part (x_next ~ x, which dominates at a 0.2 s
// sample) out of the three neurons and makes the target O(1), which conditions LM much better.
// fit_scaling() sets offsets/scales to the mean / standard deviation of the training data.
//
// Weights of one network, as one vector of length H (R + 1) + H + 1 (R = 2n + 1 inputs), in the
// ordering of the paper's appendix: W1 row-major by neuron (W1(h, r) at h*R + r, input r in the
// order of s above), then b1 (H), then W2 (H), then b2.
//
// Thread safety: const members are safe to call concurrently; nothing allocates on the predict paths
// except the by-value convenience overloads that return a new vector.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace armsim {

// Affine maps of the model (see the header comment). Scales must be positive and finite.
struct ModelScaling {
  Eigen::VectorXd state_offset, state_scale;      // 2n
  Eigen::VectorXd voltage_offset, voltage_scale;  // n
  Eigen::VectorXd delta_offset, delta_scale;      // 2n: change of each state over one sample
};

// What a set of networks was trained for, recorded in its weights file by `armsim train`: one
// network step is one sample of this length, on the arm whose MJCF file has this SHA-256. A
// controller sampling at another rate, or driving another arm, would predict with networks that
// model something else (a 0.2 s network used every 50 ms predicts four samples ahead), so it
// refuses the file (check_trained_for in controllers/nmpc/neuro_nmpc.h). Files written before
// these fields existed read as not recorded (0 and empty).
struct TrainedFor {
  double sample_time_s = 0;  // s; 0: not recorded
  std::string arm_file;      // the arm's file name, without its folder (informative: the hash decides)
  std::string arm_sha256;    // 64 lower-case hex digits; empty: not recorded
};

// A weights file that cannot be read, or whose content is malformed or inconsistent. The message
// names the file and the offending field.
struct ModelFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An arm's default weights file: beside its model, the model's name with ".neural.json" for
// ".xml" (models/arm3.xml -> models/arm3.neural.json). `armsim train` writes it by default.
std::string default_weights_file(const std::string& model_file);

class NeuralModel {
 public:
  // Fixed upper bound so the predict paths can use stack buffers (a robot arm has far fewer joints).
  static constexpr int kMaxJoints = 16;
  // Bounds on what a weights file may ask for: the paper's networks have 3 neurons; 1000 is far
  // beyond any use and keeps a wrong file from asking for gigabytes.
  static constexpr int kMaxHidden = 1000;
  static constexpr std::uintmax_t kMaxFileBytes = 64u << 20;

  // Identity scaling and all-zero weights (so predict() returns x until trained or initialised).
  explicit NeuralModel(int joints = 3, int hidden = 3);

  int joints() const { return joints_; }
  int states() const { return 2 * joints_; }
  int networks() const { return 2 * joints_; }
  int hidden() const { return hidden_; }
  int inputs() const { return 2 * joints_ + 1; }  // per network
  int weights_per_network() const { return hidden_ * (inputs() + 2) + 1; }

  const TrainedFor& trained_for() const { return trained_for_; }
  void set_trained_for(const TrainedFor& t);  // throws std::invalid_argument on a bad time or hash
  const ModelScaling& scaling() const { return scaling_; }
  void set_scaling(const ModelScaling& scaling);  // throws std::invalid_argument on bad sizes/scales

  // Weights of one network in the appendix ordering (see the header comment).
  Eigen::VectorXd weights(int network) const;
  void set_weights(int network, const Eigen::VectorXd& w);
  // Nguyen-Widrow for the hidden layer (as MATLAB's initnw: rows of W1 random directions of norm
  // 0.7 H^(1/R), b1 spread evenly over +-that norm with the sign of W1's first column), output layer
  // uniform in [-0.5, 0.5]. Deterministic for a given seed on every platform.
  void initialize_weights(std::uint64_t seed);

  // Next state (2n) from state x (2n) and voltages u (n).
  // (Eigen::Ref parameters: a VectorXd, a fixed-size vector or a column binds without a copy.)
  Eigen::VectorXd predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                          const Eigen::Ref<const Eigen::VectorXd>& u) const;
  // Same, plus the Jacobians d x_next / d x (2n x 2n) and d x_next / d u (2n x n) if non-null
  // (resized if needed; no allocation when already the right size).
  Eigen::VectorXd predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                          const Eigen::Ref<const Eigen::VectorXd>& u,
                          Eigen::MatrixXd* dxnext_dx, Eigen::MatrixXd* dxnext_du) const;
  // Allocation-free forms: outputs may be blocks of larger matrices (e.g. a roll-out's storage).
  void predict_into(const Eigen::Ref<const Eigen::VectorXd>& x,
                    const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> x_next) const;
  void predict_into(const Eigen::Ref<const Eigen::VectorXd>& x,
                    const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> x_next,
                    Eigen::Ref<Eigen::MatrixXd> dxnext_dx, Eigen::Ref<Eigen::MatrixXd> dxnext_du) const;

  // One network: predicted x_next_i, and its gradient with respect to that network's weights
  // (length weights_per_network(), in x_next_i's units per weight).
  double predict_state(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                       const Eigen::Ref<const Eigen::VectorXd>& u) const;
  double weight_jacobian(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> dxnext_dw) const;

  // The network in its own (scaled) units, for training: s = scaled input (inputs()), target =
  // standardised change of the state, y = network output for weights w (optionally dy/dw).
  void scaled_input(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                    const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> s) const;
  double scaled_target(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                       const Eigen::Ref<const Eigen::VectorXd>& x_next) const;
  double network_output(const double* w, const double* s, double* dy_dw = nullptr) const;
  // Raw pointer to a network's weights (contiguous, appendix ordering), for training loops; they
  // change through set_weights only (which keeps the predict paths' copy in step).
  const double* weights_data(int network) const { return weights_.col(network).data(); }

  // Versioned JSON weights file ("armsim-neural-model", version 1). save() refuses non-finite
  // values and writes the TrainedFor fields (sample_time_s, arm_file, arm_sha256) when recorded;
  // load() throws ModelFileError naming the file and field on any problem, and, if
  // expected_joints > 0, when the file's joint count differs. Absent TrainedFor fields are no
  // error here (the loader that needs them says so); malformed ones are.
  void save(const std::string& path) const;
  static NeuralModel load(const std::string& path, int expected_joints = 0);

 private:
  void check_network(int network) const;
  void scale_state(const Eigen::Ref<const Eigen::VectorXd>& x, double* s) const;
  // Both predict_into: all 2n networks at once, neuron by neuron, on by_weight_ (the dxnext_dx
  // and dxnext_du blocks are written when dx is non-null).
  void predict_all(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                   Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd>* dx,
                   Eigen::Ref<Eigen::MatrixXd>* du) const;
  template <int kNetworks>  // 2n, or 0: read at run time
  void predict_sized(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                     Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd>* dx,
                     Eigen::Ref<Eigen::MatrixXd>* du) const;

  int joints_;
  int hidden_;
  TrainedFor trained_for_;
  ModelScaling scaling_;
  Eigen::VectorXd inv_state_scale_, inv_voltage_scale_;  // cached reciprocals for the hot path
  Eigen::MatrixXd weights_;                               // column i = network i
  // The same weights row-major: row w holds weight w of every network, so that the predict paths
  // evaluate one neuron of all 2n networks as vector operations over the networks.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> by_weight_;
};

}  // namespace armsim
