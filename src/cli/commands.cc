#include "commands.h"

#include <fmt/format.h>

#include <functional>
#include <map>
#include <sstream>

#include "comparison.h"
#include "controller.h"
#include "errors.h"
#include "feasibility.h"
#include "outputs.h"
#include "plots.h"
#include "scene.h"
#include "simulation.h"

namespace armsim {
namespace {

struct Options {
  std::string scene, controller = "ctc", controllers = "ctc", out;
  double duration = -1;
  bool quiet = false, no_figures = false;
} opt;

std::function<void(double)> progress_printer(const std::string& label, bool quiet) {
  if (quiet) return nullptr;
  return [label, last = -1](double f) mutable {
    const int pct = static_cast<int>(f * 100);
    if (pct / 10 == last / 10 && pct != 100) return;
    last = pct;
    fmt::print(stderr, "\r  {:<28} {:3d}%", label, pct);
    if (pct >= 100) fmt::print(stderr, "\n");
  };
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  if (out.empty()) throw InputError("--controllers: give at least one controller name");
  return out;
}

int command_list() {
  fmt::print("Scenes:\n");
  for (const std::string& f : list_scene_files()) {
    try {
      const Scene s = load_scene(f);
      fmt::print("  {:<12} {}  ({})\n", s.name, s.description, f);
    } catch (const InputError& e) {
      fmt::print("  {:<12} INVALID: {}\n", f, e.what());
    }
  }
  fmt::print("Controllers:\n");
  for (const ControllerEntry& e : controller_registry()) fmt::print("  {:<12} {}\n", e.name, e.summary);
  return 0;
}

int command_check() {
  const Scene scene = load_scene(resolve_scene_path(opt.scene));
  fmt::print("{}: {} (model {})\n", scene.file, scene.description, scene.model_file);
  fmt::print("  path: {} of {:.3f} m at {:.3f} m/s ({:.1f} s per lap); duration {} s\n", scene.path->kind(),
             scene.path->length(), scene.path->speed(), scene.path->length() / scene.path->speed(), scene.duration);
  bool ok = true;
  for (double payload : scene_payloads(scene)) {
    const FeasibilityReport f = path_feasibility(scene, payload);
    const bool feasible = f.feasible(scene.voltage_limit);
    ok = ok && feasible;
    fmt::print("  payload {:4.1f} kg: voltages needed on the path |v| <= [{:.2f}, {:.2f}, {:.2f}] V (limit {} V), "
               "joint speeds <= [{:.1f}, {:.1f}, {:.1f}] deg/s: {}\n",
               payload, f.max_abs_voltage[0], f.max_abs_voltage[1], f.max_abs_voltage[2], scene.voltage_limit,
               f.max_abs_joint_speed[0] * 180 / M_PI, f.max_abs_joint_speed[1] * 180 / M_PI,
               f.max_abs_joint_speed[2] * 180 / M_PI, feasible ? "feasible" : "INFEASIBLE");
  }
  return ok ? 0 : 1;
}

int command_run() {
  const Scene scene = load_scene(resolve_scene_path(opt.scene));
  find_controller(opt.controller);
  ensure_directory(opt.out);
  RunOptions ro;
  ro.duration = opt.duration;
  ro.progress = progress_printer(scene.name + " / " + opt.controller, opt.quiet);
  const RunResult r = run_scene(scene, opt.controller, ro);
  write_run(r, opt.out);
  fmt::print("{}\n", one_line_summary(r));
  return 0;
}

int command_compare() {
  const Scene scene = load_scene(resolve_scene_path(opt.scene));
  const std::vector<std::string> names = split_list(opt.controllers);
  for (const std::string& n : names) find_controller(n);
  ensure_directory(opt.out);
  std::vector<RunResult> runs;
  for (const std::string& n : names) {
    RunOptions ro;
    ro.duration = opt.duration;
    ro.progress = progress_printer(scene.name + " / " + n, opt.quiet);
    runs.push_back(run_scene(scene, n, ro));
    write_run(runs.back(), opt.out + "/" + n);
  }
  const std::string table = comparison_table_markdown(scene, runs);
  write_text_file(opt.out + "/comparison.md", table);
  write_text_file(opt.out + "/comparison.json", comparison_json(scene, runs).dump(2) + "\n");
  fmt::print("{}", table);
  if (!opt.no_figures) {
    std::vector<std::string> dirs;
    for (const std::string& n : names) dirs.push_back(opt.out + "/" + n);
    const PlotResult plots = plot_runs(dirs, opt.out + "/figures");
    fmt::print("\n{} figures in {}/figures (gnuplot script: {})\n", plots.figures.size(), opt.out, plots.script);
  }
  return 0;
}

}  // namespace

void add_run_commands(CLI::App& app, CommandActions& actions) {
  CLI::App* list = app.add_subcommand("list", "List the scenes found and the controllers registered");
  actions[list] = command_list;

  CLI::App* check = app.add_subcommand("check", "Validate a scene and check that the motors can follow its path (payload included)");
  check->add_option("scene", opt.scene, "Scene file or name")->required();
  actions[check] = command_check;

  CLI::App* run = app.add_subcommand("run", "Run one controller on one scene; writes timeseries.csv, timing.csv, summary.json");
  run->add_option("scene", opt.scene, "Scene file or name (e.g. rectangle)")->required();
  run->add_option("--controller,-c", opt.controller, "Controller name (see `armsim list`)")->capture_default_str();
  run->add_option("--out,-o", opt.out, "Output directory")->required();
  run->add_option("--duration", opt.duration, "Simulated seconds (default: the scene's)")->check(CLI::PositiveNumber);
  run->add_flag("--quiet,-q", opt.quiet, "No progress on stderr");
  actions[run] = command_run;

  CLI::App* compare = app.add_subcommand("compare", "Run several controllers on the same scene and print the paper's table 5");
  compare->add_option("scene", opt.scene, "Scene file or name")->required();
  compare->add_option("--controllers", opt.controllers, "Comma-separated controller names")->capture_default_str();
  compare->add_option("--out,-o", opt.out, "Output directory (one sub-directory per controller)")->required();
  compare->add_option("--duration", opt.duration, "Simulated seconds (default: the scene's)")->check(CLI::PositiveNumber);
  compare->add_flag("--quiet,-q", opt.quiet, "No progress on stderr");
  compare->add_flag("--no-figures", opt.no_figures, "Do not draw the paper's figures (needs gnuplot)");
  actions[compare] = command_compare;
}

static CommandActions actions;

void register_commands(CLI::App& app) {
  add_run_commands(app, actions);
  add_render_commands(app, actions);
  add_train_commands(app, actions);
}

int run_selected_command(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands()) {
    auto it = actions.find(sub);
    if (it != actions.end()) return it->second();
  }
  return 2;
}

}  // namespace armsim
