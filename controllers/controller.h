// The one interface every controller implements. A controller is built from a ControllerSetup
// (its own nominal model, the task's path and its parameters from the scene), then asked for
// armature voltages at its own sample time from the measured state. It never sees the plant.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <armsim/config/config.h>
#include <armsim/arm/arm_kinematics.h>
#include <armsim/arm/motor.h>
#include <armsim/task/path.h>

struct mjModel_;
typedef struct mjModel_ mjModel;

namespace armsim {

struct MeasuredState {
  double time = 0;    // s
  Eigen::VectorXd q;     // joint angles (rad)
  Eigen::VectorXd qdot;  // joint speeds (rad/s)
};

struct ControllerSetup {
  std::string scene_file;        // for files named relative to the scene (e.g. network weights)
  std::string model_file;        // the arm's MJCF file (its default network weights lie beside it)
  std::string model_sha256;      // of model_file's bytes as read (hex): what weights trained on it record
  const mjModel* nominal_model;  // the controller's own copy; it may make its own mjData from it
  const Path* path;              // the task: reference at any time, present or future
  std::shared_ptr<const ArmKinematics> kinematics;  // end-effector kinematics and IK of the nominal arm
  std::vector<MotorParams> motors;
  // The scene's rest posture (rad, one per joint): where a redundant arm's free joints should stay.
  Eigen::VectorXd rest_q;
  double voltage_limit = 12.0;
  // The scene's limits, which bind every controller alike (rad/s, rad/s^2; 0: the scene states none).
  double joint_speed_limit = 0, joint_acceleration_limit = 0;
  // [controllers.NAME] of the scene. Read each key once, with its default and range
  // (params.number(NumberKey) ...); once the controller is built, armsim refuses every key it did
  // not read (a typo must not fall back to a default silently).
  TableReader params;
  // The scene's top-level `approach` ("limited" or "direct"): the default of the joint-space
  // controllers' own `approach` key (controllers/joint_space_task.h). Last, so that setups listed
  // in order without it stay valid.
  std::string approach = "direct";
};

// One per-sample diagnostic, declared once: its name (the time series' diag_NAME column), its unit
// ("rad", "N m", "1" for a pure number, "flag" for 0 or 1, "count"; written beside the time series
// and on the figures' axes; empty: unknown) and how to read its value after a sample.
struct Diagnostic {
  std::string name, unit;
  std::function<double()> value;
};
using Diagnostics = std::vector<Diagnostic>;
// Appends NAME1 .. NAMEn (n = `count`, one per joint), the i-th (from 0) reading value(i).
void add_per_joint(Diagnostics& list, const std::string& name, const std::string& unit, int count,
                   const std::function<double(int)>& value);
// A 0-or-1 diagnostic ("flag") read from `value`, a member of the controller.
Diagnostic flag_diagnostic(std::string name, const bool& value);
Diagnostic flag_diagnostic(std::string name, const bool&& value) = delete;  // it would outlive a temporary
// Every diagnostic's value, in order, into `values` (resized to list.size()).
void read_diagnostics(const Diagnostics& list, std::vector<double>& values);

// The sample time most controllers default to (1 kHz), with the range they accept.
constexpr NumberKey kMillisecondSampleTime{"sample_time_s", 0.001, Range::positive(10.0)};
// For a summary made from the defaults: a number in its shortest exact form ("12", "0.1"), as
// fmt's "{}" writes it (a plug-in need not link fmt), and a sample time as a rate (0.001 -> "1 kHz",
// 0.2 -> "5 Hz").
std::string number_text(double value);
std::string sample_rate_text(double sample_time_s);

class Controller {
 public:
  virtual ~Controller() = default;
  virtual double sample_time() const = 0;  // s; a multiple of the physics timestep
  // Armature voltages (V) to hold until the next sample.
  virtual Eigen::VectorXd compute(const MeasuredState& x) = 0;
  // Per-sample diagnostics (cost, solver status, ...) logged beside the time series: asked for
  // once, before the first sample; each value is read after every sample's compute(). The values
  // may refer to the controller, which outlives the list.
  virtual Diagnostics diagnostics() const { return {}; }
  // Figures a controller reports for a whole run from its per-sample diagnostics (`diagnostics[i]`
  // at `sample_times[i]`, in diagnostics() order), given the time the end-effector reached the
  // path (infinity if never); appended to summary.json's controller_metrics.
  virtual void summarise(const std::vector<double>& /*sample_times*/,
                         const std::vector<std::vector<double>>& /*diagnostics*/, double /*reach_time*/,
                         std::vector<std::pair<std::string, double>>& /*metrics*/) const {}
  // Wall-clock parts of the last sample (us), logged apart in timing.csv so that the time series
  // stays bit-identical across runs.
  virtual std::vector<std::string> timing_names() const { return {}; }
  virtual void timings(std::vector<double>& values) const { values.clear(); }
};

using ControllerFactory = std::function<std::unique_ptr<Controller>(const ControllerSetup&)>;

struct ControllerEntry {
  std::string name, summary;
  ControllerFactory make;
  std::string params_table;  // [controllers.X] it reads; empty: its own name
  std::string plugin;        // the shared library that registered it; empty: built in
};

// Every controller armsim knows: the built-in ones (controllers/registry.cc), then those
// registered since, in order. A deque, so that entries stay where they are as others arrive.
const std::deque<ControllerEntry>& controller_registry();
// Adds a controller under `name` (letters, digits, '_' and '-'; not taken); `params_table` is the
// [controllers.X] table it reads (empty: its own name). A plug-in calls it from its
// ARMSIM_PLUGIN function (controllers/plugin.h); call it before any run starts, never while runs
// look controllers up. Throws InputError for a malformed or taken name.
void register_controller(const std::string& name, const std::string& summary, ControllerFactory make,
                         const std::string& params_table = "");
// The entry of `name`, or of C for a variant "C@V" (V: letters, digits, '_' and '-'). Throws
// InputError listing the known names if there is none, or if the variant's name is malformed.
const ControllerEntry& find_controller(const std::string& name);

// A named variant of a controller, "C@V": controller C with the parameters of the scene's
// [controllers."C@V"] table merged key by key over those of C's own table, so that two parameter
// sets of one controller run side by side. `base` is C, `variant` V (empty for a plain name).
struct ControllerName {
  std::string base, variant;
};
ControllerName split_controller_name(const std::string& name);

}  // namespace armsim
