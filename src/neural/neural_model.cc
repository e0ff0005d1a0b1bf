#include <armsim/neural/neural_model.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

namespace armsim {

std::string default_weights_file(const std::string& model_file) {
  std::filesystem::path p(model_file);
  return p.replace_extension(".neural.json").string();
}
namespace {

constexpr const char* kFormatName = "armsim-neural-model";
constexpr int kFormatVersion = 1;
constexpr const char* kOutputKind = "standardised state change";
constexpr int kMaxNetworks = 2 * NeuralModel::kMaxJoints;
constexpr int kMaxInputs = kMaxNetworks + 1;

template <class Matrix>
void require_size(const Matrix& m, Eigen::Index rows, Eigen::Index cols, const char* what) {
  if (m.rows() != rows || m.cols() != cols)
    throw std::invalid_argument(fmt::format("NeuralModel: {} is {}x{}, expected {}x{}", what,
                                            m.rows(), m.cols(), rows, cols));
}

// MATLAB's tansig: tanh written through one exp, about twice as fast as std::tanh here (the forward
// pass is mostly these calls); differs from tanh by a few ulp, ~1e-16 absolute near zero.
inline double tansig(double a) { return 2.0 / (1.0 + std::exp(-2.0 * a)) - 1.0; }

// Uniform in [lo, hi) from a 64-bit Mersenne twister, spelled out so that results do not depend
// on the standard library's distribution implementation.
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1p-53;
}

}  // namespace

NeuralModel::NeuralModel(int joints, int hidden) : joints_(joints), hidden_(hidden) {
  if (joints < 1 || joints > kMaxJoints)
    throw std::invalid_argument(fmt::format("NeuralModel: joints = {} not in [1, {}]", joints, kMaxJoints));
  if (hidden < 1) throw std::invalid_argument(fmt::format("NeuralModel: hidden = {} < 1", hidden));
  const int n2 = states();
  set_scaling({Eigen::VectorXd::Zero(n2), Eigen::VectorXd::Ones(n2), Eigen::VectorXd::Zero(joints),
               Eigen::VectorXd::Ones(joints), Eigen::VectorXd::Zero(n2), Eigen::VectorXd::Ones(n2)});
  weights_ = Eigen::MatrixXd::Zero(weights_per_network(), networks());
  by_weight_ = weights_;
}

namespace {
bool is_sha256_hex(const std::string& s) {
  return s.size() == 64 && s.find_first_not_of("0123456789abcdef") == std::string::npos;
}
}  // namespace

void NeuralModel::set_trained_for(const TrainedFor& t) {
  if (!(std::isfinite(t.sample_time_s) && t.sample_time_s >= 0))
    throw std::invalid_argument(fmt::format("sample time {} is not a finite number >= 0", t.sample_time_s));
  if (!t.arm_sha256.empty() && !is_sha256_hex(t.arm_sha256))
    throw std::invalid_argument(fmt::format("'{}' is not a SHA-256 in 64 lower-case hex digits", t.arm_sha256));
  if (t.arm_file.find('\0') != std::string::npos) throw std::invalid_argument("the arm file's name holds a NUL character");
  trained_for_ = t;
}

void NeuralModel::set_scaling(const ModelScaling& scaling) {
  const auto check = [](const Eigen::VectorXd& offset, const Eigen::VectorXd& scale, int size,
                        const char* name) {
    if (offset.size() != size || scale.size() != size)
      throw std::invalid_argument(fmt::format("NeuralModel: {} scaling must have {} entries", name, size));
    if (!offset.allFinite() || !scale.allFinite() || (scale.array() <= 0).any())
      throw std::invalid_argument(fmt::format("NeuralModel: {} scaling must be finite with positive scales", name));
  };
  check(scaling.state_offset, scaling.state_scale, states(), "state");
  check(scaling.voltage_offset, scaling.voltage_scale, joints_, "voltage");
  check(scaling.delta_offset, scaling.delta_scale, states(), "delta");
  scaling_ = scaling;
  inv_state_scale_ = scaling.state_scale.cwiseInverse();
  inv_voltage_scale_ = scaling.voltage_scale.cwiseInverse();
}

