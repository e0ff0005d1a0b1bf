// The NMPC's cost per controller sample (on-line update plus solve), against the speed targets:
//
//  1. PUMA 560 (6 joints), closed loop in the shipped scenes puma_rectangle and puma_circle
//     (Np 5, Nc 2, 50 ms samples) with the shipped networks (models/puma560.neural.json), as
//     `armsim run <scene> -c nmpc` does: median <= 500 us and p99 <= 5 ms per sample, over all
//     samples of all repetitions of both scenes.
//  2. The paper's arm (scene rectangle, controller `nmpc`, Np = 5, Nc = 2): the per-sample median
//     was 48 us on this machine; target: not slower than 1.1 x 48 us. Also the older targets of
//     issue 4 (median <= 100 us, p99 <= 1 ms, whole scene >= 100x faster than real time).
//  3. nmpc-plus on the rectangle (Np 5, Nc 2): median <= 100 us, p99 <= 1 ms (issue 11).
//  4. nmpc-model (the NMPC on the nominal MuJoCo model) on the circle, per sample (a sweep runs it
//     200+ times): median at least 10x below the 88 ms it took with A and B by finite differences
//     of whole roll-outs (issue 12), so <= 8.8 ms. Medians on this machine since: 25 ms with the
//     substeps' linearisations chained, 16.5-17 ms with Euler on the motors' damping, and now
//     with the exact derivatives of RNE (arm/rne_derivatives.h; README, "Speed").
//  5. nmpc-rti (issue 26: one Gauss-Newton QP per sample), per sample: median <= 20 us at the
//     paper's settings (rectangle, 0.2 s samples, horizon 1.0 s in 2 blocks: Np 5, Nc 2); <= 100 us
//     at 20 ms with a 0.5 s horizon on the paper arm (rectangle); <= 300 us on the PUMA
//     (puma_circle at its scene's nmpc-rti settings); the oracle nmpc-rti-model <= 1 ms (circle,
//     20 ms, 0.5 s); each p99 at most 10 x its median. The sample time only sets the sizes: the
//     networks' rate does not change their cost.
//
// The targets are on the wall clock (as `armsim run` reports it). Each sample's CPU time (this
// thread's) is printed beside it for information: on a shared machine the wall clock also counts
// time the scheduler gave to other processes.
//
// Every result is printed as measured / target = ratio with PASS or FAIL; the exit code is 0
// whatever the numbers (shared machines are noisy; people read them).
//
//   build/bench_nmpc [--benchmark_filter=...]   (repetitions are fixed per benchmark: 5)
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <map>
#include <stdexcept>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/nmpc/nmpc.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "bench_support.h"

namespace {

using namespace armsim;

constexpr int kRepetitions = 5;
constexpr double kOracleBaselineUs = 88000;  // nmpc-model per sample, circle, at issue 12's start

using bench::scene;

// This thread's CPU time (us): on a shared machine the wall clock also counts the time the
// scheduler gave to others; the CPU time of the sample is printed beside it, for information.
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Nearest-rank percentile (p in (0, 100]).
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(rank, 1, v.size()) - 1];
}

// ---------------------------------------------------------------------------------------------
// 1. The PUMA, neural NMPC in closed loop in its shipped scenes.

struct PumaResults {
  std::vector<double> compute_us;   // every sample of every repetition (wall clock)
  std::vector<double> cpu_us;       // the same samples, this thread's CPU time
  std::vector<double> run_medians;  // per repetition
  std::vector<double> evaluations;  // cost evaluations per sample
  std::vector<double> times;        // sample instant (s) of each
  std::vector<std::string> scenes;  // scene of each
  long samples = 0, at_cap = 0;      // at_cap: samples whose solve stopped at max_evaluations
  int max_evaluations = 0;
};
PumaResults& puma_results() {
  static PumaResults r;
  return r;
}

