// Sweep throughput: the shipped circle sweep's first cases (every controller), run as `armsim
// sweep` runs them (parallel_for over case x controller, one plant and controller per run) on 1
// and on 2 threads, in pairs (1 then 2 threads, repeated) so that a change of load on a shared
// machine moves both. Prints cases per second for each, the median of the per-pair speed-ups
// against the target (>= 1.8x on 2 cores) and the whole sweep's projected wall time on 2 threads
// against its target (<= 600 s). Exit code 0 whatever the numbers.
//
//   build/bench_sweep [--cases K] [--repetitions R] [--spec FILE]   (defaults 6, 3, circle_payload)
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include <armsim/core/parallel.h>
#include <armsim/sim/sweep.h>

namespace {

using namespace armsim;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Seconds to run cases [0, cases) with every controller on `threads` threads.
double time_cases(const SweepSpec& spec, size_t cases, size_t threads) {
  const size_t per_case = spec.controllers.size();
  const auto start = std::chrono::steady_clock::now();
  parallel_for(cases * per_case, threads, [&](size_t i) {
    const RunResult r = run_sweep_case(spec, i / per_case, spec.controllers[i % per_case]);
    if (!r.complete) fmt::print(stderr, "case {} / {}: did not complete ({})\n", i / per_case, r.controller, r.incomplete_reason);
  });
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  size_t cases = 6, repetitions = 3;
  std::string spec_file = std::string(ARMSIM_SOURCE_DIR) + "/models/sweeps/circle_payload.toml";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--cases")) cases = std::stoul(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repetitions")) repetitions = std::stoul(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--spec")) spec_file = argv[i + 1];
  }
  const SweepSpec spec = load_sweep_spec(spec_file);
  cases = std::min(cases, spec.cases);
  fmt::print("sweep {}: {} of {} cases x {} controllers ({}), {} pairs of runs\n", spec.name, cases, spec.cases,
             spec.controllers.size(), fmt::join(spec.controllers, ","), repetitions);
  std::vector<double> one, two, ratio;
  for (size_t r = 0; r < repetitions; ++r) {
    one.push_back(time_cases(spec, cases, 1));
    two.push_back(time_cases(spec, cases, 2));
    ratio.push_back(one.back() / two.back());
    fmt::print("  pair {}: 1 thread {:.1f} s, 2 threads {:.1f} s, speed-up {:.2f}x\n", r + 1, one.back(), two.back(), ratio.back());
  }
  const double per_case_two = median(two) / static_cast<double>(cases);
  const double projected = per_case_two * static_cast<double>(spec.cases);
  fmt::print("throughput, median: 1 thread {:.3f} cases/s, 2 threads {:.3f} cases/s\n", cases / median(one), cases / median(two));
  fmt::print("speed-up 2 threads / 1, median of pairs: {:.2f}x (target >= 1.8x) {}\n", median(ratio),
             median(ratio) >= 1.8 ? "PASS" : "FAIL");
  fmt::print("whole sweep ({} cases) on 2 threads, projected: {:.0f} s (target <= 600 s) {}\n", spec.cases, projected,
             projected <= 600 ? "PASS" : "FAIL");
  return 0;
}