void NeuralModel::check_network(int network) const {
  if (network < 0 || network >= networks())
    throw std::out_of_range(fmt::format("NeuralModel: network {} not in [0, {})", network, networks()));
}

Eigen::VectorXd NeuralModel::weights(int network) const {
  check_network(network);
  return weights_.col(network);
}

void NeuralModel::set_weights(int network, const Eigen::VectorXd& w) {
  check_network(network);
  if (w.size() != weights_per_network())
    throw std::invalid_argument(fmt::format("NeuralModel: network {} needs {} weights, got {}",
                                            network, weights_per_network(), w.size()));
  weights_.col(network) = w;
  by_weight_.col(network) = w;
}

void NeuralModel::initialize_weights(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const int R = inputs(), H = hidden_;
  const double magnitude = 0.7 * std::pow(static_cast<double>(H), 1.0 / R);
  for (int i = 0; i < networks(); ++i) {
    double* w = weights_.col(i).data();
    double* b1 = w + H * R;
    double* W2 = b1 + H;
    for (int h = 0; h < H; ++h) {
      Eigen::Map<Eigen::VectorXd> row(w + h * R, R);
      do {
        for (int r = 0; r < R; ++r) row(r) = uniform(rng, -1.0, 1.0);
      } while (row.norm() < 1e-3);  // a direction needs a usable norm
      row *= magnitude / row.norm();
      const double spread = H == 1 ? 0.0 : -1.0 + 2.0 * h / (H - 1);
      b1[h] = spread == 0.0 ? 0.0 : magnitude * spread * (row(0) < 0 ? -1.0 : 1.0);
    }
    for (int h = 0; h <= H; ++h) W2[h] = uniform(rng, -0.5, 0.5);  // W2 and b2
  }
  by_weight_ = weights_;
}

// ---- forward passes -----------------------------------------------------------------------------

namespace {
// One hidden neuron: tansig(bias + row . s), summed in input order (every forward pass shares it).
inline double neuron(const double* row, double bias, const double* s, int R) {
  double a = bias;
  for (int r = 0; r < R; ++r) a += row[r] * s[r];
  return tansig(a);
}
}  // namespace

double NeuralModel::network_output(const double* w, const double* s, double* dy_dw) const {
  const int R = inputs(), H = hidden_;
  const double* b1 = w + H * R;
  const double* W2 = b1 + H;
  double y = W2[H];
  for (int h = 0; h < H; ++h) {
    const double t = neuron(w + h * R, b1[h], s, R);
    y += W2[h] * t;
    if (dy_dw) {
      const double g = W2[h] * (1.0 - t * t);
      for (int r = 0; r < R; ++r) dy_dw[h * R + r] = g * s[r];
      dy_dw[H * R + h] = g;
      dy_dw[H * R + H + h] = t;
    }
  }
  if (dy_dw) dy_dw[H * (R + 2)] = 1.0;
  return y;
}

void NeuralModel::scale_state(const Eigen::Ref<const Eigen::VectorXd>& x, double* s) const {
  for (int k = 0; k < states(); ++k) s[k] = (x(k) - scaling_.state_offset(k)) * inv_state_scale_(k);
}

void NeuralModel::scaled_input(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> s) const {
  check_network(network);
  require_size(x, states(), 1, "x");
  require_size(u, joints_, 1, "u");
  require_size(s, inputs(), 1, "s");
  scale_state(x, s.data());
  const int j = network % joints_;
  s(states()) = (u(j) - scaling_.voltage_offset(j)) * inv_voltage_scale_(j);
}

double NeuralModel::scaled_target(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& x_next) const {
  check_network(network);
  return (x_next(network) - x(network) - scaling_.delta_offset(network)) / scaling_.delta_scale(network);
}

double NeuralModel::predict_state(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& u) const {
  double s[kMaxInputs];
  scaled_input(network, x, u, Eigen::Map<Eigen::VectorXd>(s, inputs()));
  return x(network) + scaling_.delta_offset(network) +
         scaling_.delta_scale(network) * network_output(weights_data(network), s);
}

