#include "commands.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <optional>
#include <map>
#include <sstream>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/plugin.h>
#include <armsim/core/errors.h>
#include <armsim/experiment/compare.h>
#include <armsim/import/arm_import.h>
#include <armsim/scene/feasibility.h>
#include <armsim/report/outputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/core/units.h>
#include <armsim/core/progress.h>

namespace armsim {
namespace {

// The words of one command line; each subcommand has its own (bound by add_run_commands).
struct CheckCli {
  std::string scene;
  std::vector<std::string> overrides;
};

struct RunCli {
  std::string scene, controller = "ctc", out;
  std::vector<std::string> overrides;
  std::optional<double> duration;
  bool quiet = false;
};

struct CompareCli {
  std::string scene, controllers = "ctc";
  std::vector<std::string> overrides;
  CompareOptions options;
  bool no_figures = false;
};

int command_list() {
  // One broken scene must not hide the others: whatever loading it throws, it is listed as
  // INVALID and the exit status is 1 (0 when every scene loads).
  int status = 0;
  fmt::print("Scenes:\n");
  for (const std::string& f : list_scene_files()) {
    try {
      const Scene unchecked = load_scene(f);
      std::vector<std::string> blocked;
      for (const std::string& p : unchecked.plugins)
        if (!plugin_loaded(p) && !scene_plugins_allowed()) blocked.push_back(p);
      if (!blocked.empty()) {  // its controllers cannot be checked without running the library
        fmt::print("  {:<15} {}  ({}, {} joints; plug-ins not loaded: {}; --allow-scene-plugins loads them)\n",
                   unchecked.name, unchecked.description, f, unchecked.model->nu, join_names(blocked));
        continue;
      }
      const Scene s = load_validated_scene(f);
      fmt::print("  {:<15} {}  ({}, {} joints)\n", s.name, s.description, f, s.model->nu);
    } catch (const std::exception& e) {
      fmt::print("  {:<15} INVALID: {}\n", f, e.what());
      status = 1;
    }
  }
  fmt::print("Controllers:\n");
  for (const ControllerEntry& e : controller_registry())
    fmt::print("  {:<15} {}{}\n", e.name, e.summary, e.plugin.empty() ? "" : fmt::format(" (plug-in {})", e.plugin));
  return status;
}

int command_check(const CheckCli& c) {
  if (is_arm_file(c.scene)) {
    if (!c.overrides.empty()) throw InputError("--set: applies to scenes, not to an arm file (" + c.scene + ")");
    return command_check_arm(c.scene);
  }
  const Scene scene = load_checked_scene(c.scene, true, c.overrides);
  fmt::print("{}: {} (model {})\n", scene.file, scene.description, scene.model_file);
  if (const toml::table* tables = scene.document->get_as<toml::table>("controllers"))
    for (const auto& [table, value] : *tables)
      fmt::print("  [controllers.{}]: checked by building its controller\n", table.str());
  const Path& path = *scene.path;
  fmt::print("  path: {} of {:.3f} m at {:.3f} m/s ({:.1f} s {}); duration {} s\n", path.kind(), path.length(),
             path.speed(), path.length() / path.speed(), path.closed() ? "per lap" : "end to end", scene.duration);
  const std::string speed_limit =
      scene.joint_speed_limit > 0 ? fmt::format("limit {:.1f} deg/s", to_degrees(scene.joint_speed_limit)) : "no limit stated";
  bool ok = true;
  // One verdict per stretch of the run in which the plant stays the same (the start, each event).
  for (const PlantPhase& phase : plant_phases(scene)) {
    const FeasibilityReport f = path_feasibility(scene, phase);
    const bool volts_ok = f.within_voltage(scene.voltage_limit), speed_ok = f.within_speed(scene.joint_speed_limit);
    ok = ok && volts_ok && speed_ok;
    std::vector<std::string> volts, speeds;
    for (Eigen::Index i = 0; i < f.max_abs_voltage.size(); ++i) {
      volts.push_back(fmt::format("{:.2f}", f.max_abs_voltage[i]));
      speeds.push_back(fmt::format("{:.1f}", to_degrees(f.max_abs_joint_speed[i])));
    }
    const std::string carrying = phase.cause.find("payload") == std::string::npos ? fmt::format(" (payload {} kg)", phase.payload_kg) : "";
    fmt::print("  {:.2f}-{:.2f} s, {}{}: voltages |v| <= [{}] V (limit {} V){}, joint speeds <= [{}] deg/s "
               "({}){}: {}\n",
               phase.start, phase.end, phase.cause, carrying, fmt::join(volts, ", "), scene.voltage_limit,
               volts_ok ? "" : " EXCEEDED", fmt::join(speeds, ", "), speed_limit, speed_ok ? "" : " EXCEEDED",
               volts_ok && speed_ok ? "feasible" : "INFEASIBLE");
  }
  fmt::print("  warnings: {}\n", scene.warnings.size());
  return ok ? 0 : 1;
}

int command_run(const RunCli& c) {
  const Scene scene = load_checked_scene(c.scene, true, c.overrides);
  RunOptions ro;
  ro.duration = checked_duration(c.duration);
  SceneStepper stepper(scene, c.controller);  // reads its table and weights before any output exists
  Staged out(c.out, Staged::Kind::kDirectory);
  ro.progress = progress_printer(scene.name + " / " + c.controller, c.quiet);
  const RunResult r = run_scene(stepper, scene, ro);
  write_run(r, out.path());
  out.commit("armsim run", !r.complete);
  if (!r.complete) return incomplete_exit(r, c.out);
  fmt::print("{}\n", one_line_summary(r));
  return 0;
}

int command_compare(CompareCli& c) {
  const Scene scene = load_checked_scene(c.scene, true, c.overrides);
  CompareOptions& o = c.options;
  o.figures = !c.no_figures;
  const CompareResult r = run_compare(scene, build_controllers(scene, controller_list(c.controllers)), o);
  if (!r.complete()) return incomplete_exit(r.runs.back(), o.out);
  const std::string figures =
      c.no_figures ? "" : fmt::format("\n{} figures in {}/figures (gnuplot script: plots.gp)\n", r.figures, o.out);
  fmt::print("{}{}{}Report: {}/report.html\n", r.table, figures, r.video.empty() ? "" : fmt::format("Video: {}\n", r.video), o.out);
  return 0;
}

}  // namespace

std::vector<std::string> controller_list(const std::string& s) {
  std::vector<std::string> names;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) names.push_back(item);
  return checked_controller_names(names, "--controllers");
}

