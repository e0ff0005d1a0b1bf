// The Python module armsim._armsim: the same core as the armsim command, so a scene run from
// Python gives the command's bytes. Thin on purpose: argument conversion and object lifetimes
// here, conveniences (overrides as Python values, the Controller base class) in armsim/__init__.py.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/motor.h>
#include <armsim/arm/plant.h>
#include <armsim/controllers/controller.h>
#include <armsim/controllers/plugin.h>
#include <armsim/core/errors.h>
#include <armsim/core/staging.h>
#include <armsim/core/version.h>
#include <armsim/experiment/bench.h>
#include <armsim/experiment/compare.h>
#include <armsim/experiment/league.h>
#include <armsim/experiment/replay.h>
#include <armsim/experiment/sweep.h>
#include <armsim/training/training_pipeline.h>
#include <armsim/render/render.h>
#include <armsim/report/comparison.h>
#include <armsim/report/outputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace py = pybind11;

namespace armsim {
namespace {

using ScenePtr = std::shared_ptr<const Scene>;

// The nominal arm as a controller sees it, on its own copy of the model and its own mjData:
// kinematics, rigid-body dynamics and the motors' inverse model, sizes checked.
class NominalModel {
 public:
  explicit NominalModel(const ScenePtr& scene)
      : scene_(scene), model_(copy_model(scene->model.get())), data_(make_data(model_.get())),
        motors_(motor_params(model_.get())) {}

  int joints() const { return model_->nu; }
  Eigen::Vector3d position(const Eigen::VectorXd& q) const { return scene_->kinematics->position(checked(q, "q")); }
  Eigen::Matrix3Xd jacobian(const Eigen::VectorXd& q) const {
    Eigen::Matrix3Xd J(3, joints());
    scene_->kinematics->jacobian(checked(q, "q"), J);
    return J;
  }
  std::optional<Eigen::VectorXd> inverse_kinematics(const Eigen::Vector3d& p, const Eigen::VectorXd& seed) const {
    return scene_->kinematics->inverse(p, checked(seed, "seed"));
  }
  Eigen::MatrixXd mass_matrix(const Eigen::VectorXd& q) { return joint_space_inertia(model_.get(), data_.get(), checked(q, "q")); }
  // c(q, qd) + g(q): MuJoCo's bias forces of the nominal model (no friction).
  Eigen::VectorXd bias_forces(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
    checked(q, "q"), checked(qdot, "qdot");
    mju_copy(data_->qpos, q.data(), model_->nq);
    mju_copy(data_->qvel, qdot.data(), model_->nv);
    mj_forward(model_.get(), data_.get());
    return Eigen::Map<const Eigen::VectorXd>(data_->qfrc_bias, model_->nv);
  }
  Eigen::VectorXd inverse_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, const Eigen::VectorXd& qddot,
                                   const std::optional<Eigen::VectorXd>& friction_velocity) {
    checked(q, "q"), checked(qdot, "qdot"), checked(qddot, "qddot");
    if (friction_velocity) checked(*friction_velocity, "friction_velocity");
    return nominal_joint_torques(model_.get(), data_.get(), q, qdot, qddot, friction_velocity ? &*friction_velocity : nullptr);
  }
  Eigen::VectorXd voltages(const Eigen::VectorXd& tau, const Eigen::VectorXd& qdot) const {
    return voltages_for_joint_torques(motors_, checked(tau, "tau"), checked(qdot, "qdot"));
  }
  py::list motors() const {
    py::list out;
    for (const MotorParams& p : motors_)
      out.append(py::dict(py::arg("Ra") = p.Ra, py::arg("KE") = p.KE, py::arg("KT") = p.KT, py::arg("Bm") = p.Bm,
                          py::arg("Jm") = p.Jm, py::arg("gear") = p.gear));
    return out;
  }

