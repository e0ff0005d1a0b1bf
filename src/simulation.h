// The run loop: one scene, one controller, one plant. Physics at the model's timestep, the
// controller at its own sample time with zero-order hold, scene events at their times.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "controller.h"
#include "metrics.h"
#include "plant.h"
#include "scene.h"

namespace armsim {

// Columns plus row-major values: what goes into timeseries.csv.
struct TimeSeries {
  std::vector<std::string> columns;
  std::vector<double> values;
  size_t rows() const { return columns.empty() ? 0 : values.size() / columns.size(); }
  double at(size_t row, size_t col) const { return values[row * columns.size() + col]; }
  int column(const std::string& name) const;  // -1 if absent
};

struct RunOptions {
  double duration = -1;  // s; < 0: the scene's
  // Called at every logged instant with the plant (read-only) and the reference; rendering hooks
  // in here and so cannot change the simulated numbers.
  std::function<void(const Plant&, const PathSample&)> observer;
  std::function<void(double fraction)> progress;  // called about 100 times per run
};

struct RunResult {
  std::string scene, controller;
  double sample_time = 0, sim_time = 0, wall_time = 0;
  long physics_steps = 0, controller_samples = 0;
  TimeSeries series;  // deterministic: bit-identical across runs of the same scene
  // One row per controller sample: the controller's diagnostics (diag_* columns of the series).
  std::vector<std::vector<double>> sample_diagnostics;
  // Controller-specific figures derived from them (e.g. the NMPC's share of samples with dV <= 0).
  std::vector<std::pair<std::string, double>> controller_metrics;
  Metrics metrics;
  // Wall-clock compute time of each controller sample (varies run to run: kept apart).
  std::vector<double> sample_times, compute_us;
  std::vector<std::string> timing_columns;  // the controller's own parts of compute_us
  std::vector<double> timing_values;        // row-major, one row per sample
};

// Builds the controller's setup (its own copy of the nominal model; never the plant's data).
ControllerSetup make_controller_setup(const Scene& scene, const std::string& controller,
                                      const mjModel* nominal_copy);

RunResult run_scene(const Scene& scene, const std::string& controller, const RunOptions& options = {});

}  // namespace armsim