double NeuralModel::weight_jacobian(int network, const Eigen::Ref<const Eigen::VectorXd>& x,
                                    const Eigen::Ref<const Eigen::VectorXd>& u,
                                    Eigen::Ref<Eigen::VectorXd> dxnext_dw) const {
  require_size(dxnext_dw, weights_per_network(), 1, "dxnext_dw");
  double s[kMaxInputs];
  scaled_input(network, x, u, Eigen::Map<Eigen::VectorXd>(s, inputs()));
  const double scale = scaling_.delta_scale(network);
  const double y = network_output(weights_data(network), s, dxnext_dw.data());
  dxnext_dw *= scale;
  return x(network) + scaling_.delta_offset(network) + scale * y;
}

void NeuralModel::predict_into(const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> x_next) const {
  require_size(x, states(), 1, "x");
  require_size(u, joints_, 1, "u");
  require_size(x_next, states(), 1, "x_next");
  predict_all(x, u, x_next, nullptr, nullptr);
}

void NeuralModel::predict_into(const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd> dxnext_dx,
                               Eigen::Ref<Eigen::MatrixXd> dxnext_du) const {
  require_size(x, states(), 1, "x");
  require_size(u, joints_, 1, "u");
  require_size(x_next, states(), 1, "x_next");
  require_size(dxnext_dx, states(), states(), "dxnext_dx");
  require_size(dxnext_du, states(), joints_, "dxnext_du");
  predict_all(x, u, x_next, &dxnext_dx, &dxnext_du);
}

// Every network's sums in the order of neuron() and network_output() (so the same bits as
// predict_state), but each step done for all 2n networks at once: with by_weight_, one weight of
// every network is a contiguous row, and the loops over the networks vectorise.
void NeuralModel::predict_all(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                              Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd>* dx,
                              Eigen::Ref<Eigen::MatrixXd>* du) const {
  // The loops over the networks are short: with their length known at compile time (the common
  // arms: 2, 3 and 6 joints) they unroll without run-time checks.
  switch (networks()) {
    case 4: return predict_sized<4>(x, u, x_next, dx, du);
    case 6: return predict_sized<6>(x, u, x_next, dx, du);
    case 12: return predict_sized<12>(x, u, x_next, dx, du);
    default: return predict_sized<0>(x, u, x_next, dx, du);
  }
}

template <int kNetworks>
void NeuralModel::predict_sized(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd>* dx,
                                Eigen::Ref<Eigen::MatrixXd>* du) const {
  const int N = kNetworks > 0 ? kNetworks : networks(), R = inputs(), H = hidden_;
  double s[kMaxInputs];                         // the scaled states, inputs 0 .. R - 2 of every network
  double v[kMaxNetworks];                       // input R - 1 of network i: its joint's scaled voltage
  double a[kMaxNetworks], y[kMaxNetworks], g[kMaxNetworks];
  double dy[kMaxInputs * kMaxNetworks];         // d y_i / d s_r at r N + i
  scale_state(x, s);
  for (int i = 0; i < N; ++i) {
    const int j = i % joints_;
    v[i] = (u(j) - scaling_.voltage_offset(j)) * inv_voltage_scale_(j);
  }
  const double* W1 = by_weight_.data();  // W1(h, r) of network i at (h R + r) N + i
  const double* b1 = W1 + H * R * N;
  const double* W2 = b1 + H * N;
  const double* b2 = W2 + H * N;
  for (int i = 0; i < N; ++i) y[i] = b2[i];
  if (dx) std::fill(dy, dy + R * N, 0.0);
  for (int h = 0; h < H; ++h) {
    const double* row = W1 + h * R * N;
    for (int i = 0; i < N; ++i) a[i] = b1[h * N + i];
    for (int r = 0; r < R - 1; ++r) {
      const double* w = row + r * N;
      const double sr = s[r];
      for (int i = 0; i < N; ++i) a[i] += w[i] * sr;
    }
    const double* wu = row + (R - 1) * N;
    for (int i = 0; i < N; ++i) a[i] += wu[i] * v[i];
    for (int i = 0; i < N; ++i) a[i] = tansig(a[i]);
    for (int i = 0; i < N; ++i) y[i] += W2[h * N + i] * a[i];
    if (!dx) continue;
    // dy/ds = sum_h W2_h (1 - t_h^2) W1(h, :).
    for (int i = 0; i < N; ++i) g[i] = W2[h * N + i] * (1.0 - a[i] * a[i]);
    for (int r = 0; r < R; ++r) {
      const double* w = row + r * N;
      double* d = dy + r * N;
      for (int i = 0; i < N; ++i) d[i] += g[i] * w[i];
    }
  }
  const double* scale = scaling_.delta_scale.data();
  for (int i = 0; i < N; ++i) x_next(i) = x(i) + scaling_.delta_offset(i) + scale[i] * y[i];
  if (!dx) return;
  for (int k = 0; k < N; ++k) {
    double* out = dx->col(k).data();
    const double* d = dy + k * N;
    const double inv = inv_state_scale_(k);
    for (int i = 0; i < N; ++i) out[i] = scale[i] * d[i] * inv;
  }
  for (int i = 0; i < N; ++i) (*dx)(i, i) += 1.0;  // the network predicts the change: x_next_i = x_i + ...
  du->setZero();
  const double* d = dy + (R - 1) * N;
  for (int i = 0; i < N; ++i) {
    const int j = i % joints_;
    (*du)(i, j) = scale[i] * d[i] * inv_voltage_scale_(j);
  }
}