 private:
  const Eigen::VectorXd& checked(const Eigen::VectorXd& v, const char* what) const {
    if (v.size() != joints())
      throw py::value_error(fmt::format("{}: {} values given, the arm has {} joints", what, v.size(), joints()));
    return v;
  }
  ScenePtr scene_;
  ModelPtr model_;
  DataPtr data_;
  std::vector<MotorParams> motors_;
};

// (position, velocity, acceleration) of the path's reference at t, as NumPy arrays.
py::tuple reference_tuple(const Path& path, double t) {
  const PathSample s = path.sample(t);
  return py::make_tuple(s.position, s.velocity, s.acceleration);
}

// What a Python controller's reset(setup) gets: the task and the nominal model. joint_reference
// follows the path through inverse kinematics, each solution seeded by the last (as ctc's).
class PySetup {
 public:
  PySetup(const ScenePtr& scene, std::string name)
      : scene_(scene), name_(std::move(name)), model_(std::make_shared<NominalModel>(scene)) {}
  const std::string& name() const { return name_; }
  std::shared_ptr<NominalModel> model() const { return model_; }
  int joints() const { return model_->joints(); }
  double voltage_limit() const { return scene_->voltage_limit; }
  Eigen::VectorXd rest_q() const { return scene_->rest_q; }
  py::tuple reference(double t) const { return reference_tuple(*scene_->path, t); }
  py::tuple joint_reference(double t) {
    reference_ = armsim::joint_reference(*scene_->kinematics, scene_->path->sample(t), reference_);
    return py::make_tuple(reference_.q, reference_.qdot, reference_.qddot);
  }

 private:
  ScenePtr scene_;
  std::string name_;
  std::shared_ptr<NominalModel> model_;
  JointReference reference_;
};

// A Python object driving the arm through the Controller interface: sample_time (s), compute(t,
// q, qdot) -> volts, and optionally diagnostic_names() / diagnostics() / diagnostic_units(). Each
// call takes the GIL; diagnostics() is called once per sample, at the first value the run reads.
// a Python exception travels up through the run as error_already_set and is raised again, with
// its traceback, by the function that started the run.
class PythonController : public Controller {
 public:
  PythonController(py::object obj, const std::string& name) : obj_(std::move(obj)) {
    sample_time_ = py::cast<double>(obj_.attr("sample_time"));
    if (!std::isfinite(sample_time_) || !(sample_time_ > 0))
      throw InputError(fmt::format("controller '{}': sample_time must be a number of seconds > 0 (got {})", name, sample_time_));
    if (py::hasattr(obj_, "diagnostic_names")) names_ = py::cast<std::vector<std::string>>(obj_.attr("diagnostic_names")());
    if (py::hasattr(obj_, "diagnostic_units")) units_ = py::cast<std::vector<std::string>>(obj_.attr("diagnostic_units")());
  }
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState& x) override {
    py::gil_scoped_acquire gil;
    values_fresh_ = false;
    return py::cast<Eigen::VectorXd>(obj_.attr("compute")(x.time, x.q, x.qdot));
  }
  Diagnostics diagnostics() const override {
    Diagnostics list;
    for (size_t i = 0; i < names_.size(); ++i)
      list.push_back({names_[i], i < units_.size() ? units_[i] : "", [this, i] { return sample_values()[i]; }});
    return list;
  }
  ~PythonController() override {
    py::gil_scoped_acquire gil;
    obj_ = py::object();
  }

 private:
  // The object's diagnostics() of the last sample, asked for once.
  const std::vector<double>& sample_values() const {
    if (values_fresh_) return values_;
    py::gil_scoped_acquire gil;
    values_ = py::cast<std::vector<double>>(obj_.attr("diagnostics")());
    if (values_.size() != names_.size())
      throw std::runtime_error(fmt::format("diagnostics() returned {} values for {} diagnostic_names()", values_.size(), names_.size()));
    values_fresh_ = true;
    return values_;
  }

  py::object obj_;
  double sample_time_ = 0;
  std::vector<std::string> names_, units_;
  mutable std::vector<double> values_;
  mutable bool values_fresh_ = false;
};

std::string python_name(const py::object& obj) {
  if (py::hasattr(obj, "name")) return py::cast<std::string>(obj.attr("name"));
  return py::cast<std::string>(obj.attr("__class__").attr("__name__"));
}

// A built-in (or plug-in) name, or a Python controller object.
std::unique_ptr<SceneStepper> make_stepper(const ScenePtr& scene, const py::object& controller) {
  if (py::isinstance<py::str>(controller)) return std::make_unique<SceneStepper>(*scene, py::cast<std::string>(controller));
  const std::string name = python_name(controller);
  const ControllerFactory make = [scene, controller, name](const ControllerSetup&) -> std::unique_ptr<Controller> {
    auto setup = std::make_shared<PySetup>(scene, name);
    if (py::hasattr(controller, "reset")) controller.attr("reset")(setup);
    return std::make_unique<PythonController>(controller, name);
  };
  return std::make_unique<SceneStepper>(*scene, name, make);
}

