#include <armsim/sim/simulation.h>

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <algorithm>
#include <cmath>
#include <initializer_list>

#include <armsim/controllers/plugin.h>
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/units.h>
#include <armsim/core/text.h>

namespace armsim {

int TimeSeries::column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

ControllerSetup make_controller_setup(const Scene& scene, const std::string& controller,
                                      const mjModel* nominal_copy) {
  return ControllerSetup{scene.file, scene.model_file, scene.model_sha256, nominal_copy, scene.path.get(), scene.kinematics, motor_params(nominal_copy), scene.rest_q,
                         scene.voltage_limit, scene.joint_speed_limit, scene.joint_acceleration_limit,
                         scene.controller_params(controller), scene.approach};
}

BuiltController build_controller(const Scene& scene, const std::string& name, const mjModel* nominal_copy) {
  const ControllerEntry& entry = find_controller(name);
  const std::string base_table = entry.params_table.empty() ? entry.name : entry.params_table;
  const std::string variant = split_controller_name(name).variant;
  BuiltController b;
  b.table = variant.empty() ? base_table : name;
  ControllerSetup setup = make_controller_setup(scene, base_table, nominal_copy);
  if (!variant.empty()) {
    const toml::table* all = scene.document->get_as<toml::table>("controllers");
    const toml::table* mine = all ? all->get_as<toml::table>(name) : nullptr;
    if (!mine)
      throw InputError(fmt::format("{}: controller '{}' is a variant of '{}' but the scene has no table "
                                   "[controllers.\"{}\"] (its parameters over [controllers.{}]; or --set "
                                   "'controllers.\"{}\".KEY=VALUE')",
                                   scene.file, name, entry.name, name, base_table, name));
    const toml::table* base = all->get_as<toml::table>(base_table);
    b.merged = std::make_unique<toml::table>(base ? *base : toml::table{});
    merge_tables(*b.merged, *mine);
    setup.params = TableReader(b.merged.get(), scene.file, "controllers.\"" + name + "\"");
  }
  b.parameters = std::make_shared<ParameterLog>();
  setup.params.record_into(b.parameters);
  b.controller = entry.make(setup);
  setup.params.reject_unknown_keys();  // here, so that no controller has to remember it
  // A sample time the scene does not set is the controller's default: name it as such, and the fix
  // that suits every controller (the arm's timestep), not a key the user never wrote.
  const std::string what = setup.params.has("sample_time_s")
                               ? fmt::format("{}: field 'controllers.{}.sample_time_s'", scene.file, b.table)
                               : fmt::format("{}: controller '{}' (its default sample time: [controllers.{}] "
                                             "sample_time_s is not set)", scene.file, name, b.table);
  steps_per(b.controller->sample_time(), scene.model->opt.timestep, what,
            fmt::format("the timestep is the arm's <option timestep=\"{}\"/> in {}: armsim's controllers sample at "
                        "multiples of 1 ms, so set <option timestep=\"0.001\"/> there{}",
                        scene.model->opt.timestep, scene.model_file,
                        setup.params.has("sample_time_s") ? "" : fmt::format(", or set [controllers.{}] sample_time_s", b.table)));
  return b;
}

void load_scene_plugins(const Scene& s) {
  for (const std::string& p : s.plugins) {
    if (!plugin_loaded(p) && !scene_plugins_allowed())
      throw InputError(fmt::format("{}: field 'plugins': {} is native code the scene asks to run; armsim runs a scene's "
                                   "plug-in only when asked: name it with --plugin {} or pass --allow-scene-plugins "
                                   "(Python: armsim.allow_scene_plugins())", s.file, p, p));
    try {
      load_plugin(p);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: field 'plugins': {}", s.file, e.what()));
    }
  }
}

void check_scene_controllers(Scene& s) {
  load_scene_plugins(s);
  const TableReader root(s.document.get(), s.file, "");
  const std::optional<TableReader> tables = root.optional_table("controllers");
  if (!tables) return;
  auto table_of = [](const ControllerEntry& e) { return e.params_table.empty() ? e.name : e.params_table; };
  std::vector<std::string> names;
  for (const ControllerEntry& e : controller_registry())
    if (e.params_table.empty()) names.push_back(e.name);
  const std::string known = join_names(names);
  std::vector<std::string> variants;
  for (const std::string& k : tables->keys()) {
    bool read = false;
    for (const ControllerEntry& e : controller_registry()) read = read || k == table_of(e);
    if (read) continue;
    if (k.find('@') == std::string::npos)
      tables->fail(k, "no controller reads this table (tables: " + known + ", or a variant's: CONTROLLER@NAME)");
    try {
      find_controller(k);
    } catch (const InputError& e) {
      tables->fail(k, e.what());
    }
    variants.push_back(k);
  }
  // Each controller reading a table checks it its way; one whose networks are not made yet is
  // blocked alone (a run of it still fails with the same message).
  const auto check = [&s](const std::string& name) {
    const ModelPtr nominal = copy_model(s.model.get());
    try {
      build_controller(s, name, nominal.get());
    } catch (const UnfitWeightsError& e) {
      s.warnings.push_back(fmt::format("controller '{}' cannot run with these networks: {}", name, e.what()));
    }
  };
  for (const ControllerEntry& e : controller_registry())
    if (tables->has(table_of(e))) check(e.name);
  for (const std::string& v : variants) check(v);
}

Scene load_validated_scene(const std::string& path, const std::vector<std::string>& overrides) {
  Scene s = load_scene(path, overrides);
  check_scene_controllers(s);
  return s;
}

namespace {

// t, then per joint q1..qn, qd1..qdn, v1..vn, then the end-effector's (Cartesian) columns.
// One logged instant, as a row of timeseries.csv holds it.
struct LoggedInstant {
  double t = 0;
  Eigen::VectorXd q, qdot, volts;  // the plant's, one per joint
  PathSample ref;
  Eigen::Vector3d ee = Eigen::Vector3d::Zero(), ee_vel = Eigen::Vector3d::Zero(), err = Eigen::Vector3d::Zero();
  TrackingSample tracking{};
  double payload_kg = 0;
  const std::vector<double>* diagnostics = nullptr;  // the controller's, as of its last sample
  // Only beside non-ideal sensors, so that an ideal scene's series keeps its columns.
  bool sensed = false;
  Eigen::VectorXd q_measured, qdot_measured, volts_commanded;
};

// The columns of timeseries.csv and a row's values, defined together: each call names a group
// of columns, with its unit and meaning, and gives its values. Sink is ColumnNamer (the header
// and timeseries.columns.csv) or RowWriter (one row).
template <typename Sink>
void series_row(Sink& out, const Diagnostics& diagnostic_columns, const LoggedInstant& x) {
  out.one("t", "s", "simulated time", x.t);
  out.per_joint("q{}", "rad", "joint {} angle", x.q);
  out.per_joint("qd{}", "rad/s", "joint {} velocity", x.qdot);
  out.per_joint("v{}", "V", "motor {} armature voltage applied", x.volts);
  out.xyz("ref_{}", "m", "desired end-effector {}", x.ref.position);
  out.xyz("ref_v{}", "m/s", "desired end-effector velocity {}", x.ref.velocity);
  out.xyz("ee_{}", "m", "end-effector {}", x.ee);
  out.xyz("ee_v{}", "m/s", "end-effector velocity {}", x.ee_vel);
  out.xyz("err_{}", "m", "position error {} (actual - desired)", x.err);
  out.one("dp", "m", "position error magnitude", x.tracking.position_error);
  out.one("dv", "m/s", "velocity error magnitude", x.tracking.velocity_error);
  out.one("path_distance", "m", "distance from the end-effector to the nearest point of the path",
          x.tracking.path_distance);
  out.one("payload_kg", "kg", "payload carried", x.payload_kg);
  for (size_t i = 0; i < diagnostic_columns.size(); ++i)
    out.diagnostic(diagnostic_columns[i].name, diagnostic_columns[i].unit, (*x.diagnostics)[i]);
  if (!x.sensed) return;
  out.per_joint("qm{}", "rad", "joint {} angle, as measured", x.q_measured);
  out.per_joint("qdm{}", "rad/s", "joint {} velocity, as measured", x.qdot_measured);
  out.per_joint("vc{}", "V", "motor {} voltage the controller commanded", x.volts_commanded);
}

class ColumnNamer {
 public:
  explicit ColumnNamer(TimeSeries& s) : s_(s) {}
  void one(const char* name, const char* unit, const char* meaning, double) { add(name, unit, meaning); }
  void per_joint(const char* name, const char* unit, const char* meaning, const Eigen::VectorXd& v) {
    for (Eigen::Index i = 1; i <= v.size(); ++i)
      add(fmt::format(fmt::runtime(name), i), unit, fmt::format(fmt::runtime(meaning), i));
  }
  void xyz(const char* name, const char* unit, const char* meaning, const Eigen::Vector3d&) {
    for (const char* a : {"x", "y", "z"}) add(fmt::format(fmt::runtime(name), a), unit, fmt::format(fmt::runtime(meaning), a));
  }
  void diagnostic(const std::string& name, const std::string& unit, double) {
    add("diag_" + name, unit, "the controller's diagnostic " + name);
  }

