#include <armsim/neural/neural_model.h>
#include <armsim/neural/neural_training.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace armsim {
namespace {

// A model with non-trivial scaling and Nguyen-Widrow weights, so every term of the chain rule matters.
NeuralModel make_model(int joints, int hidden, std::uint64_t seed) {
  NeuralModel model(joints, hidden);
  const int n2 = 2 * joints;
  ModelScaling s;
  s.state_offset = Eigen::VectorXd::LinSpaced(n2, -0.3, 0.4);
  s.state_scale = Eigen::VectorXd::LinSpaced(n2, 0.5, 2.0);
  s.voltage_offset = Eigen::VectorXd::LinSpaced(joints, 0.5, -1.0);
  s.voltage_scale = Eigen::VectorXd::LinSpaced(joints, 4.0, 6.0);
  s.delta_offset = Eigen::VectorXd::LinSpaced(n2, 0.01, -0.02);
  s.delta_scale = Eigen::VectorXd::LinSpaced(n2, 0.05, 0.3);
  model.set_scaling(s);
  model.initialize_weights(seed);
  return model;
}

Eigen::VectorXd sample_state(int joints) { return Eigen::VectorXd::LinSpaced(2 * joints, -0.7, 0.9); }
Eigen::VectorXd test_voltage(int joints) { return Eigen::VectorXd::LinSpaced(joints, 5.0, -3.0); }

TEST(NeuralModel, Sizes) {
  const NeuralModel m(3, 3);
  EXPECT_EQ(m.networks(), 6);
  EXPECT_EQ(m.inputs(), 7);
  EXPECT_EQ(m.weights_per_network(), 3 * 7 + 3 + 3 + 1);
  EXPECT_THROW(NeuralModel(0, 3), std::invalid_argument);
  EXPECT_THROW(NeuralModel(3, 0), std::invalid_argument);
}

TEST(NeuralModel, ZeroWeightsPredictStateChangeOffset) {
  NeuralModel m = make_model(3, 3, 1);
  for (int i = 0; i < m.networks(); ++i) m.set_weights(i, Eigen::VectorXd::Zero(m.weights_per_network()));
  const Eigen::VectorXd x = sample_state(3);
  EXPECT_TRUE(m.predict(x, test_voltage(3)).isApprox(x + m.scaling().delta_offset, 1e-15));
}

TEST(NeuralModel, WeightOrderingIsAppendixOrder) {
  // One joint: R = 3 inputs [q, qdot, u], H = 2. Identity scaling. Weights of network 1 (qdot):
  //   W1 = [[0.1, 0.2, 0.3], [-0.4, 0.5, -0.6]] row-major, b1 = [0.05, -0.05], W2 = [1.5, -2.0], b2 = 0.25.
  NeuralModel m(1, 2);
  Eigen::VectorXd w(11);
  w << 0.1, 0.2, 0.3, -0.4, 0.5, -0.6, 0.05, -0.05, 1.5, -2.0, 0.25;
  m.set_weights(1, w);
  EXPECT_EQ(m.weights(1), w);
  const Eigen::Vector2d x(0.2, -0.5);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 2.0);
  // a1 = 0.05 + 0.1*0.2 + 0.2*(-0.5) + 0.3*2 = 0.57;  a2 = -0.05 - 0.08 - 0.25 - 1.2 = -1.58
  // qdot_next = qdot + 0.25 + 1.5 tanh(0.57) - 2 tanh(-1.58)
  const double expected = -0.5 + 0.25 + 1.5 * std::tanh(0.57) - 2.0 * std::tanh(-1.58);
  EXPECT_NEAR(m.predict(x, u)(1), expected, 1e-15);
  EXPECT_DOUBLE_EQ(m.predict(x, u)(0), 0.2);  // network 0 still all zero
  EXPECT_THROW(m.set_weights(1, Eigen::VectorXd::Zero(10)), std::invalid_argument);
  EXPECT_THROW(m.weights(2), std::out_of_range);
}

