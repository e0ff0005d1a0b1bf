// The run loop's cost per physics step against bare mj_step on the same model for the same number
// of steps, as ratios of medians over repetitions (shared machines are noisy; absolute times are
// not the point). Targets:
//   PUMA 560 (puma_rectangle), computed torque (`ctc`) at 1 kHz      <= 2.5x bare mj_step;
//   paper arm (circle), constant-voltage controller                  <= 1.1x bare mj_step (issue 2);
//   paper arm (circle), computed torque at 1 kHz                     <= 2.5x bare mj_step (issue 2);
//   paper arm, ctc on the spline scene against the rectangle's      <= 1.05x (issue 10: a path
//   kind costs nothing per step; paired runs, BM_PairedScenes).
// The PUMA's bare mj_step replays, step by step, the voltages the ctc run applied (recorded once,
// outside the timing): the same motion, so the same contact-free, limit-free physics is timed in
// both. The paper arm's keeps its former baseline (2 V on every motor from the start posture).
//
// Each line prints the median wall time per physics step of both and the ratio with PASS / FAIL;
// the exit code is 0 whatever the numbers. Google Benchmark times each benchmark in its own
// stretch of time, so on a shared machine a change of load between them moves the ratio; the
// PUMA's target is therefore also measured in pairs (BM_Paired: a bare run, then a loop run, 21
// times), with the median of the per-pair ratios and, for information, the same in CPU time.
//
//   build/bench_run_loop [--benchmark_repetitions=N]   (default 9)
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstring>
#include <map>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/model.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "bench_support.h"

namespace {

using namespace armsim;

using bench::scene;

constexpr double kSimSeconds = 2.0;

long steps_of(const Scene& s) { return std::lround(kSimSeconds / s.plant_model->opt.timestep); }

// The voltages a ctc run of the scene applied at each physics step (row k: step k), as mjData.ctrl
// gets them. Recorded once per scene.
const std::vector<double>& ctc_voltages(const std::string& name) {
  static std::map<std::string, std::vector<double>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  SceneStepper stepper(scene(name), "ctc");
  std::vector<double> v;
  const long steps = steps_of(scene(name));
  for (long k = 0; k < steps; ++k) {
    stepper.prepare();
    const Eigen::VectorXd& u = stepper.applied_voltages();
    v.insert(v.end(), u.data(), u.data() + u.size());
    stepper.advance();
  }
  return cache.emplace(name, std::move(v)).first->second;
}

// Bare mj_step on a copy of the scene's plant model from the scene's start state, for the same
// number of steps as the run loop: with 2 V on every motor (replay = false) or replaying the ctc
// run's voltages (replay = true; one memcpy of nu doubles per step).
class BareRun {
 public:
  BareRun(const char* name, bool replay)
      : s_(scene(name)), m_(copy_model(s_.plant_model.get())), d_(make_data(m_.get())), steps_(steps_of(s_)),
        volts_(replay ? &ctc_voltages(name) : nullptr) {}
  long steps() const { return steps_; }
  // Back to the start state (not timed).
  void reset() {
    mj_resetData(m_.get(), d_.get());
    for (int i = 0; i < m_->nv; ++i) d_->qpos[i] = s_.q0[i], d_->qvel[i] = s_.qdot0[i];
    for (int i = 0; i < m_->nu; ++i) d_->ctrl[i] = 2.0;
  }
  // The timed part.
  void run() {
    const size_t nu = static_cast<size_t>(m_->nu);
    const double* u = volts_ ? volts_->data() : nullptr;
    for (long k = 0; k < steps_; ++k) {
      if (u) std::memcpy(d_->ctrl, u + static_cast<size_t>(k) * nu, sizeof(double) * nu);
      mj_step(m_.get(), d_.get());
    }
    benchmark::DoNotOptimize(d_->qpos[0]);
  }

 private:
  const Scene& s_;
  ModelPtr m_;
  DataPtr d_;
  long steps_;
  const std::vector<double>* volts_;
};

void BM_BareMjStep(benchmark::State& state, const char* name, bool replay) {
  BareRun bare(name, replay);
  for (auto _ : state) {
    bare.reset();
    const auto t0 = std::chrono::steady_clock::now();
    bare.run();
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.SetItemsProcessed(state.iterations() * bare.steps());
}

void BM_RunLoop(benchmark::State& state, const char* name, const char* controller) {
  RunOptions o;
  o.duration = kSimSeconds;
  long steps = 0;
  for (auto _ : state) {
    const RunResult r = run_scene(scene(name), controller, o);
    steps = r.physics_steps;
    state.SetIterationTime(r.wall_time);  // the loop only: model copies and set-up excluded
    benchmark::DoNotOptimize(r.metrics.control_effort_v2s);
  }
  state.SetItemsProcessed(state.iterations() * steps);
}

BENCHMARK_CAPTURE(BM_BareMjStep, puma_rectangle_replay, "puma_rectangle", true)->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_RunLoop, puma_rectangle_ctc, "puma_rectangle", "ctc")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_BareMjStep, circle, "circle", false)->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_RunLoop, circle_constant, "circle", "constant")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_RunLoop, circle_ctc, "circle", "ctc")->Unit(benchmark::kMillisecond)->UseManualTime();