void BM_PumaNeuralNmpc(benchmark::State& state, const char* name) {
  const Scene& s = scene(name);
  for (auto _ : state) {
    SceneStepper stepper(s, "nmpc");
    const Diagnostics diagnostics = stepper.controller().diagnostics();
    const auto evaluations = std::find_if(diagnostics.begin(), diagnostics.end(),
                                          [](const Diagnostic& d) { return d.name == "evaluations"; });
    if (evaluations == diagnostics.end()) throw std::runtime_error("nmpc logs no 'evaluations' diagnostic");
    const long steps = std::lround(s.duration / stepper.plant().timestep());
    PumaResults& r = puma_results();
    r.max_evaluations = dynamic_cast<const NmpcController&>(stepper.controller()).settings().max_evaluations;
    std::vector<double> us;
    double wall = 0;
    for (long k = 0; k < steps; ++k) {
      const double c0 = thread_cpu_us();
      if (stepper.prepare()) {
        r.cpu_us.push_back(thread_cpu_us() - c0);
        us.push_back(stepper.last_compute_us());
        wall += stepper.last_compute_us() * 1e-6;
        r.evaluations.push_back(evaluations->value());
        r.at_cap += r.evaluations.back() >= r.max_evaluations;
        r.times.push_back(stepper.time());
        r.scenes.push_back(name);
      }
      stepper.advance();
    }
    state.SetIterationTime(wall);  // the NMPC's compute calls only
    r.samples += static_cast<long>(us.size());
    r.run_medians.push_back(median(us));
    r.compute_us.insert(r.compute_us.end(), us.begin(), us.end());
    state.counters["sample_median_us"] = median(us);
    state.counters["sample_p99_us"] = percentile(us, 99);
    state.counters["samples"] = static_cast<double>(us.size());
  }
}
BENCHMARK_CAPTURE(BM_PumaNeuralNmpc, puma_rectangle, "puma_rectangle")
    ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
BENCHMARK_CAPTURE(BM_PumaNeuralNmpc, puma_circle, "puma_circle")
    ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);

// ---------------------------------------------------------------------------------------------
// 2. The paper's arm: whole scenes through run_scene, as `armsim run` does.

struct Collected {
  std::vector<double> medians, p99s, real_time_factors;
};
Collected& collected(const std::string& key) {
  static std::map<std::string, Collected> c;
  return c[key];
}

// One whole scene per iteration; reports the controller's per-sample compute (median, p99) and
// the real-time factor of the whole run as counters.
void BM_NmpcScene(benchmark::State& state, const char* name, const char* controller) {
  for (auto _ : state) {
    const RunResult r = run_scene(scene(name), controller);
    state.SetIterationTime(r.wall_time);
    Collected& c = collected(std::string(name) + "/" + controller);
    c.medians.push_back(r.metrics.step_time_us.median);
    c.p99s.push_back(r.metrics.step_time_us.p99);
    c.real_time_factors.push_back(r.sim_time / r.wall_time);
    state.counters["sample_median_us"] = r.metrics.step_time_us.median;
    state.counters["sample_p99_us"] = r.metrics.step_time_us.p99;
    state.counters["x_real_time"] = r.sim_time / r.wall_time;
  }
}
BENCHMARK_CAPTURE(BM_NmpcScene, rectangle, "rectangle", "nmpc")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
BENCHMARK_CAPTURE(BM_NmpcScene, circle, "circle", "nmpc")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
// nmpc-plus (issue 11) at the same horizons: median <= 100 us, p99 <= 1 ms per sample.
BENCHMARK_CAPTURE(BM_NmpcScene, rectangle_plus, "rectangle", "nmpc-plus")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
// nmpc-model on the circle (Np 4, Nc 2): per-sample median <= 8.8 ms (10x below 88 ms).
BENCHMARK_CAPTURE(BM_NmpcScene, circle_model, "circle", "nmpc-model")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);

// The same scenes stepped by hand, for this thread's CPU time of each controller sample (the
// stepper's prepare() on a sampling step: the controller's compute plus a few copies).
std::map<std::string, std::vector<double>>& cpu_samples() {
  static std::map<std::string, std::vector<double>> c;
  return c;
}
void BM_NmpcSceneCpu(benchmark::State& state, const char* name) {
  const Scene& s = scene(name);
  for (auto _ : state) {
    SceneStepper stepper(s, "nmpc");
    const long steps = std::lround(s.duration / stepper.plant().timestep());
    double wall = 0;
    for (long k = 0; k < steps; ++k) {
      if (k % stepper.control_every() == 0) {
        const double c0 = thread_cpu_us();
        stepper.prepare();
        cpu_samples()[name].push_back(thread_cpu_us() - c0);
        wall += stepper.last_compute_us() * 1e-6;
      } else {
        stepper.prepare();
      }
      stepper.advance();
    }
    state.SetIterationTime(wall);
  }
}
BENCHMARK_CAPTURE(BM_NmpcSceneCpu, rectangle, "rectangle")->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);

