// The run loop: one scene, one controller, one plant. Physics at the model's timestep, the
// controller at its own sample time with zero-order hold, scene events at their times.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <armsim/controllers/controller.h>
#include <armsim/sim/measurement.h>
#include <armsim/sim/metrics.h>
#include <armsim/arm/plant.h>
#include <armsim/scene/scene.h>

namespace armsim {

// Columns plus row-major values: what goes into timeseries.csv.
// What a column holds: its unit ("1" for a pure number, "" unknown) and a short meaning.
struct ColumnDoc {
  std::string unit, meaning;
};

struct TimeSeries {
  std::vector<std::string> columns;
  std::vector<double> values;
  std::vector<ColumnDoc> docs;  // one per column when the simulation wrote it; empty when read back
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
  std::vector<std::string> timing_columns;  // the controller's own parts of compute_us (microseconds too)
  std::vector<double> timing_values;        // row-major, one row per sample
  // A run that ended early keeps what it logged up to then: the plant became unstable
  // (stop_signal 0) or SIGINT / SIGTERM arrived (stop_signal, e.g. SIGINT).
  bool complete = true;
  std::string incomplete_reason;
  int stop_signal = 0;
  std::vector<std::string> warnings;  // the scene's (Scene::warnings)
  std::vector<std::string> overrides;  // the scene's --set assignments (Scene::overrides)
  std::string scene_file;  // absolute: render replays a saved run on the very scene
  std::string scene_sha256, model_sha256;  // Scene::file_sha256, model_sha256
  std::string controller_plugin;  // the shared library the controller came from; empty: built in
  // The scene's values as used, then every [controllers.X] key the controller read (defaults
  // included), by dotted key, as JSON text.
  ParameterLog parameters;
};

// Loads the scene's `plugins` (load_plugin; InputError naming the file and the field), each only if
// loaded already (--plugin) or scene plug-ins are allowed (plugin.h): otherwise InputError naming
// the library and how to allow it, before anything of it runs.
void load_scene_plugins(const Scene& scene);
// The scene's plug-ins loaded, then its [controllers.X] tables checked by the
// controllers that read them: each must be a table some registered controller reads (nmpc-model
// reads nmpc's), and building each such controller checks its keys, its files (network weights)
// and that its sample time is a multiple of the physics timestep. Throws InputError naming the
// file and field; a controller whose networks are missing or made for another rate or arm
// (UnfitWeightsError) is a warning
// appended to scene.warnings instead: it alone cannot run, the others can.
void check_scene_controllers(Scene& scene);
// load_scene, then check_scene_controllers: a scene refused whole, whichever controller a command
// runs, before anything is written.
Scene load_validated_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// Builds the controller's setup (its own copy of the nominal model; never the plant's data), with
// the parameters of [controllers.TABLE].
ControllerSetup make_controller_setup(const Scene& scene, const std::string& table, const mjModel* nominal_copy);

// Controller `name` (a registered name or a variant "C@V", controller.h) built on the scene: its
// table (a variant's merged over its controller's, kept in `merged`, which must outlive the
// building), its files and its sample time (a multiple of the physics timestep) checked.
// InputError naming the file and field otherwise, or if a variant has no table.
struct BuiltController {
  std::unique_ptr<toml::table> merged;
  std::unique_ptr<Controller> controller;
  std::string table;  // the one it reads, for messages
  std::shared_ptr<ParameterLog> parameters;  // every key of its table it read, with the value used
};
BuiltController build_controller(const Scene& scene, const std::string& name, const mjModel* nominal_copy);

// One controller driving the scene's plant one physics step at a time: scene events at their
// times, the controller at its sample instants with zero-order hold on what the scene's
// [sensors] measure, voltages clipped to the scene's limit (then delayed and quantised as the
// [sensors] say). run_scene logs and measures around it; the live viewer drives it by hand.
class SceneStepper {
 public:
  SceneStepper(const Scene& scene, const std::string& controller);
  // A controller the registry does not hold (e.g. a Python object), named `controller`: `make`
  // builds it from the setup of [controllers.NAME] (an empty table when the scene has none).
  SceneStepper(const Scene& scene, const std::string& controller, const ControllerFactory& make);
  // Applies what is due at the current instant: events and, if `allow_control`, a controller
  // sample. Returns true when the controller sampled. advance() then steps the physics.
  bool prepare(bool allow_control = true);
  void advance();
  void step() { prepare(), advance(); }

  long step_index() const { return k_; }
  long control_every() const { return control_every_; }  // physics steps per controller sample
  double time() const { return k_ * plant_.timestep(); }  // exact: no drift from summing dt
  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }  // the plug-in it came from; empty: built in
  // The controller's parameters as it read them (none for a controller not in the registry).
  const ParameterLog& controller_parameters() const { return *parameters_; }
  Plant& plant() { return plant_; }
  const Plant& plant() const { return plant_; }
  const Controller& controller() const { return *controller_; }
  // The controller's last voltages, clipped (and on the PWM grid): with an actuation delay the
  // motors get them later (plant().voltages()).
  const Eigen::VectorXd& applied_voltages() const { return volts_; }
  // What the controller got at its last sample; what the sensors read now.
  const MeasuredState& measured() const { return measured_; }
  void read_sensors(Eigen::VectorXd& q, Eigen::VectorXd& qdot) const;
  double last_compute_us() const { return compute_us_; }

 private:
  void control(double t);  // one controller sample at time t
  const Scene& scene_;
  std::string name_, source_;
  ModelPtr nominal_;  // the controller's own copy
  std::unique_ptr<toml::table> params_;  // a variant's merged parameters (build_controller)
  std::shared_ptr<ParameterLog> parameters_ = std::make_shared<ParameterLog>();
  std::unique_ptr<Controller> controller_;
  Plant plant_;
  long k_ = 0, control_every_ = 1;
  size_t next_event_ = 0;
  double disturbance_until_ = -1, compute_us_ = 0;
  MeasuredState measured_;
  Eigen::VectorXd volts_;
  std::optional<SensorModel> sensors_;     // none: the truth (ideal sensors)
  Eigen::VectorXd true_q_, true_qdot_;     // what sensors_ observes after each step
  std::optional<ActuatorModel> actuation_;  // none: voltages act at once (ideal drive)
};

// Runs to the end, or until the plant becomes unstable or a signal asks armsim to stop (the
// result then says so: complete false). Other failures throw.
RunResult run_scene(const Scene& scene, const std::string& controller, const RunOptions& options = {});
// The same with a stepper built beforehand (commands build every controller before writing
// anything, so a bad table or weights file fails first); it must not have stepped yet.
RunResult run_scene(SceneStepper& stepper, const Scene& scene, const RunOptions& options = {});

}  // namespace armsim