struct PyResult {
  ScenePtr scene;
  RunResult run;
};

// Runs with the GIL released; Ctrl-C reaches Python at the next progress tick (about 100 a run).
// `duration`: simulated seconds, checked as the command's --duration; none: the scene's.
double checked_duration(const std::optional<double>& seconds) { return optional_duration(seconds, "duration"); }

// RunOptions::progress of a run from Python: Ctrl-C (a pending signal) ends it with KeyboardInterrupt.
std::function<void(double)> python_progress() {
  return [](double) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  };
}

PyResult run_stepper(const ScenePtr& scene, SceneStepper& stepper, const std::optional<double>& duration) {
  RunOptions o;
  o.duration = checked_duration(duration);
  o.progress = python_progress();
  PyResult r{scene, {}};
  {
    py::gil_scoped_release nogil;
    r.run = run_scene(stepper, *scene, o);
  }
  return r;
}

py::dict series_dict(const RunResult& r) {
  const TimeSeries& ts = r.series;
  py::dict out;
  const size_t rows = ts.rows(), cols = ts.columns.size();
  for (size_t c = 0; c < cols; ++c) {
    py::array_t<double> a(static_cast<py::ssize_t>(rows));
    double* p = a.mutable_data();
    for (size_t i = 0; i < rows; ++i) p[i] = ts.at(i, c);
    out[py::str(ts.columns[c])] = a;
  }
  return out;
}

py::object json_to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// What armsim.render and armsim.render_runs take, checked as the command's options are.
VideoOptions video_options(const std::string& out, const std::optional<double>& duration, int width, int height, int fps,
                           const std::string& layout, const std::string& camera, bool quiet) {
  VideoOptions o;
  o.out = out;
  o.duration = checked_duration(duration);
  o.fps = fps;
  o.quiet = quiet;
  o.frame.width = width;
  o.frame.height = height;
  o.frame.camera = camera;
  o.frame.layout = parse_layout(layout);
  return o;
}

py::dict video_dict(const VideoResult& r) {
  return py::dict(py::arg("path") = r.path, py::arg("frames") = r.frames, py::arg("gl") = r.gl);
}

// A merged sweep as armsim.merge() returns it.
py::dict merge_dict(const MergeResult& r) {
  return py::dict(py::arg("out") = r.out, py::arg("cases") = r.cases, py::arg("controllers") = r.controllers,
                  py::arg("incomplete") = r.incomplete, py::arg("complete") = r.complete(), py::arg("summary") = r.summary);
}

// Env: the scene's plant stepped by the caller's voltages at a fixed sample time.
class HeldVoltages : public Controller {
 public:
  HeldVoltages(double sample_time, int joints) : volts(Eigen::VectorXd::Zero(joints)), sample_time_(sample_time) {}
  double sample_time() const override { return sample_time_; }
  Eigen::VectorXd compute(const MeasuredState&) override { return volts; }
  Eigen::VectorXd volts;  // what Env.step holds until the next sample

 private:
  double sample_time_;
};