// ---------------------------------------------------------------------------------------------
// 5. nmpc-rti: whole scenes with its table's keys overridden (--set), per-sample compute.

struct RtiCase {
  const char* key;  // collected()'s
  const char* scene;
  const char* controller;
  std::vector<std::string> overrides;
  double target_us;
};
const std::vector<RtiCase>& rti_cases() {
  static const std::vector<RtiCase> cases = {
      {"paper", "rectangle", "nmpc-rti",
       {"controllers.nmpc-rti.sample_time_s=0.2", "controllers.nmpc-rti.horizon_s=1.0", "controllers.nmpc-rti.blocks=2",
        "controllers.nmpc-rti.weights=\"../arm3.neural.json\""}, 20},  // the 0.2 s networks
      {"20ms", "rectangle", "nmpc-rti",
       {"controllers.nmpc-rti.sample_time_s=0.02", "controllers.nmpc-rti.horizon_s=0.5"}, 100},
      {"puma", "puma_circle", "nmpc-rti", {}, 300},
      {"oracle", "circle", "nmpc-rti-model",
       {"controllers.nmpc-rti.sample_time_s=0.02", "controllers.nmpc-rti.horizon_s=0.5"}, 1000},
  };
  return cases;
}

void BM_RtiScene(benchmark::State& state, int index) {
  const RtiCase& c = rti_cases()[index];
  const Scene s = load_validated_scene(std::string(ARMSIM_SOURCE_DIR) + "/models/scenes/" + c.scene + ".toml", c.overrides);
  for (auto _ : state) {
    const RunResult r = run_scene(s, c.controller);
    state.SetIterationTime(r.wall_time);
    Collected& out = collected(std::string("rti/") + c.key);
    out.medians.push_back(r.metrics.step_time_us.median);
    out.p99s.push_back(r.metrics.step_time_us.p99);
    state.counters["sample_median_us"] = r.metrics.step_time_us.median;
    state.counters["sample_p99_us"] = r.metrics.step_time_us.p99;
  }
}
BENCHMARK_CAPTURE(BM_RtiScene, paper, 0)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
BENCHMARK_CAPTURE(BM_RtiScene, rectangle_20ms, 1)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
BENCHMARK_CAPTURE(BM_RtiScene, puma_circle, 2)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);
BENCHMARK_CAPTURE(BM_RtiScene, oracle_circle_20ms, 3)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(kRepetitions);