 private:
  void add(std::string name, std::string unit, std::string meaning) {
    s_.columns.push_back(std::move(name));
    s_.docs.push_back({std::move(unit), std::move(meaning)});
  }
  TimeSeries& s_;
};

class RowWriter {
 public:
  explicit RowWriter(std::vector<double>& values) : out_(values) {}
  void one(const char*, const char*, const char*, double v) { out_.push_back(v); }
  void per_joint(const char*, const char*, const char*, const Eigen::VectorXd& v) {
    out_.insert(out_.end(), v.data(), v.data() + v.size());
  }
  void xyz(const char*, const char*, const char*, const Eigen::Vector3d& v) { out_.insert(out_.end(), v.data(), v.data() + 3); }
  void diagnostic(const std::string&, const std::string&, double v) { out_.push_back(v); }

 private:
  std::vector<double>& out_;
};

}  // namespace

SceneStepper::SceneStepper(const Scene& scene, const std::string& controller)
    : SceneStepper(scene, controller, ControllerFactory{}) {}

SceneStepper::SceneStepper(const Scene& scene, const std::string& controller, const ControllerFactory& make)
    : scene_(scene), name_(controller), nominal_(copy_model(scene.model.get())), plant_(scene.plant_model.get()) {
  BuiltController built;
  if (make) {
    built.table = controller;
    built.controller = make(make_controller_setup(scene, controller, nominal_.get()));
    if (!built.controller) throw std::runtime_error(fmt::format("controller '{}': its factory built nothing", controller));
  } else {
    built = build_controller(scene, controller, nominal_.get());
    source_ = find_controller(controller).plugin;
    parameters_ = built.parameters;
  }
  params_ = std::move(built.merged);
  controller_ = std::move(built.controller);
  control_every_ = steps_per(controller_->sample_time(), plant_.timestep(),
                             make ? fmt::format("controller '{}': sample_time", controller)
                                  : fmt::format("{}: field 'controllers.{}.sample_time_s'", scene.file, built.table));
  plant_.reset(scene.q0, scene.qdot0);
  volts_ = Eigen::VectorXd::Zero(plant_.dofs());
  if (!scene.sensors.measurement_ideal()) sensors_.emplace(scene.sensors, plant_.timestep(), plant_.q(), plant_.qdot());
  if (!scene.sensors.actuation_ideal()) actuation_.emplace(scene.sensors, scene.voltage_limit);
}

void SceneStepper::read_sensors(Eigen::VectorXd& q, Eigen::VectorXd& qdot) const {
  if (!sensors_) {
    plant_.read_state(q, qdot);
  } else {
    q = sensors_->q();
    qdot = sensors_->qdot();
  }
}

bool SceneStepper::prepare(bool allow_control) {
  const double dt = plant_.timestep(), t = time();
  while (next_event_ < scene_.events.size() && scene_.events[next_event_].time <= t + 0.5 * dt) {
    const SceneEvent& e = scene_.events[next_event_++];
    if (e.plant_model) plant_.adopt_parameters(e.plant_model.get());
    if (e.sets_payload) plant_.set_payload_mass(e.payload_kg);
    if (e.sets_disturbance) {
      plant_.set_disturbance(e.disturbance_nm);
      disturbance_until_ = e.time + e.disturbance_duration;
    }
  }
  if (disturbance_until_ >= 0 && t >= disturbance_until_ - 0.5 * dt) {
    plant_.set_disturbance(Eigen::VectorXd::Zero(plant_.dofs()));
    disturbance_until_ = -1;
  }
  const bool sample = allow_control && k_ % control_every_ == 0;
  if (sample) control(t);
  if (actuation_) actuation_->apply_due(k_, plant_);
  return sample;
}

void SceneStepper::control(double t) {
  measured_.time = t;
  read_sensors(measured_.q, measured_.qdot);
  const auto c0 = std::chrono::steady_clock::now();
  volts_ = controller_->compute(measured_);
  compute_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
  if (volts_.size() != plant_.dofs())
    throw std::runtime_error(fmt::format("controller '{}' returned {} voltages at t = {} s; the arm has {} motors "
                                         "(one voltage per joint)", name_, volts_.size(), t, plant_.dofs()));
  for (Eigen::Index i = 0; i < volts_.size(); ++i)
    if (!std::isfinite(volts_[i]))
      throw std::runtime_error(fmt::format("controller '{}' returned a non-finite voltage ({}) for joint {} at t = {} s",
                                           name_, volts_[i], i + 1, t));
  volts_ = volts_.cwiseMax(-scene_.voltage_limit).cwiseMin(scene_.voltage_limit);
  if (!actuation_) {
    plant_.set_voltages(volts_);
  } else {
    volts_ = actuation_->quantise(volts_);
    actuation_->command(k_, volts_);
  }
}

void SceneStepper::advance() {
  plant_.step();
  ++k_;
  if (sensors_) {
    plant_.read_state(true_q_, true_qdot_);
    sensors_->observe(true_q_, true_qdot_);
  }
}

RunResult run_scene(const Scene& scene, const std::string& controller_name, const RunOptions& options) {
  SceneStepper stepper(scene, controller_name);
  return run_scene(stepper, scene, options);
}

namespace {

// What a run records that does not depend on how it goes: the scene's and controller's names,
// files and parameters.
void describe_run(const SceneStepper& stepper, const Scene& scene, RunResult& result) {
  result.scene = scene.name;
  result.controller = stepper.name();
  result.warnings = scene.warnings;
  result.overrides = scene.overrides;
  result.scene_file = std::filesystem::absolute(scene.file).lexically_normal().string();
  result.scene_sha256 = scene.file_sha256;
  result.model_sha256 = scene.model_sha256;
  result.controller_plugin = stepper.source();
  result.parameters = scene.parameters;
  for (const auto& [key, value] : stepper.controller_parameters()) result.parameters[key] = value;
  result.sample_time = stepper.controller().sample_time();
}

// The logged instant at time t: the plant, the reference and the tracking state.
void observe(const SceneStepper& stepper, const Scene& scene, double t, LoggedInstant& x) {
  const Plant& plant = stepper.plant();
  x.t = t;
  x.ref = scene.path->sample(t);
  x.ee = plant.ee_position();
  x.ee_vel = plant.ee_velocity();
  x.err = x.ee - x.ref.position;
  x.tracking = {t, x.err.norm(), (x.ee_vel - x.ref.velocity).norm(), scene.path->distance(x.ee)};
  x.q = plant.q();
  x.qdot = plant.qdot();
  x.volts = plant.voltages();
  x.payload_kg = plant.payload_mass();
  if (x.sensed) {
    stepper.read_sensors(x.q_measured, x.qdot_measured);
    x.volts_commanded = stepper.applied_voltages();
  }
}

}  // namespace

RunResult run_scene(SceneStepper& stepper, const Scene& scene, const RunOptions& options) {
  const Controller& controller = stepper.controller();
  const Plant& plant = stepper.plant();
  const double dt = plant.timestep();
  const double duration = options.duration >= 0 ? options.duration : scene.duration;
  long steps = std::lround(duration / dt);
  const long control_every = stepper.control_every();
  const long log_every = steps_per(scene.log_interval, dt, fmt::format("{}: field 'log_interval_s'", scene.file));
  const long progress_every = std::max(1L, steps / 100);

  RunResult result;
  describe_run(stepper, scene, result);
  const int joints = plant.dofs();
  const Diagnostics diagnostics = controller.diagnostics();
  std::vector<double> diag(diagnostics.size(), NAN);
  LoggedInstant instant;
  instant.diagnostics = &diag;
  instant.sensed = !scene.sensors.ideal();
  instant.q = instant.qdot = instant.volts = Eigen::VectorXd::Zero(joints);
  instant.q_measured = instant.qdot_measured = instant.volts_commanded = instant.q;
  ColumnNamer namer(result.series);
  series_row(namer, diagnostics, instant);
  result.series.values.reserve(result.series.columns.size() * (steps / log_every + 2));
  RowWriter row(result.series.values);
  result.timing_columns = controller.timing_names();
  std::vector<double> timing_values;

  MetricSettings settings;
  settings.sample_time = controller.sample_time();
  settings.voltage_limit = scene.voltage_limit;
  settings.reach_tolerance = scene.reach_tolerance;
  settings.reach_hold = scene.reach_hold;
  settings.settle_time = scene.settle_time;
  settings.joint_speed_limit = scene.joint_speed_limit;
  MetricsAccumulator metrics(settings, joints);
  metrics.reserve(steps / log_every + 2, steps / control_every + 1);
  const auto wall_start = std::chrono::steady_clock::now();

  long k = 0;
  try {
    for (; k <= steps; ++k) {
      if (const int sig = interrupt_signal()) {
        result.stop_signal = sig;
        result.incomplete_reason = fmt::format("interrupted by {} at t = {:.3f} s", signal_name(sig), stepper.time());
        break;
      }
      const double t = stepper.time();
      if (stepper.prepare(k < steps)) {
        metrics.control(stepper.applied_voltages(), stepper.last_compute_us());
        result.sample_times.push_back(t);
        if (!result.timing_columns.empty()) {
          controller.timings(timing_values);
          result.timing_values.insert(result.timing_values.end(), timing_values.begin(), timing_values.end());
        }
        if (!diagnostics.empty()) {
          read_diagnostics(diagnostics, diag);
          result.sample_diagnostics.push_back(diag);
        }
      }
      // Tracking is measured at the log rate (10 ms by default): fine for metrics of controllers
      // sampling at 1 ms-0.2 s, and it keeps the per-step cost of the loop close to mj_step's.
      if (k % log_every == 0) {
        observe(stepper, scene, t, instant);
        metrics.log(instant.tracking, instant.qdot);
        series_row(row, diagnostics, instant);
        if (options.observer) options.observer(plant, instant.ref);
      }
      if (options.progress && k % progress_every == 0) options.progress(static_cast<double>(k) / steps);
      if (k < steps) stepper.advance();
    }
  } catch (const PlantUnstable& e) {
    result.incomplete_reason = e.what();
  }
  result.complete = result.incomplete_reason.empty();
  if (!result.complete) steps = k;  // the steps done

  result.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.sim_time = steps * dt;
  result.physics_steps = steps;
  result.controller_samples = static_cast<long>(metrics.controller_samples());
  result.metrics = metrics.metrics(result.sim_time);
  result.compute_us = metrics.compute_us();
  controller.summarise(result.sample_times, result.sample_diagnostics, result.metrics.transition_time.value_or(INFINITY),
                       result.controller_metrics);
  return result;
}

}  // namespace armsim