class PyEnv {
 public:
  PyEnv(const ScenePtr& scene, double sample_time, const std::optional<double>& duration)
      : base_(scene), sample_time_(sample_time), duration_(duration ? check_duration(*duration, "duration") : scene->duration) {
    if (!std::isfinite(sample_time) || !(sample_time > 0)) throw InputError("Env: sample_time must be a number of seconds > 0");
    reset(std::nullopt);
  }
  // obs = [measured q, measured qdot, reference position, reference velocity].
  py::tuple reset(std::optional<std::uint64_t> seed) {
    auto scene = std::make_shared<Scene>(*base_);
    if (seed) scene->sensors.seed = *seed;
    stepper_.reset();  // it refers to the scene replaced below
    held_ = nullptr;
    scene_ = scene;
    const ControllerFactory make = [this](const ControllerSetup& s) -> std::unique_ptr<Controller> {
      auto c = std::make_unique<HeldVoltages>(sample_time_, s.nominal_model->nu);
      held_ = c.get();
      return c;
    };
    stepper_ = std::make_unique<SceneStepper>(*scene_, "env", make);
    done_ = false;
    return py::make_tuple(observation(), info(""));
  }
  py::tuple step(const Eigen::VectorXd& volts) {
    if (done_) throw py::value_error("Env.step: the episode has ended; call reset()");
    if (volts.size() != stepper_->plant().dofs() || !volts.allFinite())
      throw py::value_error(fmt::format("Env.step: {} finite voltages needed, got {}", stepper_->plant().dofs(), volts.size()));
    held_->volts = volts;
    std::string unstable;
    try {
      for (long i = 0; i < stepper_->control_every(); ++i) stepper_->prepare(), stepper_->advance();
    } catch (const PlantUnstable& e) {
      unstable = e.what();
    }
    const double dt = stepper_->plant().timestep();
    const bool terminated = !unstable.empty();
    const bool truncated = !terminated && stepper_->time() >= duration_ - 0.5 * dt;
    done_ = terminated || truncated;
    const double reward = terminated ? -INFINITY : -position_error();
    return py::make_tuple(observation(), reward, terminated, truncated, info(unstable));
  }
  double time() const { return stepper_->time(); }
  int observation_size() const { return 2 * stepper_->plant().dofs() + 6; }
  int action_size() const { return stepper_->plant().dofs(); }
  double voltage_limit() const { return scene_->voltage_limit; }

 private:
  double position_error() const {
    return (stepper_->plant().ee_position() - scene_->path->sample(stepper_->time()).position).norm();
  }
  Eigen::VectorXd observation() const {
    Eigen::VectorXd q, qd;
    stepper_->read_sensors(q, qd);
    const PathSample ref = scene_->path->sample(stepper_->time());
    Eigen::VectorXd obs(observation_size());
    obs << q, qd, ref.position, ref.velocity;
    return obs;
  }
  py::dict info(const std::string& unstable) const {
    py::dict d;
    d["time"] = stepper_->time();
    d["ee_position"] = Eigen::Vector3d(stepper_->plant().ee_position());
    d["reference"] = Eigen::Vector3d(scene_->path->sample(stepper_->time()).position);
    d["position_error"] = position_error();
    d["applied_voltages"] = stepper_->applied_voltages();
    if (!unstable.empty()) d["unstable"] = unstable;
    return d;
  }
  ScenePtr base_, scene_;
  double sample_time_, duration_;
  std::unique_ptr<SceneStepper> stepper_;
  HeldVoltages* held_ = nullptr;
  bool done_ = false;
};

// The version, the scene files found, the controllers registered, plug-ins.
void bind_registry(py::module_& m) {
  m.def("version", [] { return version_line(mj_versionString()); });
  m.def("scene_files", &list_scene_files, "Paths of the scenes found (shipped and in the data directories)");
  m.def("controller_entries", [] {
    py::list out;
    for (const ControllerEntry& e : controller_registry())
      out.append(py::dict(py::arg("name") = e.name, py::arg("summary") = e.summary, py::arg("plugin") = e.plugin));
    return out;
  });
  m.def("load_plugin", &load_plugin, py::arg("path"));
  m.def("allow_scene_plugins", &allow_scene_plugins, py::arg("allow"));
}