Eigen::VectorXd NeuralModel::predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& u) const {
  Eigen::VectorXd x_next(states());
  predict_into(x, u, x_next);
  return x_next;
}

Eigen::VectorXd NeuralModel::predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& u,
                                     Eigen::MatrixXd* dxnext_dx, Eigen::MatrixXd* dxnext_du) const {
  Eigen::VectorXd x_next(states());
  if (!dxnext_dx && !dxnext_du) {
    predict_into(x, u, x_next);
    return x_next;
  }
  // Write into the caller's matrices when given, else into local scratch.
  Eigen::MatrixXd local_dx, local_du;
  Eigen::MatrixXd& dx = dxnext_dx ? *dxnext_dx : local_dx;
  Eigen::MatrixXd& du = dxnext_du ? *dxnext_du : local_du;
  dx.resize(states(), states());
  du.resize(states(), joints_);
  predict_into(x, u, x_next, dx, du);
  return x_next;
}

// ---- weights file ------------------------------------------------------------------------------

namespace {

using nlohmann::json;

[[noreturn]] void file_error(const std::string& path, const std::string& field, const std::string& what) {
  throw ModelFileError(fmt::format("neural model file '{}': field '{}': {}", path, field, what));
}

const json& member(const json& object, const std::string& key, const std::string& path,
                   const std::string& field) {
  if (!object.is_object()) file_error(path, field.empty() ? "(document)" : field, "expected an object");
  const auto it = object.find(key);
  if (it == object.end()) file_error(path, field.empty() ? key : field + "." + key, "missing");
  return *it;
}

// Read as 64 bits and range-checked before narrowing, so 2^32 + 3 never becomes 3.
int read_int(const json& object, const std::string& key, const std::string& path, int min, int max) {
  const json& v = member(object, key, path, "");
  const std::string range = fmt::format("expected an integer between {} and {}", min, max);
  if (!v.is_number_integer()) file_error(path, key, range);
  // nlohmann keeps non-negative integers as unsigned 64 bits, negative ones as signed.
  const bool in_range =
      v.is_number_unsigned()
          ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(max) && static_cast<std::int64_t>(v.get<std::uint64_t>()) >= min
          : v.get<std::int64_t>() >= min && v.get<std::int64_t>() <= max;
  if (!in_range) file_error(path, key, fmt::format("{} (got {})", range, v.dump()));
  return static_cast<int>(v.get<std::int64_t>());
}

Eigen::VectorXd read_vector(const json& v, Eigen::Index size, const std::string& path,
                            const std::string& field) {
  if (!v.is_array()) file_error(path, field, "expected an array of numbers");
  if (static_cast<Eigen::Index>(v.size()) != size)
    file_error(path, field, fmt::format("expected {} numbers, got {}", size, v.size()));
  Eigen::VectorXd out(size);
  for (Eigen::Index k = 0; k < size; ++k) {
    if (!v[k].is_number()) file_error(path, fmt::format("{}[{}]", field, k), "expected a number");
    out(k) = v[k].get<double>();
    if (!std::isfinite(out(k))) file_error(path, fmt::format("{}[{}]", field, k), "expected a finite number");
  }
  return out;
}

nlohmann::ordered_json to_json_array(const Eigen::VectorXd& v, const std::string& path, const std::string& field) {
  if (!v.allFinite()) file_error(path, field, "non-finite value cannot be saved");
  return nlohmann::ordered_json(std::vector<double>(v.data(), v.data() + v.size()));
}

// The optional TrainedFor fields: absent is "not recorded"; present, they must be well formed.
TrainedFor read_trained_for(const json& doc, const std::string& path) {
  TrainedFor t;
  if (const auto it = doc.find("sample_time_s"); it != doc.end()) {
    if (!it->is_number() || !(it->get<double>() > 0) || !std::isfinite(it->get<double>()))
      file_error(path, "sample_time_s", fmt::format("expected a finite number of seconds > 0 (got {})", it->dump()));
    t.sample_time_s = it->get<double>();
  }
  if (const auto it = doc.find("arm_file"); it != doc.end()) {
    if (!it->is_string() || it->get<std::string>().empty() || it->get<std::string>().find('\0') != std::string::npos)
      file_error(path, "arm_file", "expected the arm's file name");
    t.arm_file = it->get<std::string>();
  }
  if (const auto it = doc.find("arm_sha256"); it != doc.end()) {
    if (!it->is_string() || !is_sha256_hex(it->get<std::string>()))
      file_error(path, "arm_sha256", "expected a SHA-256 in 64 lower-case hex digits");
    t.arm_sha256 = it->get<std::string>();
  }
  return t;
}

}  // namespace

