#include <armsim/scene/scene.h>

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <openssl/evp.h>

#include <armsim/core/data_dirs.h>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/scene/feasibility.h>
#include <armsim/arm/motor.h>
#include <armsim/core/units.h>

namespace armsim {
namespace fs = std::filesystem;
namespace {

constexpr double kDeg = kDegree;

// Every point of the path must be reachable (on the scene's elbow branch for the paper's arm,
// continuing from the rest posture along the path for others), away from singular poses and the
// joint stops: otherwise no controller can follow it and the comparison means nothing.
void check_reachable(const Scene& s, const TableReader& path_reader) {
  const ArmKinematics& k = *s.kinematics;
  Eigen::VectorXd seed = s.rest_q;
  for (const Eigen::Vector3d& p : sample_geometry(*s.path, 400)) {
    const auto q = k.inverse(p, seed);
    bool within_stops = true, regular = true;
    for (int j = 0; q && j < k.joints(); ++j)
      if (s.model->jnt_limited[j])
        within_stops = within_stops && (*q)[j] > s.model->jnt_range[2 * j] + 0.05 && (*q)[j] < s.model->jnt_range[2 * j + 1] - 0.05;
    if (q) regular = k.regular(*q);
    if (!q || !within_stops || !regular)
      path_reader.fail("kind", fmt::format("the path leaves the arm's workspace at ({:.3f}, {:.3f}, {:.3f}) m "
                                           "(out of reach, within 3 degrees of a singular pose or of a joint stop)",
                                           p.x(), p.y(), p.z()));
    seed = *q;
  }
}

// Physical ranges of events: a payload up to kMaxPayloadKg, joint torques up to kMaxDisturbanceNm
// (about ten times the 1:100 motors' stall torque at the joint).
constexpr double kMaxPayloadKg = 100.0, kMaxDisturbanceNm = 1000.0;

// An event's own keys; its [events.plant] table is read by read_event_plant once the events are in
// time order.
SceneEvent read_event(const TableReader& r, int joints) {
  SceneEvent e;
  e.time = r.number("time_s", Range::nonnegative(kMaxDurationS));
  if (r.has("payload_kg")) {
    e.sets_payload = true;
    e.payload_kg = r.number("payload_kg", Range::nonnegative(kMaxPayloadKg));
  }
  if (r.has("disturbance_nm")) {
    e.sets_disturbance = true;
    e.disturbance_nm = r.vector("disturbance_nm", joints);
    for (int i = 0; i < joints; ++i) require_between(r, "disturbance_nm", e.disturbance_nm[i], -kMaxDisturbanceNm, kMaxDisturbanceNm);
    e.disturbance_duration = r.number("duration_s", Range::positive(kMaxDurationS));
  } else if (r.has("duration_s")) {
    r.fail("duration_s", "only a disturbance_nm event has a duration");
  }
  r.ignore("plant");
  if (!e.sets_payload && !e.sets_disturbance && !r.has("plant"))
    r.fail("time_s", "an event needs payload_kg, disturbance_nm (with duration_s) or a [events.plant] table");
  r.reject_unknown_keys();
  return e;
}

// SHA-256 of `bytes`, 64 lowercase hex digits (OpenSSL).
std::string sha256_hex(const std::string& bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (!EVP_Digest(bytes.data(), bytes.size(), digest, &size, EVP_sha256(), nullptr))
    throw std::runtime_error("SHA-256 failed (OpenSSL EVP_Digest)");
  std::string hex;
  for (unsigned int i = 0; i < size; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

// The truth a set of parameter errors makes of the nominal arm.
std::shared_ptr<const mjModel> make_plant_model(const mjModel* nominal, const ParameterErrors& errors) {
  ModelPtr plant = copy_model(nominal);
  errors.apply(plant.get());
  return std::shared_ptr<const mjModel>(plant.release(), ModelDeleter());
}

}  // namespace

std::string resolve_model_path(const std::string& scene_path, const std::string& model) {
  const fs::path beside = (fs::path(scene_path).parent_path() / model).lexically_normal();
  std::error_code ec;
  if (fs::exists(beside, ec)) return beside.string();
  for (const fs::path& dir : data_dirs()) {
    const fs::path shipped = dir / "models" / fs::path(model).filename();
    if (fs::is_regular_file(shipped, ec)) return shipped.lexically_normal().string();
  }
  return beside.string();  // load_arm_model names it as missing
}

ParameterErrors read_parameter_errors(const TableReader& r, int joints, const ParameterErrors& defaults) {
  ParameterErrors e = defaults;
  for (const ParameterErrors::Field& f : ParameterErrors::fields()) {
    if (!r.has(f.key)) continue;
    Eigen::VectorXd& v = e.*f.values;
    v = r.vector(f.key, joints);
    for (int i = 0; i < joints; ++i) {
      if (f.min > 0 || f.zero_allowed) require_between(r, f.key, v[i], f.min, f.max);
      else require_positive(r, f.key, v[i], f.max);
    }
  }
  return e;
}

double check_duration(double seconds, const std::string& what) {
  if (!std::isfinite(seconds) || !(seconds > 0) || seconds > kMaxDurationS)
    throw InputError(fmt::format("{}: must be a finite number of seconds in (0, {}] (got {})", what, kMaxDurationS, seconds));
  return seconds;
}

double optional_duration(const std::optional<double>& seconds, const std::string& what) {
  return seconds ? check_duration(*seconds, what) : -1;
}

TableReader Scene::controller_params(const std::string& controller) const {
  const toml::table* all = document->get_as<toml::table>("controllers");
  const toml::table* mine = all ? all->get_as<toml::table>(controller) : nullptr;
  return TableReader(mine, file, "controllers." + controller);
}

namespace {

// load_scene's readers, one a part of the file, in the order their checks run (the first bad
// field is the one reported).

// name, description, paper_table and the arm: the model loaded, its hash and the file's.
void read_identity(const TableReader& r, const std::string& file_bytes, Scene& s) {
  s.name = r.string("name");
  s.description = r.string("description", "");
  s.paper_table = r.string("paper_table", "");
  if (!s.paper_table.empty() && s.paper_table != "rectangle" && s.paper_table != "circle")
    r.fail("paper_table", "must be \"rectangle\" or \"circle\" (the paper's two cases), or absent");
  const std::string model = r.string("model");
  check_path_text(model, fmt::format("{}: field 'model'", s.file));
  s.model_file = resolve_model_path(s.file, model);
  try {
    s.model = std::shared_ptr<const mjModel>(load_arm_model(s.model_file).release(), ModelDeleter());
  } catch (const InputError& e) {
    r.fail("model", e.what());
  }
  // Legal in MJCF but defeating the motor model (forcerange, servo damping) or the pictures.
  for (const std::string& w : arm_warnings(s.model.get())) s.warnings.push_back(fmt::format("{}: {}", s.model_file, w));
  s.file_sha256 = sha256_hex(file_bytes);
  s.model_sha256 = sha256_hex(read_whole_file(s.model_file));
}

// The run's length, the start and rest postures, the speed limit, the elbow branch and the
// kinematics it selects, and the log interval.
void read_start(const TableReader& r, Scene& s) {
  const int n = s.model->nu;  // one motor per joint (load_arm_model)
  s.duration = r.number("duration_s", Range::positive(kMaxDurationS));
  const Eigen::VectorXd q0_deg = r.vector("initial_q_deg", n);
  const Eigen::VectorXd qdot0_deg = r.vector("initial_qdot_deg_s", Eigen::VectorXd::Zero(n));
  const Eigen::VectorXd rest_deg = r.vector("rest_q_deg", q0_deg);
  for (int i = 0; i < n; ++i) {
    require_between(r, "initial_q_deg", q0_deg[i], -360.0, 360.0);
    require_between(r, "initial_qdot_deg_s", qdot0_deg[i], -360.0, 360.0);
  }
  if (rest_deg.size() != n) r.fail("rest_q_deg", fmt::format("must hold {} numbers, one per joint", n));
  for (int i = 0; i < n; ++i) require_between(r, "rest_q_deg", rest_deg[i], -360.0, 360.0);
  s.q0 = q0_deg * kDeg;
  s.qdot0 = qdot0_deg * kDeg;
  s.rest_q = rest_deg * kDeg;
  for (int j = 0; j < n; ++j)
    if (s.model->jnt_limited[j] && (s.q0[j] < s.model->jnt_range[2 * j] || s.q0[j] > s.model->jnt_range[2 * j + 1]))
      s.warnings.push_back(fmt::format("{}: field 'initial_q_deg': joint {} starts at {} deg, beyond its stops [{:.1f}, {:.1f}] deg",
                                       s.file, j + 1, q0_deg[j], s.model->jnt_range[2 * j] / kDeg,
                                       s.model->jnt_range[2 * j + 1] / kDeg));
  if (r.has("joint_speed_limit_deg_s"))
    s.joint_speed_limit = r.number("joint_speed_limit_deg_s", Range::positive(3600.0)) * kDeg;
  if (r.has("joint_acceleration_limit_deg_s2"))
    s.joint_acceleration_limit = r.number("joint_acceleration_limit_deg_s2", Range::positive(1e6)) * kDeg;
  s.approach = r.string("approach", s.joint_speed_limit > 0 ? "limited" : "direct");
  if (s.approach != "limited" && s.approach != "direct") r.fail("approach", "must be \"limited\" or \"direct\"");
  if (s.approach == "limited" && !(s.joint_speed_limit > 0))
    r.fail("approach", "\"limited\" needs joint_speed_limit_deg_s, which the scene does not state");
  const std::string elbow = r.string("elbow", "up");
  if (elbow != "up" && elbow != "down") r.fail("elbow", "must be \"up\" or \"down\"");
  IkSettings ik;
  ik.elbow = elbow == "up" ? ElbowBranch::kUp : ElbowBranch::kDown;
  ik.rest = s.rest_q;
  try {
    s.kinematics = make_arm_kinematics(s.model.get(), ik);
  } catch (const std::invalid_argument& e) {
    r.fail("model", fmt::format("{}: {}", s.model_file, e.what()));
  }
  if (r.has("elbow") && !s.kinematics->has_elbow_branches())
    r.fail("elbow", fmt::format("only the paper's arm (bodies 'waist', 'upper_arm', 'forearm' of arm3.xml's geometry) "
                                "has elbow branches; {} is another arm, whose inverse kinematics continues along "
                                "the path from rest_q_deg", s.model_file));
  s.log_interval = r.number("log_interval_s", 0.01, Range::positive(s.duration));
  const double dt = s.model->opt.timestep;
  if (std::abs(s.log_interval / dt - std::round(s.log_interval / dt)) > 1e-9)
    r.fail("log_interval_s", fmt::format("must be a multiple of the model timestep {} s", dt));
}

// Every motor must be limited to the same symmetric +-L (the paper's +-12 V): the controllers'
// bounds, the saturation metric and the feasibility check all use that one limit.
void read_voltage_limit(const TableReader& r, Scene& s) {
  const mjModel* m = s.model.get();
  s.voltage_limit = m->actuator_ctrlrange[1];
  for (int i = 0; i < m->nu; ++i)
    if (!m->actuator_ctrllimited[i] || !(s.voltage_limit > 0) || m->actuator_ctrlrange[2 * i] != -s.voltage_limit ||
        m->actuator_ctrlrange[2 * i + 1] != s.voltage_limit)
      r.fail("model", fmt::format("{}: every motor needs ctrllimited=\"true\" and the same symmetric ctrlrange "
                                  "(\"-L L\" volts); actuator '{}' does not", s.model_file,
                                  mj_id2name(m, mjOBJ_ACTUATOR, i) ? mj_id2name(m, mjOBJ_ACTUATOR, i) : std::to_string(i)));
}

// [metrics]: when the path counts as reached, and the settling time.
void read_metrics(const TableReader& m, Scene& s) {
  s.reach_tolerance = m.number("reach_tolerance_m", 0.002, Range::positive(1.0));
  s.reach_hold = m.number("reach_hold_s", 1.0, Range::nonnegative(s.duration));
  s.settle_time = m.number("settle_time_s", 5.0, Range::nonnegative(s.duration));
  m.reject_unknown_keys();
}

// The simulated truth may differ from the nominal model every controller gets ([plant]), and
// change during the run ([[events]] with a [events.plant], applied in time order over what is in
// force). The events end up sorted by time, each with the plant it leaves in force.
void read_plant_and_events(const TableReader& r, Scene& s) {
  const int n = s.model->nu;
  if (auto p = r.optional_table("plant")) {
    s.plant_errors = read_parameter_errors(*p, n);
    p->reject_unknown_keys();
  }
  s.plant_model = make_plant_model(s.model.get(), s.plant_errors);
  const std::vector<TableReader> event_tables = r.array_of_tables("events");
  std::vector<size_t> order(event_tables.size());
  for (size_t i = 0; i < order.size(); ++i) {
    order[i] = i;
    s.events.push_back(read_event(event_tables[i], n));
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return s.events[a].time < s.events[b].time; });
  std::vector<SceneEvent> sorted;
  ParameterErrors in_force = s.plant_errors;
  for (size_t i : order) {
    sorted.push_back(s.events[i]);
    if (auto p = event_tables[i].optional_table("plant")) {
      if (p->keys().empty()) event_tables[i].fail("plant", "needs at least one parameter factor (e.g. ra_scale)");
      in_force = read_parameter_errors(*p, n, in_force);
      p->reject_unknown_keys();
      sorted.back().plant_errors = in_force;
      sorted.back().plant_model = make_plant_model(s.model.get(), in_force);
    }
  }
  s.events = std::move(sorted);
  for (const SceneEvent& e : s.events)
    if (e.time > s.duration)
      s.warnings.push_back(fmt::format("{}: an event at t = {} s comes after the end of the run ({} s) and never happens",
                                       s.file, e.time, s.duration));
}

// Shared libraries registering controllers (loaded by the simulation layer before the
// [controllers.X] tables are checked): relative to the scene file, kept absolute.
void read_plugins(const TableReader& r, Scene& s) {
  const std::vector<std::string> plugins = r.strings("plugins", {});
  for (size_t i = 0; i < plugins.size(); ++i) {
    const std::string field = fmt::format("plugins[{}]", i);
    check_path_text(plugins[i], fmt::format("{}: field '{}'", s.file, field));
    const fs::path file = fs::absolute(fs::path(s.file).parent_path() / plugins[i]).lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
      r.fail("plugins", fmt::format("{}: no such file ({} relative to the scene file)", file.string(), field));
    s.plugins.push_back(file.string());
  }
}

// A warning for each phase of the plant (payload, parameter events) in which the path needs more
// voltage or joint speed than the scene allows.
void warn_infeasible_phases(Scene& s) {
  for (const PlantPhase& phase : plant_phases(s)) {
    const FeasibilityReport f = path_feasibility(s, phase);
    if (!f.within_voltage(s.voltage_limit))
      s.warnings.push_back(fmt::format("{}: from t = {} s ({}) the path needs up to {:.2f} V (limit {} V): no controller "
                                       "can follow all of it (see `armsim check`)",
                                       s.file, phase.start, phase.cause, f.max_abs_voltage.maxCoeff(), s.voltage_limit));
    if (!f.within_speed(s.joint_speed_limit))
      s.warnings.push_back(fmt::format("{}: from t = {} s ({}) the path needs joint speeds up to {:.1f} deg/s (field "
                                       "'joint_speed_limit_deg_s': {:.1f} deg/s)",
                                       s.file, phase.start, phase.cause, to_degrees(f.max_abs_joint_speed.maxCoeff()),
                                       to_degrees(s.joint_speed_limit)));
  }
}

}  // namespace

Scene load_scene(const std::string& scene_path, const std::vector<std::string>& overrides) {
  std::string file_bytes;
  auto doc = std::make_shared<toml::table>(parse_toml_file(scene_path, &file_bytes));
  for (const std::string& o : overrides) apply_override(*doc, o, "--set");
  TableReader r(doc.get(), scene_path, "");
  auto parameters = std::make_shared<ParameterLog>();
  r.record_into(parameters);
  Scene s;
  s.file = scene_path;
  s.document = doc;
  s.overrides = overrides;
  read_identity(r, file_bytes, s);
  read_start(r, s);
  read_voltage_limit(r, s);
  const TableReader path_reader = r.table("path");
  s.path = read_path(path_reader);
  check_reachable(s, path_reader);
  if (auto t = r.optional_table("sensors")) s.sensors = read_sensor_settings(*t, s.model.get());
  if (auto m = r.optional_table("metrics")) read_metrics(*m, s);
  read_plant_and_events(r, s);
  read_plugins(r, s);
  r.ignore("training");  // read by `armsim train` (src/training/training_data.cc)
  // Each [controllers.X] must be a table; its name and keys are checked by the controllers
  // (check_scene_controllers, in the simulation layer that knows them).
  if (auto c = r.optional_table("controllers"))
    for (const std::string& k : c->keys()) c->table(k);
  r.reject_unknown_keys();
  s.parameters = *parameters;
  warn_infeasible_phases(s);
  return s;
}

static std::vector<fs::path> scene_dirs() {
  std::vector<fs::path> dirs;
  for (const fs::path& d : data_dirs()) dirs.push_back(d == "." ? fs::path("models/scenes") : d / "models/scenes");
  return dirs;
}

std::string resolve_scene_path(const std::string& name_or_path) {
  if (fs::is_regular_file(name_or_path)) return name_or_path;
  for (const fs::path& dir : scene_dirs()) {
    const fs::path candidate = dir / (name_or_path + ".toml");
    if (fs::is_regular_file(candidate)) return candidate.string();
  }
  std::vector<std::string> names;
  for (const std::string& file : list_scene_files()) names.push_back(fs::path(file).stem().string());
  throw InputError(name_or_path + ": no such scene file (nor a scene of that name in models/scenes/)" +
                   did_you_mean(name_or_path, names));
}

std::vector<std::string> list_scene_files() {
  std::vector<std::string> out;
  for (const fs::path& dir : scene_dirs()) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.path().extension() == ".toml") out.push_back(entry.path().string());
    if (!out.empty()) break;
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace armsim
