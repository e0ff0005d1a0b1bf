// A scene: everything a run needs that is not a controller's own code, read from a TOML file in
// models/scenes/ (the model file, the path, the start state, events, metric settings and each
// controller's parameters). New scenes need no recompilation.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <armsim/config/config.h>
#include <armsim/arm/arm_kinematics.h>
#include <armsim/arm/model.h>
#include <armsim/scene/sensors.h>
#include <armsim/task/path.h>

namespace armsim {

// Something that happens to the plant at a time: a payload mass change (0: removed), a joint
// disturbance torque held for a duration, or a change of the plant's parameters (a motor warming
// up). Controllers are never told.
struct SceneEvent {
  double time = 0;
  bool sets_payload = false;
  double payload_kg = 0;
  bool sets_disturbance = false;
  Eigen::VectorXd disturbance_nm;  // N m, one per joint
  double disturbance_duration = 0;
  // [events.plant]: the keys it sets replace those of [plant] (and of earlier events) from now
  // on; `plant_errors` is the whole set then in force and `plant_model` the truth it makes
  // (the payload aside). Null when the event leaves the parameters alone.
  ParameterErrors plant_errors;
  std::shared_ptr<const mjModel> plant_model;
};

struct Scene {
  std::string name, description;
  // The case of the paper's table 5 this scene reproduces ("rectangle", "circle"; empty: none):
  // `compare` prints the paper's figures beside the measured ones.
  std::string paper_table;
  std::string file;        // the scene file as given
  std::string model_file;  // resolved relative to the scene file
  std::string file_sha256, model_sha256;  // of the two files' bytes as read (hex), for summary.json
  std::shared_ptr<const mjModel> model;          // nominal arm, as in the file
  std::shared_ptr<const mjModel> plant_model;    // the simulated truth (nominal with [plant] errors)
  ParameterErrors plant_errors;                  // [plant]'s factors (empty fields: 1)
  // The arm's rated joint speed (rad/s), which `armsim check` holds the path's joint speeds to;
  // 0: not stated. Every controller gets it (ControllerSetup) and every run is judged by it.
  double joint_speed_limit = 0;
  // The arm's joint acceleration limit (rad/s^2, joint_acceleration_limit_deg_s2); 0: not stated.
  double joint_acceleration_limit = 0;
  // `approach`: how the joint-space controllers begin, "limited" (the time-optimal approach under
  // the limits, the default when the scene states a speed limit) or "direct" (the path's joint
  // reference from t = 0, the default otherwise); a controller's table may override it.
  std::string approach = "direct";
  std::shared_ptr<const ArmKinematics> kinematics;  // end-effector kinematics and IK of the arm
  std::shared_ptr<const Path> path;
  double duration = 0;
  Eigen::VectorXd q0, qdot0;  // start state (rad, rad/s), one per joint
  Eigen::VectorXd rest_q;  // rest posture (rad): IK's first seed and a redundant arm's null-space target
  double log_interval = 0.01;
  double reach_tolerance = 0.002;  // distance to the path that counts as on it (m)
  double reach_hold = 1.0;         // ... and must hold for this long (s)
  double settle_time = 5.0;        // the after-settling error figures start here (s)
  double voltage_limit = 12.0;
  std::vector<SceneEvent> events;  // sorted by time
  SensorSettings sensors;          // [sensors]: what the controllers measure; ideal unless given
  // Legal but suspicious (an event after the end, an infeasible path, a start beyond the stops):
  // printed on stderr and recorded in summary.json; the run still goes ahead.
  std::vector<std::string> warnings;
  // `plugins`: shared libraries registering controllers (absolute paths; controllers/plugin.h).
  std::vector<std::string> plugins;
  // Raw [controllers.NAME] tables; each controller reads and checks its own.
  std::shared_ptr<const toml::table> document;
  std::vector<std::string> overrides;  // --set assignments applied to the file, in order
  // Every scene value as used (the file's, --set's or the default), by dotted key; the
  // controllers' own tables are logged by the runs that read them (RunResult::parameters).
  ParameterLog parameters;
  TableReader controller_params(const std::string& controller) const;
};

// Longest run armsim accepts (s of simulated time): bounds memory (the series is kept in RAM).
constexpr double kMaxDurationS = 3600.0;
// Checks a simulated duration (the scene's, or one given on the command line as `what`, e.g.
// "--duration"): finite, > 0, at most kMaxDurationS. Throws InputError naming `what`.
double check_duration(double seconds, const std::string& what);
// A duration that may be absent: check_duration of it if given, else -1 (the scene's).
double optional_duration(const std::optional<double>& seconds, const std::string& what);

// [plant]-style parameter errors: each key of ParameterErrors::fields() the table has, n factors in
// the field's range; the others keep their value in `defaults`.
ParameterErrors read_parameter_errors(const TableReader& r, int joints, const ParameterErrors& defaults = {});

// The arm a scene's `model` names: relative to the scene file, else (a scene copied elsewhere that
// names a shipped arm, e.g. "../arm3.xml") the file of that name in a data directory's models/.
std::string resolve_model_path(const std::string& scene_path, const std::string& model);

// Loads and validates a scene file; every problem is an InputError naming the file and field.
// `overrides`: KEY=VALUE assignments applied to the file's document before it is read (the
// commands' --set; see apply_override), recorded in Scene::overrides.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// The scene file for a name ("rectangle") or a path; searches models/scenes/ beside the binary's
// source tree and the install prefix. Returns the argument when it names an existing file.
std::string resolve_scene_path(const std::string& name_or_path);
std::vector<std::string> list_scene_files();

}  // namespace armsim