void NeuralModel::save(const std::string& path) const {
  // nlohmann-json writes doubles with the shortest representation that reads back exactly;
  // ordered_json keeps the fields in this (readable) order.
  using ojson = nlohmann::ordered_json;
  ojson scaling = {
      {"state_offset", to_json_array(scaling_.state_offset, path, "scaling.state_offset")},
      {"state_scale", to_json_array(scaling_.state_scale, path, "scaling.state_scale")},
      {"voltage_offset", to_json_array(scaling_.voltage_offset, path, "scaling.voltage_offset")},
      {"voltage_scale", to_json_array(scaling_.voltage_scale, path, "scaling.voltage_scale")},
      {"delta_offset", to_json_array(scaling_.delta_offset, path, "scaling.delta_offset")},
      {"delta_scale", to_json_array(scaling_.delta_scale, path, "scaling.delta_scale")}};
  ojson nets = ojson::array();
  for (int i = 0; i < networks(); ++i) {
    const std::string name = i < joints_ ? fmt::format("q{}", i + 1) : fmt::format("qdot{}", i - joints_ + 1);
    nets.push_back({{"predicts", name},
                    {"weights", to_json_array(weights(i), path, fmt::format("networks[{}].weights", i))}});
  }
  ojson doc = {{"format", kFormatName}, {"version", kFormatVersion}, {"joints", joints_}};
  // What the networks were trained for, beside the joint count (recorded by `armsim train`).
  if (trained_for_.sample_time_s > 0) doc["sample_time_s"] = trained_for_.sample_time_s;
  if (!trained_for_.arm_file.empty()) doc["arm_file"] = trained_for_.arm_file;
  if (!trained_for_.arm_sha256.empty()) doc["arm_sha256"] = trained_for_.arm_sha256;
  doc["hidden"] = hidden_;
  doc["output"] = kOutputKind;
  doc["weight_order"] = "W1 row-major by neuron, b1, W2, b2";
  doc["scaling"] = scaling;
  doc["networks"] = nets;
  std::ofstream out(path);
  if (!out) throw ModelFileError(fmt::format("neural model file '{}': cannot open for writing", path));
  out << doc.dump(1) << '\n';
  if (!out.flush()) throw ModelFileError(fmt::format("neural model file '{}': write failed", path));
}