// Scenes and the nominal model.
void bind_scenes(py::module_& m) {
  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "A loaded, validated scene (armsim.load_scene)")
      .def_readonly("name", &Scene::name)
      .def_readonly("description", &Scene::description)
      .def_readonly("file", &Scene::file)
      .def_readonly("model_file", &Scene::model_file)
      .def_readonly("paper_table", &Scene::paper_table)
      .def_readonly("duration", &Scene::duration, "simulated seconds")
      .def_readonly("log_interval", &Scene::log_interval, "s between logged rows")
      .def_readonly("voltage_limit", &Scene::voltage_limit, "V, every motor")
      .def_readonly("q0", &Scene::q0, "start joint angles (rad)")
      .def_readonly("qdot0", &Scene::qdot0, "start joint speeds (rad/s)")
      .def_readonly("rest_q", &Scene::rest_q, "rest posture (rad)")
      .def_readonly("overrides", &Scene::overrides, "the KEY=VALUE assignments applied")
      .def_readonly("warnings", &Scene::warnings)
      .def_readonly("plugins", &Scene::plugins)
      .def_readonly("file_sha256", &Scene::file_sha256)
      .def_readonly("model_sha256", &Scene::model_sha256)
      .def_property_readonly("joints", [](const Scene& s) { return s.model->nu; })
      .def_property_readonly("path_kind", [](const Scene& s) { return s.path->kind(); })
      .def_property_readonly("path_length", [](const Scene& s) { return s.path->length(); }, "m")
      .def_property_readonly("path_speed", [](const Scene& s) { return s.path->speed(); }, "m/s")
      .def("reference", [](const Scene& s, double t) { return reference_tuple(*s.path, t); }, py::arg("t"),
           "(position, velocity, acceleration) of the path's reference at t (m, m/s, m/s^2)")
      .def("__repr__", [](const Scene& s) { return fmt::format("<armsim.Scene '{}' ({})>", s.name, s.file); });

  m.def("load_scene", [](const std::string& name, const std::vector<std::string>& overrides) {
    check_path_text(name, "scene");
    return std::make_shared<Scene>(load_validated_scene(resolve_scene_path(name), overrides));
  }, py::arg("name_or_path"), py::arg("overrides"));

  py::class_<NominalModel, std::shared_ptr<NominalModel>>(m, "NominalModel",
      "The nominal arm on its own copy of the model: kinematics, dynamics, motors")
      .def(py::init<const ScenePtr&>(), py::arg("scene"), "the scene's nominal arm (what its controllers get)")
      .def_property_readonly("joints", &NominalModel::joints)
      .def("position", &NominalModel::position, py::arg("q"), "end-effector position (m) at joint angles q (rad)")
      .def("jacobian", &NominalModel::jacobian, py::arg("q"), "3 x n end-effector Jacobian (m/rad)")
      .def("inverse_kinematics", &NominalModel::inverse_kinematics, py::arg("position"), py::arg("seed"),
           "joint angles reaching the position, continuing from seed; None if unreachable")
      .def("mass_matrix", &NominalModel::mass_matrix, py::arg("q"), "joint-space inertia M(q), armature included")
      .def("bias_forces", &NominalModel::bias_forces, py::arg("q"), py::arg("qdot"), "c(q, qdot) + g(q) (N m)")
      .def("inverse_dynamics", &NominalModel::inverse_dynamics, py::arg("q"), py::arg("qdot"), py::arg("qddot"),
           py::arg("friction_velocity") = py::none(),
           "M qddot + c + g + viscous and dry friction (N m); dry friction's sign from friction_velocity if given")
      .def("voltages", &NominalModel::voltages, py::arg("tau"), py::arg("qdot"),
           "the motors' inverse model: armature voltages giving joint torques tau at joint speeds qdot")
      .def_property_readonly("motors", &NominalModel::motors);
}

// One run: the setup a Python controller gets, the result, armsim.run.
void bind_runs(py::module_& m) {
  py::class_<PySetup, std::shared_ptr<PySetup>>(m, "Setup", "What Controller.reset(setup) receives")
      .def_property_readonly("name", &PySetup::name)
      .def_property_readonly("model", &PySetup::model)
      .def_property_readonly("joints", &PySetup::joints)
      .def_property_readonly("voltage_limit", &PySetup::voltage_limit)
      .def_property_readonly("rest_q", &PySetup::rest_q)
      .def("reference", &PySetup::reference, py::arg("t"), "(position, velocity, acceleration) of the path at t")
      .def("joint_reference", &PySetup::joint_reference, py::arg("t"),
           "(q, qdot, qddot) of the path at t through inverse kinematics, seeded by the last call's q");

  py::class_<PyResult>(m, "RunResult")
      .def_property_readonly("scene", [](const PyResult& r) { return r.run.scene; })
      .def_property_readonly("controller", [](const PyResult& r) { return r.run.controller; })
      .def_property_readonly("complete", [](const PyResult& r) { return r.run.complete; })
      .def_property_readonly("incomplete_reason", [](const PyResult& r) { return r.run.incomplete_reason; })
      .def_property_readonly("columns", [](const PyResult& r) { return r.run.series.columns; })
      .def("series", [](const PyResult& r) { return series_dict(r.run); })
      .def("summary", [](const PyResult& r) { return json_to_python(summary_json(r.run)); })
      .def("save", [](const PyResult& r, const std::string& dir) {
        Staged out(dir, Staged::Kind::kDirectory, "dir");
        write_run(r.run, out.path());
        out.commit("armsim run", !r.run.complete);
      }, py::arg("dir"));

  m.def("run", [](const ScenePtr& scene, const py::object& controller, const std::optional<double>& duration) {
    std::unique_ptr<SceneStepper> stepper = make_stepper(scene, controller);
    return run_stepper(scene, *stepper, duration);
  }, py::arg("scene"), py::arg("controller"), py::arg("duration"));
}