TEST(NeuralModel, PredictFormsAgree) {
  const NeuralModel m = make_model(3, 3, 7);
  const Eigen::VectorXd x = sample_state(3), u = test_voltage(3);
  const Eigen::VectorXd a = m.predict(x, u);
  Eigen::MatrixXd dx, du;
  const Eigen::VectorXd b = m.predict(x, u, &dx, &du);
  Eigen::VectorXd c(6);
  m.predict_into(x, u, c);
  Eigen::VectorXd grad(m.weights_per_network());
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(a(i), b(i));
    EXPECT_EQ(a(i), c(i));
    EXPECT_EQ(a(i), m.predict_state(i, x, u));
    EXPECT_EQ(a(i), m.weight_jacobian(i, x, u, grad));
  }
  // Fixed-size arguments bind without copies; outputs may be blocks of a larger matrix.
  const Eigen::Matrix<double, 6, 1> x6 = x;
  const Eigen::Vector3d u3 = u;
  Eigen::MatrixXd store = Eigen::MatrixXd::Zero(6, 10);
  m.predict_into(x6, u3, store.col(0), store.block(0, 1, 6, 6), store.block(0, 7, 6, 3));
  EXPECT_EQ(store.col(0), a);
  EXPECT_EQ(store.block(0, 1, 6, 6), dx);
  EXPECT_EQ(store.block(0, 7, 6, 3), du);
  Eigen::VectorXd wrong(5);
  EXPECT_THROW(m.predict_into(x, u, wrong), std::invalid_argument);
}

// The predict paths (all networks at once, on their own copy of the weights) give predict_state's
// bits on other shapes too, and follow every change of the weights.
TEST(NeuralModel, PredictFollowsEveryWeightChange) {
  for (const auto& shape : {std::pair{6, 3}, std::pair{1, 1}, std::pair{16, 2}, std::pair{2, 7}}) {
    const int joints = shape.first;  // a plain local: lambdas may not capture structured bindings (clang 14)
    NeuralModel m = make_model(joints, shape.second, 5);
    const Eigen::VectorXd x = sample_state(joints), u = test_voltage(joints);
    const auto agree = [&](const char* after) {
      Eigen::MatrixXd dx, du;
      const Eigen::VectorXd a = m.predict(x, u), b = m.predict(x, u, &dx, &du);
      for (int i = 0; i < m.networks(); ++i) {
        EXPECT_EQ(a(i), m.predict_state(i, x, u)) << joints << " joints, network " << i << ", " << after;
        EXPECT_EQ(b(i), a(i)) << joints << " joints, network " << i << ", " << after;
      }
    };
    agree("initialised");
    m.set_weights(joints - 1, m.weights(0) * 0.5);
    agree("set_weights");
    OnlineTrainer trainer(m);
    trainer.update(m, x, u, x + Eigen::VectorXd::Constant(2 * joints, 0.01));
    agree("an on-line update");
    m.initialize_weights(9);
    agree("re-initialised");
  }
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

// Central differences of f: R^m -> R^k around v.
template <class F>
Eigen::MatrixXd central_differences(F f, const Eigen::VectorXd& v, double h) {
  const Eigen::VectorXd f0 = f(v);
  Eigen::MatrixXd J(f0.size(), v.size());
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    Eigen::VectorXd plus = v, minus = v;
    plus(k) += h;
    minus(k) -= h;
    J.col(k) = (f(plus) - f(minus)) / (2 * h);
  }
  return J;
}

class InputJacobian : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(InputJacobian, MatchesCentralDifferences) {
  const auto [joints, hidden] = GetParam();
  const NeuralModel m = make_model(joints, hidden, 3);
  const Eigen::VectorXd x = sample_state(joints), u = test_voltage(joints);
  Eigen::MatrixXd dx, du;
  m.predict(x, u, &dx, &du);
  const Eigen::MatrixXd dx_fd = central_differences([&](const Eigen::VectorXd& v) { return m.predict(v, u); }, x, 1e-6);
  const Eigen::MatrixXd du_fd = central_differences([&](const Eigen::VectorXd& v) { return m.predict(x, v); }, u, 1e-5);
  EXPECT_LT((dx - dx_fd).cwiseAbs().maxCoeff(), 1e-8) << dx << "\n\n" << dx_fd;
  EXPECT_LT((du - du_fd).cwiseAbs().maxCoeff(), 1e-9) << du << "\n\n" << du_fd;
  // Network i sees only the voltage of joint i mod n.
  for (int i = 0; i < 2 * joints; ++i)
    for (int j = 0; j < joints; ++j)
      if (j != i % joints) {
        EXPECT_EQ(du(i, j), 0.0);
      }
}

INSTANTIATE_TEST_SUITE_P(Shapes, InputJacobian,
                         ::testing::Values(std::pair{3, 3}, std::pair{1, 1}, std::pair{2, 5}, std::pair{4, 8}));

