// Micro-benchmarks of the neural plant model and its training, against the targets set for the
// NMPC: one forward pass of all networks well under 1 us, one on-line update of all six networks
// <= 10 us, off-line training on data of the paper's size (220 s at 0.2 s = 1100 samples) <= 10 s.
// Runs every benchmark with repetitions (default 10, override with --benchmark_repetitions) and
// prints the median of each with the ratio measured / target.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <armsim/training/excitation.h>
#include <armsim/neural/neural_model.h>
#include <armsim/neural/neural_training.h>

namespace {

using armsim::NeuralModel;
using armsim::TransitionData;

// Stand-in plant (three first-order motor-driven joints with smooth coupling, RK4 at 10 ms)
// driven by the paper's excitation, eq. (13): the size and character of the paper's data set.
TransitionData paper_sized_data() {
  const auto derivative = [](const Eigen::Matrix<double, 6, 1>& x, const Eigen::Vector3d& u) {
    const Eigen::Vector3d q = x.head<3>(), qd = x.tail<3>();
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = qd;
    d.tail<3>() = (0.0283 * u - qd) / 0.3;
    d(4) += -0.3 * std::tanh(q(1) - 1.0) - 0.05 * std::sin(q(2));
    d(5) += -0.2 * std::tanh(q(1) + q(2)) - 0.5 * qd(0) * qd(1);
    return d;
  };
  const int K = 1100;
  Eigen::MatrixXd states(6, K + 1), volts(3, K);
  states.col(0).setZero();
  for (int k = 0; k < K; ++k) {
    volts.col(k) = armsim::paper_excitation_voltage(0.2 * k);
    Eigen::Matrix<double, 6, 1> x = states.col(k);
    const Eigen::Vector3d u = volts.col(k);
    for (int s = 0; s < 20; ++s) {
      const double h = 0.01;
      const auto k1 = derivative(x, u), k2 = derivative(x + 0.5 * h * k1, u),
                 k3 = derivative(x + 0.5 * h * k2, u), k4 = derivative(x + h * k3, u);
      x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    states.col(k + 1) = x;
  }
  return armsim::transitions_from_trajectory(states, volts);
}

const TransitionData& data() {
  static const TransitionData d = paper_sized_data();
  return d;
}

const NeuralModel& trained_model() {
  static const NeuralModel m = [] {
    NeuralModel model(3, 3);
    armsim::train_offline(model, data());
    return model;
  }();
  return m;
}

void BM_ForwardAllNetworks(benchmark::State& state) {
  const NeuralModel& m = trained_model();
  Eigen::VectorXd x_next(6);
  Eigen::Index k = 0;
  for (auto _ : state) {
    m.predict_into(data().x.col(k), data().u.col(k), x_next);
    benchmark::DoNotOptimize(x_next.data());
    benchmark::ClobberMemory();
    k = (k + 1) % data().size();
  }
}
BENCHMARK(BM_ForwardAllNetworks);

void BM_ForwardWithInputJacobians(benchmark::State& state) {
  const NeuralModel& m = trained_model();
  Eigen::VectorXd x_next(6);
  Eigen::MatrixXd dx(6, 6), du(6, 3);
  Eigen::Index k = 0;
  for (auto _ : state) {
    m.predict_into(data().x.col(k), data().u.col(k), x_next, dx, du);
    benchmark::DoNotOptimize(dx.data());
    benchmark::DoNotOptimize(du.data());
    benchmark::ClobberMemory();
    k = (k + 1) % data().size();
  }
}
BENCHMARK(BM_ForwardWithInputJacobians);

void BM_OnlineUpdateAllNetworks(benchmark::State& state) {
  NeuralModel m = trained_model();
  armsim::OnlineTrainer trainer(m, {20.0, static_cast<int>(state.range(0))});
  Eigen::Index k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(trainer.update(m, data().x.col(k), data().u.col(k), data().x_next.col(k)));
    k = (k + 1) % data().size();
  }
}
BENCHMARK(BM_OnlineUpdateAllNetworks)->Arg(1)->Arg(5);

void BM_OfflineTraining1100Samples(benchmark::State& state) {
  for (auto _ : state) {
    NeuralModel m(3, 3);
    const armsim::OfflineReport report = armsim::train_offline(m, data());
    benchmark::DoNotOptimize(report.networks.data());
  }
}
BENCHMARK(BM_OfflineTraining1100Samples)->Unit(benchmark::kMillisecond)->Iterations(2);

// Console output plus a record of each benchmark's median real and CPU time per iteration (s).
class MedianRecorder : public benchmark::ConsoleReporter {
 public:
  struct Median {
    double real, cpu;
  };
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs)
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name == "median") {
        const double unit = benchmark::GetTimeUnitMultiplier(run.time_unit);
        medians[run.run_name.str()] = {run.GetAdjustedRealTime() / unit, run.GetAdjustedCPUTime() / unit};
      }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, Median> medians;
};

}  // namespace

int main(int argc, char** argv) {
  // Repetitions unless the caller chose: a median needs several samples.
  std::vector<char*> args(argv, argv + argc);
  std::string repetitions = "--benchmark_repetitions=10";
  std::string aggregates = "--benchmark_report_aggregates_only=true";
  bool has_repetitions = false;
  for (int i = 1; i < argc; ++i) has_repetitions |= std::string(argv[i]).rfind("--benchmark_repetitions", 0) == 0;
  if (!has_repetitions) {
    args.push_back(repetitions.data());
    args.push_back(aggregates.data());
  }
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 1;
  data();
  trained_model();  // built outside the timed regions

  MedianRecorder reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // Targets (s). The Jacobian target is ours: twice the forward-pass budget.
  const std::vector<std::pair<std::string, double>> targets = {
      {"BM_ForwardAllNetworks", 1e-6},
      {"BM_ForwardWithInputJacobians", 2e-6},
      {"BM_OnlineUpdateAllNetworks/1", 10e-6},
      {"BM_OnlineUpdateAllNetworks/5", 10e-6},
      {"BM_OfflineTraining1100Samples/iterations:2", 10.0}};
  const auto pretty = [](double s) {
    return s < 1e-3 ? fmt::format("{:.3f} us", s * 1e6) : fmt::format("{:.1f} ms", s * 1e3);
  };
  fmt::print("\n{:<44} {:>12} {:>12} {:>12} {:>7}\n", "median per iteration", "real", "cpu", "target",
             "ratio");
  for (const auto& [name, target] : targets) {
    const auto it = reporter.medians.find(name);
    if (it == reporter.medians.end()) continue;  // filtered out
    const auto [real, cpu] = it->second;
    fmt::print("{:<44} {:>12} {:>12} {:>12} {:>7.3f}\n", name, pretty(real), pretty(cpu), pretty(target),
               real / target);
  }
  fmt::print("(ratio = median real time / target)\n");
  return 0;
}