// Paired runs: each repetition times the bare mj_step run and then the run loop right after it, so
// that both see the same load on a shared machine; the summary takes the median of the per-pair
// ratios as well as the ratio of the medians. Wall clock and this thread's CPU time.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
struct Pairs {
  long steps = 0;
  std::vector<double> bare_wall, loop_wall, bare_cpu, loop_cpu;  // s per run
};
std::map<std::string, Pairs>& pairs() {
  static std::map<std::string, Pairs> p;
  return p;
}
void BM_Paired(benchmark::State& state, const char* name, const char* controller, bool replay) {
  const Scene& s = scene(name);
  BareRun bare(name, replay);
  RunOptions o;
  o.duration = kSimSeconds;
  Pairs& p = pairs()[std::string(name) + "/" + controller];
  p.steps = bare.steps();
  for (auto _ : state) {
    bare.reset();
    const double c0 = thread_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    bare.run();
    p.bare_wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    p.bare_cpu.push_back(thread_cpu_seconds() - c0);
    SceneStepper stepper(s, controller);  // set-up outside the timing, as run_scene's wall_time
    const double c1 = thread_cpu_seconds();
    const RunResult r = run_scene(stepper, s, o);
    p.loop_cpu.push_back(thread_cpu_seconds() - c1);
    p.loop_wall.push_back(r.wall_time);
    state.SetIterationTime(r.wall_time);
  }
}
BENCHMARK_CAPTURE(BM_Paired, puma_rectangle_ctc, "puma_rectangle", "ctc", true)
    ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(21)->ReportAggregatesOnly(true);

// Paired scenes: each repetition runs the run loop on `name` and then on `reference` with the same
// controller, so that both see the same load; the summary takes the median of the per-pair ratios.
// A path kind must cost nothing per step: the spline scene's loop against the rectangle's.
std::map<std::string, std::pair<std::vector<double>, std::vector<double>>>& scene_pairs() {
  static std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> p;
  return p;
}
void BM_PairedScenes(benchmark::State& state, const char* name, const char* reference, const char* controller) {
  RunOptions o;
  o.duration = kSimSeconds;
  auto& [mine, theirs] = scene_pairs()[fmt::format("{}/{} vs {}/{}", name, controller, reference, controller)];
  for (auto _ : state) {
    const RunResult a = run_scene(scene(name), controller, o), b = run_scene(scene(reference), controller, o);
    mine.push_back(a.wall_time / static_cast<double>(a.physics_steps));
    theirs.push_back(b.wall_time / static_cast<double>(b.physics_steps));
    state.SetIterationTime(a.wall_time);
  }
}
BENCHMARK_CAPTURE(BM_PairedScenes, spline_vs_rectangle_ctc, "spline", "rectangle", "ctc")
    ->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1)->Repetitions(21)->ReportAggregatesOnly(true);

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Information, to locate the PUMA ctc's cost: the two parts of one of its samples along the
// recorded run's first 2 s, per call. The joint reference (IK from the previous reference, the
// task Jacobian and its derivative, their least-norm solves) and the nominal torques (CRB inertia
// and RNE on the controller's own model).
void BM_CtcJointReference(benchmark::State& state, const char* name) {
  const Scene& s = scene(name);
  const long steps = steps_of(s);
  const double dt = s.plant_model->opt.timestep;
  JointReference ref = joint_reference(*s.kinematics, s.path->sample(0.0), JointReference{});
  long k = 0;
  for (auto _ : state) {
    ref = joint_reference(*s.kinematics, s.path->sample(static_cast<double>(k) * dt), ref);
    benchmark::DoNotOptimize(ref.qddot.data());
    if (++k == steps) k = 0, ref = joint_reference(*s.kinematics, s.path->sample(0.0), JointReference{});
  }
}
void BM_CtcNominalTorques(benchmark::State& state, const char* name) {
  const Scene& s = scene(name);
  ModelPtr m = copy_model(s.model.get());
  DataPtr d = make_data(m.get());
  const Eigen::VectorXd q = s.q0, qdot = Eigen::VectorXd::Constant(m->nv, 0.05), qddot = Eigen::VectorXd::Constant(m->nv, 0.1);
  for (auto _ : state) {
    const Eigen::VectorXd tau = nominal_joint_torques(m.get(), d.get(), q, qdot, qddot, &qdot);
    benchmark::DoNotOptimize(tau.data());
  }
}
BENCHMARK_CAPTURE(BM_CtcJointReference, puma_rectangle, "puma_rectangle")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CtcNominalTorques, puma_rectangle, "puma_rectangle")->Unit(benchmark::kMicrosecond);