TEST(NeuralModel, WeightJacobianMatchesCentralDifferences) {
  for (const auto& [joints, hidden] : {std::pair{3, 3}, std::pair{2, 4}}) {
    NeuralModel m = make_model(joints, hidden, 5);
    const Eigen::VectorXd x = sample_state(joints), u = test_voltage(joints);
    for (int i = 0; i < m.networks(); ++i) {
      Eigen::VectorXd analytic(m.weights_per_network());
      m.weight_jacobian(i, x, u, analytic);
      NeuralModel probe = m;
      const Eigen::MatrixXd fd = central_differences(
          [&](const Eigen::VectorXd& w) {
            probe.set_weights(i, w);
            return Eigen::VectorXd::Constant(1, probe.predict_state(i, x, u));
          },
          m.weights(i), 1e-6);
      EXPECT_LT((analytic.transpose() - fd).cwiseAbs().maxCoeff(), 1e-9) << "network " << i;
    }
  }
}

TEST(NeuralModel, InitialisationIsSeededAndNguyenWidrow) {
  NeuralModel a(3, 3), b(3, 3), c(3, 3);
  a.initialize_weights(42);
  b.initialize_weights(42);
  c.initialize_weights(43);
  EXPECT_EQ(a.weights(4), b.weights(4));
  EXPECT_NE(a.weights(4), c.weights(4));
  // Each hidden neuron's input weights have norm 0.7 H^(1/R).
  const Eigen::VectorXd w = a.weights(0);
  for (int h = 0; h < 3; ++h) EXPECT_NEAR(w.segment(7 * h, 7).norm(), 0.7 * std::pow(3.0, 1.0 / 7.0), 1e-12);
}

// ---- file format --------------------------------------------------------------------------------

class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("armsim_nn_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // Writes a valid file, lets `edit` damage its JSON, and returns the error message of load().
  template <class Edit>
  std::string load_error(Edit edit, int expected_joints = 0) {
    const std::string p = path("edited.json");
    make_model(3, 3, 9).save(p);
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(p));
    edit(doc);
    std::ofstream(p) << doc.dump();
    try {
      NeuralModel::load(p, expected_joints);
    } catch (const ModelFileError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(p), std::string::npos) << message;
      return message;
    }
    ADD_FAILURE() << "load() did not throw";
    return {};
  }
  std::filesystem::path dir_;
};

TEST_F(ModelFile, RoundTripIsBitExact) {
  const NeuralModel m = make_model(3, 3, 11);
  m.save(path("m.json"));
  const NeuralModel back = NeuralModel::load(path("m.json"), 3);
  ASSERT_EQ(back.joints(), 3);
  ASSERT_EQ(back.hidden(), 3);
  for (int i = 0; i < 6; ++i) {
    const Eigen::VectorXd a = m.weights(i), b = back.weights(i);
    for (Eigen::Index k = 0; k < a.size(); ++k) EXPECT_EQ(a(k), b(k)) << "network " << i << " weight " << k;
  }
  EXPECT_EQ(back.scaling().state_offset, m.scaling().state_offset);
  EXPECT_EQ(back.scaling().state_scale, m.scaling().state_scale);
  EXPECT_EQ(back.scaling().voltage_offset, m.scaling().voltage_offset);
  EXPECT_EQ(back.scaling().voltage_scale, m.scaling().voltage_scale);
  EXPECT_EQ(back.scaling().delta_offset, m.scaling().delta_offset);
  EXPECT_EQ(back.scaling().delta_scale, m.scaling().delta_scale);
  EXPECT_EQ(back.predict(sample_state(3), test_voltage(3)), m.predict(sample_state(3), test_voltage(3)));
  // Other shapes, and awkward doubles (subnormal, huge, 0.1), survive too.
  NeuralModel odd = make_model(2, 5, 12);
  Eigen::VectorXd w = odd.weights(3);
  w(0) = 4.9406564584124654e-324;
  w(1) = 1.7976931348623157e308;
  w(2) = 0.1;
  w(3) = -0.0;
  odd.set_weights(3, w);
  odd.save(path("odd.json"));
  const Eigen::VectorXd w_back = NeuralModel::load(path("odd.json")).weights(3);
  for (Eigen::Index k = 0; k < w.size(); ++k) EXPECT_EQ(w_back(k), w(k));
  EXPECT_TRUE(std::signbit(w_back(3)));
}

