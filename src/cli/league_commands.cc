// armsim league: every controller on every scene, run in parallel (one plant and one controller,
// each with its own mjData, per run), ranked per metric. The numbers do not depend on --jobs:
// each run is the same run `armsim run` makes.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <set>

#include "commands.h"
#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/parallel.h>
#include <armsim/core/staging.h>
#include <armsim/report/league.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>

namespace armsim {
namespace {

struct LeagueOptions {
  std::vector<std::string> scenes, overrides;
  std::string controllers, out;
  std::optional<double> duration;
  int jobs = 0;
  bool with_shipped = false, quiet = false, no_figures = false;
} lo;

// Every registered controller but the open-loop benchmark baseline, which never tracks the path
// (it would only win the effort and speed columns by doing nothing).
std::string all_controllers() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : controller_registry())
    if (e.name != "constant") names.push_back(e.name);
  return fmt::format("{}", fmt::join(names, ","));
}

// The scenes to run: those given, else every shipped one; --with-shipped adds the shipped ones.
// Each loaded and checked (controllers included) before anything is written.
std::vector<std::unique_ptr<Scene>> league_scenes() {
  std::vector<std::string> names = lo.scenes;
  if (names.empty() || lo.with_shipped)
    for (const std::string& f : list_scene_files()) names.push_back(f);
  std::vector<std::unique_ptr<Scene>> scenes;
  std::set<std::string> files, stems;
  for (const std::string& n : names) {
    const std::string file = std::filesystem::weakly_canonical(resolve_scene_path(n)).string();
    if (!files.insert(file).second) continue;  // a shipped scene also given by name
    scenes.push_back(std::make_unique<Scene>(load_checked_scene(n, true, lo.overrides)));
    // Each scene's runs go to OUT/<scene name>/: two scenes of one name would overwrite.
    if (!stems.insert(scenes.back()->name).second)
      throw InputError(fmt::format("{}: another scene of the league is also named '{}' (field 'name')", n,
                                   scenes.back()->name));
  }
  return scenes;
}

int command_league() {
  const std::vector<std::unique_ptr<Scene>> scenes = league_scenes();
  League league;
  league.controllers = controller_list(lo.controllers.empty() ? all_controllers() : lo.controllers);
  const double duration = checked_duration(lo.duration);
  const size_t jobs = pool_size(lo.jobs);
  // Every controller built on every scene (its table, its files, its sample time) before any output.
  std::vector<std::unique_ptr<SceneStepper>> steppers;
  for (const std::unique_ptr<Scene>& s : scenes) {
    league.scenes.push_back({s->name, s->description, s->file});
    for (const std::string& c : league.controllers) steppers.push_back(std::make_unique<SceneStepper>(*s, c));
  }
  const std::string gnuplot = lo.no_figures ? "" : find_plot_program();
  Staged out(lo.out, Staged::Kind::kDirectory);

  const size_t total = steppers.size(), per_scene = league.controllers.size();
  league.runs.resize(total);
  BatchProgress progress(total, "league", lo.quiet);
  const size_t claimed = parallel_for(total, jobs, [&](size_t i) {
    const Scene& scene = *scenes[i / per_scene];
    RunOptions ro;
    ro.duration = duration;
    RunResult r = run_scene(*steppers[i], scene, ro);
    steppers[i].reset();
    write_run(r, fmt::format("{}/{}/{}", out.path(), scene.name, league.controllers[i % per_scene]));
    // The league keeps the figures, not the series (they are on disk).
    r.series = TimeSeries{};
    r.sample_diagnostics = {};
    r.sample_times = r.compute_us = r.timing_values = {};
    progress.done(one_line_summary(r) + (r.complete ? "" : " INCOMPLETE: " + r.incomplete_reason));
    league.runs[i] = std::move(r);
  });
  if (const int sig = interrupt_signal()) {
    // Interrupted: the runs finished so far stay, no league table from a partial league.
    std::string why = fmt::format("stopped by {} after {} of {} runs\n", signal_name(sig), claimed, total);
    write_file(out.path() + "/" + kIncompleteName, why);
    out.commit("armsim league", true);
    fmt::print(stderr, "armsim: stopped: {}; runs so far in {} (marked INCOMPLETE)\n", why, lo.out);
    return 128 + sig;
  }
  const std::string table = league_markdown(league);
  write_file(out.path() + "/league.md", table);
  write_file(out.path() + "/league.json", league_json(league).dump(2) + "\n");
  std::string figures;
  if (!lo.no_figures) {
    const std::string dir = out.path() + "/figures";
    std::filesystem::create_directories(dir);
    plot_league(league, gnuplot, dir);
    figures = fmt::format("\nfigure: {}/figures/league_mse.png (and .svg; gnuplot script league.gp)\n", lo.out);
  }
  const bool all_complete = std::all_of(league.runs.begin(), league.runs.end(), [](const RunResult& r) { return r.complete; });
  out.commit("armsim league", !all_complete);
  fmt::print("{}{}", table.substr(0, table.find("\n### ")), figures);
  if (!all_complete) {
    fmt::print(stderr, "armsim: run-time failure: some runs did not complete (league.md lists them); outputs in {}\n", lo.out);
    return 1;
  }
  return 0;
}

}  // namespace

void add_league_commands(CLI::App& app, CommandActions& actions) {
  CLI::App* league = app.add_subcommand(
      "league",
      "Run every controller on every shipped scene (or the scenes given) in parallel and rank them per metric;\n"
      "writes OUT/league.md, OUT/league.json, OUT/figures/league_mse.png and each run in OUT/<scene>/<controller>/");
  league->add_option("scenes", lo.scenes, "Scene files or names (default: every shipped scene)");
  league->add_flag("--with-shipped", lo.with_shipped, "Run the shipped scenes as well as those given");
  league->add_option("--controllers", lo.controllers, "Comma-separated controller names (default: every registered one but `constant`)");
  league->add_option("--out,-o", lo.out, "Output directory")->required();
  league->add_option("--jobs,-j", lo.jobs, "Runs at once (default: one per core)")->check(CLI::Range(1, 1024));
  add_duration_option(league, lo.duration);
  add_set_option(league, lo.overrides);
  league->add_flag("--quiet,-q", lo.quiet, "No progress on stderr");
  league->add_flag("--no-figures", lo.no_figures, "Do not draw the figure (needs gnuplot)");
  add_plugin_option(league);
  actions[league] = command_league;
}

}  // namespace armsim