// One line of the summary: measured, target, ratio measured / target and PASS / FAIL.
void report(const std::string& what, double value, const std::string& unit, double target, bool at_most) {
  const bool met = at_most ? value <= target : value >= target;
  fmt::print("{:<48} {:>9.1f} {:<3} target {} {:>7g} {:<3} ratio {:>6.3f}  {}\n", what, value, unit,
             at_most ? "<=" : ">=", target, unit, value / target, met ? "PASS" : "FAIL");
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  fmt::print("\n");
  const PumaResults& p = puma_results();
  if (!p.compute_us.empty()) {
    fmt::print("PUMA 560, neural NMPC (shipped networks), Np 5, Nc 2, closed loop; {} samples over {} runs of "
               "puma_rectangle and puma_circle:\n", p.samples, p.run_medians.size());
    report("puma: per-sample compute, median (us)", median(p.compute_us), "us", 500, true);
    report("puma: per-sample compute, p99 (us)", percentile(p.compute_us, 99), "us", 5000, true);
    fmt::print("{:<48} {:>9.1f} us (per-run medians: {:.1f} .. {:.1f})\n",
               "puma: per-sample compute, max", *std::max_element(p.compute_us.begin(), p.compute_us.end()),
               *std::min_element(p.run_medians.begin(), p.run_medians.end()),
               *std::max_element(p.run_medians.begin(), p.run_medians.end()));
    fmt::print("{:<48} {:>9.1f} us / {:.1f} us (information)\n", "puma: per-sample CPU time, median / p99",
               median(p.cpu_us), percentile(p.cpu_us, 99));
    fmt::print("{:<48} {:>9.0f}    (max {:.0f}); {} samples ({:.1f}%) stopped at max_evaluations = {}\n",
               "puma: cost evaluations per sample, median", median(p.evaluations),
               *std::max_element(p.evaluations.begin(), p.evaluations.end()), p.at_cap,
               100.0 * p.at_cap / p.samples, p.max_evaluations);
  }
  if (!p.compute_us.empty()) {
    // Where the tail comes from: the slowest samples, with their instant and solver effort.
    std::vector<size_t> order(p.compute_us.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p.compute_us[a] > p.compute_us[b]; });
    fmt::print("{:<48}", "puma: slowest samples (us @ scene:t s, evals)");
    for (size_t i = 0; i < std::min<size_t>(6, order.size()); ++i)
      fmt::print(" {:.0f}@{}:{:.2f},{:.0f}", p.compute_us[order[i]], p.scenes[order[i]], p.times[order[i]],
                 p.evaluations[order[i]]);
    fmt::print("\n");
  }
  {
    const Collected& c = collected("rectangle/nmpc-plus");
    if (!c.medians.empty()) {
      fmt::print("Paper arm, scene rectangle, `nmpc-plus` (Np 5, Nc 2); medians over {} whole runs:\n", c.medians.size());
      report("nmpc-plus, rectangle: sample median (us)", median(c.medians), "us", 100, true);
      report("nmpc-plus, rectangle: sample p99 (us)", median(c.p99s), "us", 1000, true);
    }
  }
  {
    const Collected& c = collected("circle/nmpc-model");
    if (!c.medians.empty()) {
      fmt::print("Paper arm, scene circle, `nmpc-model`; medians over {} whole runs (p99 {:.1f} us):\n", c.medians.size(),
                 median(c.p99s));
      report("nmpc-model, circle: sample median (us)", median(c.medians), "us", kOracleBaselineUs / 10, true);
    }
  }
  for (const char* name : {"rectangle", "circle"}) {
    const Collected& c = collected(std::string(name) + "/nmpc");
    if (c.medians.empty()) continue;
    fmt::print("Paper arm, scene {}, `nmpc`; medians over {} whole runs:\n", name, c.medians.size());
    // The per-sample targets are stated at Np = 5, Nc = 2: the rectangle's. The circle (Np = 4,
    // but more solver iterations on a curved path with a payload) is reported for information.
    if (std::string(name) == "rectangle") {
      const double ratio = median(c.medians) / 48;
      fmt::print("{:<48} {:>9.1f} us  baseline 48 us  ratio {:>6.3f} (target <= 1.10)  {}\n",
                 "rectangle: per-sample compute, median vs baseline", median(c.medians), ratio,
                 ratio <= 1.1 ? "PASS" : "FAIL");
      if (cpu_samples().count(name))
        fmt::print("{:<48} {:>9.1f} us  (ratio to 48 us {:.3f}; information)\n", "rectangle: per-sample CPU time, median",
                   median(cpu_samples().at(name)), median(cpu_samples().at(name)) / 48);
      report("rectangle: per-sample compute, median (us)", median(c.medians), "us", 100, true);
      report("rectangle: per-sample compute, p99 (us)", median(c.p99s), "us", 1000, true);
    } else {
      fmt::print("{:<48} {:>9.1f} us / {:.1f} us (median / p99; information)\n",
                 fmt::format("{}: per-sample compute", name), median(c.medians), median(c.p99s));
    }
    report(fmt::format("{}: whole scene, x real time", name), median(c.real_time_factors), "x", 100, false);
  }
  for (const RtiCase& rc : rti_cases()) {
    const Collected& c = collected(std::string("rti/") + rc.key);
    if (c.medians.empty()) continue;
    std::string settings;
    for (const std::string& o : rc.overrides) settings += " " + o.substr(o.rfind('.', o.find('=')) + 1);
    fmt::print("{} on {} ({}); medians over {} whole runs:\n", rc.controller, rc.scene,
               settings.empty() ? "the scene's settings" : settings.substr(1), c.medians.size());
    report(fmt::format("{} {}: sample median (us)", rc.controller, rc.key), median(c.medians), "us", rc.target_us, true);
    report(fmt::format("{} {}: sample p99 / 10 x median (us)", rc.controller, rc.key), median(c.p99s), "us",
           10 * median(c.medians), true);
  }
  return 0;  // the numbers are for people: noisy machines must not fail a build
}