int incomplete_exit(const RunResult& r, const std::string& where) {
  fmt::print(stderr, "armsim: {}: {}; outputs so far in {} (marked INCOMPLETE)\n",
             r.stop_signal ? "stopped" : "run-time failure", r.incomplete_reason, where);
  return r.stop_signal ? 128 + r.stop_signal : 1;
}

CLI::Option* add_set_option(CLI::App* command, std::vector<std::string>& overrides) {
  return command->add_option("--set", overrides,
                             "KEY=VALUE: change a scene key before the scene is read (dotted TOML keys, e.g. "
                             "--set controllers.ctc.kp=20 --set 'plant.ra_scale=[1.2, 1.0, 1.0]'); repeatable, "
                             "checked as strictly as the file")
      ->type_name("KEY=VALUE")
      ->expected(1)  // one assignment per --set, so that positionals after it stay positionals
      ->allow_extra_args(false)
      ->take_all();
  static bool allow = false;  // read by load_plugin_arguments before parsing
  command->add_flag("--allow-scene-plugins", allow,
                    "Load the shared libraries the scene's (or sweep's) `plugins` names: native code, never run "
                    "without this or --plugin naming the same file");
}

// --duration if given (finite, in range), else -1: the scene's.
CLI::Option* add_duration_option(CLI::App* command, std::optional<double>& seconds) {
  return command->add_option("--duration", seconds, "Simulated seconds (default: the scene's)")
      ->check(CLI::Validator([](const std::string& text) { return text.empty() ? std::string("needs a number of seconds") : std::string(); },
                             "SECONDS"));
}

double checked_duration(const std::optional<double>& seconds) { return optional_duration(seconds, "--duration"); }