void bind_compare_and_league(py::module_& m) {
  // The experiments (src/experiment/): run with the GIL released; armsim/__init__.py turns what
  // they return into Results and raises IncompleteError (carrying it) when `complete` is false.
  m.def("compare", [](const ScenePtr& scene, const std::vector<py::object>& controllers, const std::optional<double>& duration,
                      const std::string& out, bool figures, const std::string& baseline) {
    std::vector<std::unique_ptr<SceneStepper>> steppers;
    for (const py::object& c : controllers) steppers.push_back(make_stepper(scene, c));
    CompareOptions o;
    o.duration = duration;
    o.out = out;
    o.figures = figures;
    o.baseline = baseline;
    o.progress = [](const std::string&) { return python_progress(); };
    o.option_prefix = "";
    CompareResult r;
    {
      py::gil_scoped_release nogil;
      r = run_compare(*scene, std::move(steppers), o);
    }
    std::vector<PyResult> runs;
    for (RunResult& run : r.runs) runs.push_back({scene, std::move(run)});
    return py::dict(py::arg("runs") = runs, py::arg("complete") = r.complete(), py::arg("not_run") = r.not_run,
                    py::arg("table") = r.table, py::arg("out") = r.out);
  }, py::arg("scene"), py::arg("controllers"), py::arg("duration"), py::arg("out"), py::arg("figures"), py::arg("baseline"));

  m.def("league", [](const std::vector<std::string>& scenes, bool with_shipped, const std::vector<std::string>& controllers,
                     const std::vector<std::string>& overrides, const std::string& out, const std::optional<double>& duration,
                     int jobs, bool figures, bool quiet) {
    LeagueOptions o;
    o.scenes = scenes;
    o.with_shipped = with_shipped;
    o.controllers = controllers;
    o.overrides = overrides;
    o.out = out;
    o.duration = duration;
    o.jobs = jobs;
    o.figures = figures;
    o.quiet = quiet;
    o.option_prefix = "";
    LeagueResult r;
    {
      py::gil_scoped_release nogil;
      r = run_league(o);
    }
    py::dict d = r.json.is_null() ? py::dict() : py::cast<py::dict>(json_to_python(r.json));
    d["table"] = r.table;
    d["out"] = r.out;
    d["figure"] = r.figure;
    d["complete"] = r.complete();
    d["stop_reason"] = r.stop_reason;
    return d;
  }, py::arg("scenes"), py::arg("with_shipped"), py::arg("controllers"), py::arg("overrides"), py::arg("out"),
     py::arg("duration"), py::arg("jobs"), py::arg("figures"), py::arg("quiet"));
}