// What the networks were trained for survives a round trip; a file without it reads as not
// recorded; a malformed record is refused naming its field.
TEST_F(ModelFile, TrainedForRoundTripsAndIsOptional) {
  NeuralModel m = make_model(3, 3, 11);
  const std::string hash(64, 'a');
  m.set_trained_for({0.05, "arm3.xml", hash});
  m.save(path("m.json"));
  const TrainedFor back = NeuralModel::load(path("m.json")).trained_for();
  EXPECT_EQ(back.sample_time_s, 0.05);
  EXPECT_EQ(back.arm_file, "arm3.xml");
  EXPECT_EQ(back.arm_sha256, hash);
  make_model(3, 3, 11).save(path("bare.json"));
  const nlohmann::json bare = nlohmann::json::parse(std::ifstream(path("bare.json")));
  EXPECT_FALSE(bare.contains("sample_time_s") || bare.contains("arm_sha256") || bare.contains("arm_file"));
  const TrainedFor none = NeuralModel::load(path("bare.json")).trained_for();
  EXPECT_EQ(none.sample_time_s, 0);
  EXPECT_TRUE(none.arm_sha256.empty());
  EXPECT_THROW(m.set_trained_for({-1, "", ""}), std::invalid_argument);
  EXPECT_THROW(m.set_trained_for({0.2, "", "ABC"}), std::invalid_argument);
  EXPECT_THROW(m.set_trained_for({0.2, "", std::string(64, 'A')}), std::invalid_argument);  // lower case only
  const std::string time_error = load_error([](nlohmann::json& d) { d["sample_time_s"] = 0; });
  EXPECT_NE(time_error.find("'sample_time_s'"), std::string::npos) << time_error;
  const std::string hash_error = load_error([](nlohmann::json& d) { d["arm_sha256"] = std::string(63, 'a'); });
  EXPECT_NE(hash_error.find("'arm_sha256'"), std::string::npos) << hash_error;
}

TEST_F(ModelFile, FileIsVersionedAndReadable) {
  make_model(3, 3, 1).save(path("m.json"));
  const nlohmann::json doc = nlohmann::json::parse(std::ifstream(path("m.json")));
  EXPECT_EQ(doc.at("format"), "armsim-neural-model");
  EXPECT_EQ(doc.at("version"), 1);
  EXPECT_EQ(doc.at("networks").size(), 6u);
  EXPECT_EQ(doc.at("networks")[3].at("predicts"), "qdot1");
}

TEST_F(ModelFile, MissingFileAndNotJson) {
  try {
    NeuralModel::load(path("absent.json"));
    FAIL();
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.json"), std::string::npos);
  }
  std::ofstream(path("bad.json")) << "{ \"format\": \"armsim-neural-model\", ";
  try {
    NeuralModel::load(path("bad.json"));
    FAIL();
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("JSON"), std::string::npos);
  }
}

TEST_F(ModelFile, MalformedFieldsNameTheField) {
  using nlohmann::json;
  const auto has = [](const std::string& message, const std::string& field) {
    return message.find("'" + field + "'") != std::string::npos;
  };
  EXPECT_TRUE(has(load_error([](json& d) { d["version"] = 2; }), "version"));
  EXPECT_TRUE(has(load_error([](json& d) { d["version"] = "1"; }), "version"));
  EXPECT_TRUE(has(load_error([](json& d) { d["format"] = "something-else"; }), "format"));
  EXPECT_TRUE(has(load_error([](json& d) { d.erase("hidden"); }), "hidden"));
  EXPECT_TRUE(has(load_error([](json& d) { d["scaling"].erase("delta_scale"); }), "scaling.delta_scale"));
  EXPECT_TRUE(has(load_error([](json& d) { d["scaling"]["state_scale"].erase(0); }), "scaling.state_scale"));
  EXPECT_TRUE(has(load_error([](json& d) { d["scaling"]["voltage_scale"][1] = -1.0; }), "scaling.voltage_scale[1]"));
  EXPECT_TRUE(has(load_error([](json& d) { d["networks"][2]["weights"].erase(0); }), "networks[2].weights"));
  EXPECT_TRUE(has(load_error([](json& d) { d["networks"][4]["weights"][3] = "x"; }), "networks[4].weights[3]"));
  EXPECT_TRUE(has(load_error([](json& d) { d["networks"][5].erase("weights"); }), "networks[5].weights"));
  EXPECT_TRUE(has(load_error([](json& d) { d["networks"].erase(5); }), "networks"));
  EXPECT_TRUE(has(load_error([](json& d) { d["hidden"] = 4; }), "networks[0].weights"));  // sizes disagree
  EXPECT_TRUE(has(load_error([](json& d) { d = json::array(); }), "(document)"));
  EXPECT_TRUE(has(load_error([](json&) {}, 2), "joints"));  // valid file, wrong arm
}

TEST_F(ModelFile, SaveRefusesNonFiniteAndUnwritablePath) {
  NeuralModel m = make_model(3, 3, 1);
  Eigen::VectorXd w = m.weights(2);
  w(5) = std::nan("");
  m.set_weights(2, w);
  EXPECT_THROW(m.save(path("nan.json")), ModelFileError);
  EXPECT_THROW(make_model(3, 3, 1).save(path("no/such/dir/m.json")), ModelFileError);
}

}  // namespace
}  // namespace armsim