NeuralModel NeuralModel::load(const std::string& path, int expected_joints) {
  // Checked before reading: a directory opens as a stream on Linux, and a wrong 200 MB file would
  // cost minutes and gigabytes before the parser refused it.
  std::error_code ec;
  if (path.find('\0') != std::string::npos) throw ModelFileError("neural model file: the path holds a NUL character");
  if (std::filesystem::is_directory(path, ec))
    throw ModelFileError(fmt::format("neural model file '{}': is a directory, not a weights file", path));
  if (!std::filesystem::is_regular_file(path, ec))
    throw ModelFileError(fmt::format("neural model file '{}': no such file", path));
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec || bytes > kMaxFileBytes)
    throw ModelFileError(fmt::format("neural model file '{}': {} bytes, more than the {} a weights file may have", path,
                                     bytes, kMaxFileBytes));
  std::ifstream in(path);
  if (!in) throw ModelFileError(fmt::format("neural model file '{}': cannot open for reading", path));
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {  // syntax errors, and numbers beyond a double (1e999)
    throw ModelFileError(fmt::format("neural model file '{}': not valid JSON: {}", path, e.what()));
  }
  const json& format = member(doc, "format", path, "");
  if (format != kFormatName) file_error(path, "format", fmt::format("expected \"{}\"", kFormatName));
  const int version = read_int(doc, "version", path, 0, 1 << 30);
  if (version != kFormatVersion)
    file_error(path, "version", fmt::format("version {} not supported (expected {})", version, kFormatVersion));
  if (member(doc, "output", path, "") != kOutputKind)
    file_error(path, "output", fmt::format("expected \"{}\"", kOutputKind));
  const int joints = read_int(doc, "joints", path, 1, kMaxJoints);
  const int hidden = read_int(doc, "hidden", path, 1, kMaxHidden);
  if (expected_joints > 0 && joints != expected_joints)
    file_error(path, "joints", fmt::format("file has {} joints, expected {}", joints, expected_joints));

  NeuralModel model(joints, hidden);
  model.trained_for_ = read_trained_for(doc, path);
  const json& s = member(doc, "scaling", path, "");
  // Scales divide: each must be > 0, named here rather than as the whole "scaling" table.
  const auto vec = [&](const char* key, Eigen::Index size) {
    Eigen::VectorXd v = read_vector(member(s, key, path, "scaling"), size, path, std::string("scaling.") + key);
    if (std::string(key).find("scale") != std::string::npos)
      for (Eigen::Index k = 0; k < size; ++k)
        if (!(v(k) > 0)) file_error(path, fmt::format("scaling.{}[{}]", key, k), "a scale must be > 0");
    return v;
  };
  ModelScaling scaling{vec("state_offset", 2 * joints), vec("state_scale", 2 * joints),
                       vec("voltage_offset", joints),   vec("voltage_scale", joints),
                       vec("delta_offset", 2 * joints), vec("delta_scale", 2 * joints)};
  try {
    model.set_scaling(scaling);
  } catch (const std::invalid_argument& e) {
    file_error(path, "scaling", e.what());
  }
  const json& nets = member(doc, "networks", path, "");
  if (!nets.is_array() || static_cast<int>(nets.size()) != model.networks())
    file_error(path, "networks", fmt::format("expected an array of {} networks", model.networks()));
  for (int i = 0; i < model.networks(); ++i) {
    const std::string field = fmt::format("networks[{}]", i);
    model.set_weights(i, read_vector(member(nets[i], "weights", path, field),
                                     model.weights_per_network(), path, field + ".weights"));
  }
  return model;
}

}  // namespace armsim