// Sweeps: on one machine, in shards, and as a Slurm array; their merge.
void bind_sweeps(py::module_& m) {
  m.def("sweep", [](const std::string& spec, const std::string& out, const std::string& shard, int jobs, bool resume,
                    bool series, bool figures, bool quiet) {
    SweepOptions o;
    o.spec = spec;
    o.out = out;
    o.shard = shard;
    o.jobs = jobs;
    o.resume = resume;
    o.series = series;
    o.figures = figures;
    o.quiet = quiet;
    o.option_prefix = "";
    o.spec_name = "spec";
    SweepResult r;
    {
      py::gil_scoped_release nogil;
      r = run_sweep(o);
    }
    py::dict d(py::arg("out") = out, py::arg("shard") = r.shard, py::arg("shards") = r.shards, py::arg("cases") = r.cases,
               py::arg("runs") = r.runs, py::arg("done_before") = r.done_before, py::arg("complete") = r.complete());
    d["merged"] = r.merged ? merge_dict(*r.merged) : py::object(py::none());
    return d;
  }, py::arg("spec"), py::arg("out"), py::arg("shard"), py::arg("jobs"), py::arg("resume"), py::arg("series"),
     py::arg("figures"), py::arg("quiet"));

  m.def("slurm_jobs", [](const std::string& spec, const std::string& out, int shards, int jobs, const std::string& partition,
                         const std::string& time_limit, bool figures, const std::string& executable, bool quiet) {
    SweepOptions o;
    o.spec = spec;
    o.out = out;
    o.jobs = jobs;
    o.figures = figures;
    o.quiet = quiet;
    o.option_prefix = "";
    o.spec_name = "spec";
    SlurmOptions so;
    so.shards = shards;
    so.partition = partition;
    so.time_limit = time_limit;
    so.executable = executable;
    so.notice = [](const std::string&) {};  // the paths are returned
    SlurmResult r;
    {
      py::gil_scoped_release nogil;
      r = write_slurm_jobs(o, so);
    }
    return py::dict(py::arg("out") = r.out, py::arg("shards") = r.shards,
                    py::arg("array_script") = r.out + "/slurm/sweep.sbatch", py::arg("merge_script") = r.out + "/slurm/merge.sbatch");
  }, py::arg("spec"), py::arg("out"), py::arg("shards"), py::arg("jobs"), py::arg("partition"), py::arg("time_limit"),
     py::arg("figures"), py::arg("executable"), py::arg("quiet"));

  m.def("merge", [](const std::string& dir, bool figures) {
    MergeOptions o;
    o.dir = dir;
    o.figures = figures;
    o.dir_name = "out";
    MergeResult r;
    {
      py::gil_scoped_release nogil;
      r = merge_sweep(o);
    }
    return merge_dict(r);
  }, py::arg("out"), py::arg("figures"));
}

// The bench of every scene and controller, and its regression check.
void bind_bench(py::module_& m) {
  m.def("bench", [](const std::vector<std::string>& scenes, const std::vector<std::string>& controllers,
                    const std::vector<std::string>& overrides, const std::string& out, const std::string& compare,
                    double threshold, double compute_threshold, const std::optional<double>& duration, int jobs,
                    const std::string& executable, bool quiet) {
    BenchOptions o;
    o.scenes = scenes;
    o.controllers = controllers;
    o.overrides = overrides;
    o.out = out;
    o.compare = compare;
    o.thresholds.tracking_pct = threshold;
    o.thresholds.compute_pct = compute_threshold;
    o.duration = duration;
    o.jobs = jobs;
    o.executable = executable;
    o.quiet = quiet;
    o.option_prefix = "";
    BenchResult r;
    {
      py::gil_scoped_release nogil;
      r = run_bench(o);
    }
    py::dict d = py::cast<py::dict>(json_to_python(bench_json(r.bench)));
    d["table"] = r.table;
    d["comparison"] = r.comparison;
    d["regressed"] = r.regressed;
    d["out"] = r.out;
    d["complete"] = r.complete();
    return d;
  }, py::arg("scenes"), py::arg("controllers"), py::arg("overrides"), py::arg("out"), py::arg("compare"),
     py::arg("threshold"), py::arg("compute_threshold"), py::arg("duration"), py::arg("jobs"), py::arg("executable"),
     py::arg("quiet"));
}