void add_run_commands(CLI::App& app, CommandActions& actions) {
  CLI::App* list = app.add_subcommand("list", "List the scenes found and the controllers registered");
  add_plugin_option(list);
  actions[list] = command_list;

  auto kc = std::make_shared<CheckCli>();
  CLI::App* check = app.add_subcommand("check", "Validate a scene and check that the motors can follow its path (payload included); "
                                         "or an arm file (.xml, .urdf) alone against armsim's contract");
  check->add_option("scene", kc->scene, "Scene file or name, or an arm file")->required();
  add_set_option(check, kc->overrides);
  add_plugin_option(check);
  actions[check] = [kc] { return command_check(*kc); };

  auto rc = std::make_shared<RunCli>();
  CLI::App* run = app.add_subcommand("run", "Run one controller on one scene; writes timeseries.csv, timing.csv, summary.json");
  run->add_option("scene", rc->scene, "Scene file or name (e.g. rectangle)")->required();
  run->add_option("--controller,-c", rc->controller, "Controller name (see `armsim list`)")->capture_default_str();
  run->add_option("--out,-o", rc->out, "Output directory")->required();
  add_duration_option(run, rc->duration);
  add_set_option(run, rc->overrides);
  run->add_flag("--quiet,-q", rc->quiet, "No progress on stderr");
  add_plugin_option(run);
  actions[run] = [rc] { return command_run(*rc); };

  auto cc = std::make_shared<CompareCli>();
  CompareOptions& co = cc->options;
  CLI::App* compare = app.add_subcommand("compare", "Run several controllers on the same scene and print the paper's table 5");
  compare->add_option("scene", cc->scene, "Scene file or name")->required();
  compare->add_option("--controllers", cc->controllers, "Comma-separated controller names")->capture_default_str();
  compare->add_option("--out,-o", co.out, "Output directory (one sub-directory per controller)")->required();
  add_duration_option(compare, co.duration);
  add_set_option(compare, cc->overrides);
  compare->add_flag("--quiet,-q", co.quiet, "No progress on stderr");
  compare->add_flag("--no-figures", cc->no_figures, "Do not draw the paper's figures (needs gnuplot)");
  compare->add_option("--baseline", co.baseline,
                      "Controller the others are divided by in the table's ratio columns (default: the first over "
                      "the second)");
  CLI::Option* video = compare->add_flag("--video", co.video,
                                         "Also render OUT/video.mp4 from the runs (no second simulation; needs ffmpeg) "
                                         "and embed it in report.html");
  compare->add_option("--video-layout", co.video_layout, "With --video: side-by-side (a panel each) or overlay")
      ->check(CLI::IsMember({"side-by-side", "overlay"}))
      ->capture_default_str()
      ->needs(video);
  add_plugin_option(compare);
  actions[compare] = [cc] { return command_compare(*cc); };
}

void add_plugin_option(CLI::App* command) {
  static std::vector<std::string> ignored;  // read by load_plugin_arguments before parsing
  command->add_option("--plugin", ignored,
                      "Shared library registering controllers (an ARMSIM_PLUGIN; examples/cpp/); repeatable")
      ->type_name("LIB")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  static bool allow = false;  // read by load_plugin_arguments before parsing
  command->add_flag("--allow-scene-plugins", allow,
                    "Load the shared libraries the scene's (or sweep's) `plugins` names: native code, never run "
                    "without this or --plugin naming the same file");
}

void load_plugin_arguments(int argc, char** argv) {
  const std::string flag = "--plugin";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;
    if (word == "--allow-scene-plugins") allow_scene_plugins(true);
    if (word == flag) {
      if (i + 1 >= argc) throw InputError("--plugin: needs the path of a shared library");
      load_plugin(argv[++i]);
    } else if (word.rfind(flag + "=", 0) == 0) {
      load_plugin(word.substr(flag.size() + 1));
    }
  }
}

static CommandActions actions;

void register_commands(CLI::App& app) {
  add_run_commands(app, actions);
  add_render_commands(app, actions);
  add_train_commands(app, actions);
  add_league_commands(app, actions);
  add_sweep_commands(app, actions);
  add_bench_commands(app, actions);
  add_arm_commands(app, actions);
}

int run_selected_command(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands()) {
    auto it = actions.find(sub);
    if (it != actions.end()) return it->second();
  }
  return 2;
}

}  // namespace armsim