// Keeps the median steps/s of each benchmark to print the ratios at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median") {
        const std::string key = r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args);
        const auto it = r.counters.find("items_per_second");
        if (it != r.counters.end())
          steps_per_second[key] = it->second;
        else
          seconds_per_call[key] = r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit);
      }
  }
  std::map<std::string, double> steps_per_second, seconds_per_call;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::string reps = "--benchmark_repetitions=9", agg = "--benchmark_report_aggregates_only=true";
  bool has_repetitions = false;
  for (int i = 1; i < argc; ++i) has_repetitions |= std::string(argv[i]).rfind("--benchmark_repetitions", 0) == 0;
  if (!has_repetitions) args.push_back(reps.data());
  args.push_back(agg.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  for (const char* name : {"puma_rectangle", "circle", "spline", "rectangle"}) scene(name);
  ctc_voltages("puma_rectangle");  // recorded outside the timed regions
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  const auto& s = reporter.steps_per_second;
  fmt::print("\nMedian wall time per physics step ({} steps = {} s simulated per iteration):\n",
             steps_of(scene("puma_rectangle")), kSimSeconds);
  struct Line {
    std::string loop, bare;
    double target;
  };
  for (const Line& l : std::vector<Line>{{"BM_RunLoop/puma_rectangle_ctc", "BM_BareMjStep/puma_rectangle_replay", 2.5},
                                         {"BM_RunLoop/circle_constant", "BM_BareMjStep/circle", 1.1},
                                         {"BM_RunLoop/circle_ctc", "BM_BareMjStep/circle", 2.5}}) {
    if (!s.count(l.loop) || !s.count(l.bare)) continue;  // filtered out
    const double loop_us = 1e6 / s.at(l.loop), bare_us = 1e6 / s.at(l.bare), ratio = loop_us / bare_us;
    fmt::print("{:<30} {:>7.3f} us/step   bare mj_step {:>7.3f} us/step   ratio {:>5.2f}x (target <= {}x)  {}\n",
               l.loop.substr(std::strlen("BM_RunLoop/")), loop_us, bare_us, ratio, l.target,
               ratio <= l.target ? "PASS" : "FAIL");
  }
  for (const auto& [key, p] : pairs()) {
    if (p.loop_wall.empty()) continue;
    std::vector<double> wall_ratios, cpu_ratios;
    for (size_t i = 0; i < p.loop_wall.size(); ++i) {
      wall_ratios.push_back(p.loop_wall[i] / p.bare_wall[i]);
      cpu_ratios.push_back(p.loop_cpu[i] / p.bare_cpu[i]);
    }
    const double per_step = 1e6 / static_cast<double>(p.steps);
    const double ratio = median(wall_ratios);
    fmt::print("{} paired ({} pairs, bare run then loop run): wall {:.3f} vs bare {:.3f} us/step (medians), "
               "median pair ratio {:.2f}x (target <= 2.5x)  {}\n",
               key, p.loop_wall.size(), per_step * median(p.loop_wall), per_step * median(p.bare_wall), ratio,
               ratio <= 2.5 ? "PASS" : "FAIL");
    fmt::print("{} paired, CPU time (information): {:.3f} vs bare {:.3f} us/step, median pair ratio {:.2f}x\n", key,
               per_step * median(p.loop_cpu), per_step * median(p.bare_cpu), median(cpu_ratios));
  }
  for (const auto& [key, p] : scene_pairs()) {
    std::vector<double> ratios;
    for (size_t i = 0; i < p.first.size(); ++i) ratios.push_back(p.first[i] / p.second[i]);
    const double ratio = median(ratios);
    fmt::print("{} paired ({} pairs): {:.3f} vs {:.3f} us/step (medians), median pair ratio {:.3f}x (target <= 1.05x)  {}\n",
               key, ratios.size(), 1e6 * median(p.first), 1e6 * median(p.second), ratio, ratio <= 1.05 ? "PASS" : "FAIL");
  }
  const auto& c = reporter.seconds_per_call;
  if (c.count("BM_CtcJointReference/puma_rectangle") && c.count("BM_CtcNominalTorques/puma_rectangle"))
    fmt::print("puma ctc sample, parts (information): joint reference (IK) {:.3f} us, nominal torques {:.3f} us\n",
               1e6 * c.at("BM_CtcJointReference/puma_rectangle"), 1e6 * c.at("BM_CtcNominalTorques/puma_rectangle"));
  return 0;  // the numbers are for people: noisy machines must not fail a build
}