// The comparison table and videos, from new runs or saved ones.
void bind_comparisons(py::module_& m) {
  m.def("comparison_table", [](const ScenePtr& scene, const std::vector<PyResult>& results, const std::string& baseline) {
    std::vector<RunResult> runs;
    for (const PyResult& r : results) runs.push_back(r.run);
    return comparison_table_markdown(*scene, runs, baseline);
  }, py::arg("scene"), py::arg("results"), py::arg("baseline"));

  m.def("render", [](const ScenePtr& scene, const std::vector<py::object>& controllers, const std::string& out,
                     const std::optional<double>& duration, int width, int height, int fps, const std::string& layout, const std::string& camera,
                     bool quiet) {
    // Names are simulated; Results (of this scene) are replayed from their series, as `render RUN_DIR...`.
    std::vector<std::string> names;
    std::vector<RunRecorder> recorders;
    for (const py::object& c : controllers) {
      if (py::isinstance<py::str>(c)) {
        names.push_back(py::cast<std::string>(c));
      } else {
        const PyResult& r = py::cast<const PyResult&>(c);
        if (r.scene.get() != scene.get())
          throw InputError(fmt::format("controllers: the result of {} / {} ran another scene object", r.run.scene, r.run.controller));
        names.push_back(r.run.controller);
        recorders.push_back(RunRecorder::from_series(r.run.series, r.run.controller));
      }
    }
    if (!recorders.empty() && recorders.size() != controllers.size())
      throw InputError("controllers: give names (simulated) or results (replayed), not both");
    VideoOptions o = video_options(out, duration, width, height, fps, layout, camera, quiet);
    o.controllers = names;
    validate_video_options(*scene, o, recorders.empty());
    VideoResult r;
    {
      py::gil_scoped_release nogil;
      r = recorders.empty() ? render_video(*scene, o) : render_recordings(*scene, recorders, o);
    }
    return video_dict(r);
  }, py::arg("scene"), py::arg("controllers"), py::arg("out"), py::arg("duration"), py::arg("width"), py::arg("height"),
     py::arg("fps"), py::arg("layout"), py::arg("camera"), py::arg("quiet"));

  m.def("render_runs", [](const std::vector<std::string>& run_dirs, const std::string& out, const std::optional<double>& duration,
                          int width, int height, int fps, const std::string& layout, const std::string& camera, bool quiet) {
    const VideoOptions o = video_options(out, duration, width, height, fps, layout, camera, quiet);
    VideoResult r;
    {
      py::gil_scoped_release nogil;
      r = render_saved_runs(run_dirs, o);
    }
    return video_dict(r);
  }, py::arg("run_dirs"), py::arg("out"), py::arg("duration"), py::arg("width"), py::arg("height"), py::arg("fps"),
     py::arg("layout"), py::arg("camera"), py::arg("quiet"));
}

// Off-line training (armsim.train).
void bind_training(py::module_& m) {
  m.def("train", [](const ScenePtr& scene, const std::string& out, const std::string& csv_dir,
                    const std::optional<std::int64_t>& seed, const std::optional<int>& epochs, const std::string& excitation,
                    bool quiet) {
    TrainOptions o;
    o.out = out;
    o.csv_dir = csv_dir;
    o.seed = seed;
    o.epochs = epochs;
    o.excitation = excitation;
    o.quiet = quiet;
    o.option_prefix = "";
    TrainOutcome t;
    {
      py::gil_scoped_release nogil;
      t = train_and_write(*scene, o);
    }
    py::dict d = py::cast<py::dict>(py::module_::import("json").attr("loads")(t.table_json));
    d["weights_file"] = t.weights_file;
    d["csv_dir"] = t.csv_dir;
    d["table_text"] = t.table_text;
    return d;
  }, py::arg("scene"), py::arg("out"), py::arg("csv_dir"), py::arg("seed"), py::arg("epochs"), py::arg("excitation"),
     py::arg("quiet"));
}

// The step-by-step environment (armsim.Env).
void bind_env(py::module_& m) {
  py::class_<PyEnv>(m, "Env")
      .def(py::init<const ScenePtr&, double, const std::optional<double>&>(), py::arg("scene"), py::arg("sample_time"), py::arg("duration"))
      .def("reset", &PyEnv::reset, py::arg("seed") = py::none())
      .def("step", &PyEnv::step, py::arg("volts"))
      .def_property_readonly("time", &PyEnv::time)
      .def_property_readonly("observation_size", &PyEnv::observation_size)
      .def_property_readonly("action_size", &PyEnv::action_size)
      .def_property_readonly("voltage_limit", &PyEnv::voltage_limit);
}

}  // namespace
}  // namespace armsim

PYBIND11_MODULE(_armsim, m) {
  using namespace armsim;
  m.doc() = "armsim's core, bound with pybind11 (import armsim, not this module)";
  install_motor_callbacks();
  install_mujoco_handlers();
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  bind_registry(m);
  bind_scenes(m);
  bind_runs(m);
  bind_compare_and_league(m);
  bind_sweeps(m);
  bind_bench(m);
  bind_comparisons(m);
  bind_training(m);
  bind_env(m);
}
