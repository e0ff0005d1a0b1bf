#include "league.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <set>

#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/parallel.h>
#include <armsim/core/staging.h>
#include <armsim/experiment/inputs.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>

namespace armsim {
namespace {

// The scenes to run: those given, else every shipped one; with_shipped adds the shipped ones.
// Each loaded and checked (controllers included) before anything is written.
std::vector<std::unique_ptr<Scene>> league_scenes(const LeagueOptions& o) {
  std::vector<std::string> names = o.scenes;
  if (names.empty() || o.with_shipped)
    for (const std::string& f : list_scene_files()) names.push_back(f);
  std::vector<std::unique_ptr<Scene>> scenes;
  std::set<std::string> files, stems;
  for (const std::string& n : names) {
    const std::string file = std::filesystem::weakly_canonical(resolve_scene_path(n)).string();
    if (!files.insert(file).second) continue;  // a shipped scene also given by name
    scenes.push_back(std::make_unique<Scene>(load_checked_scene(n, true, o.overrides)));
    // Each scene's runs go to OUT/<scene name>/: two scenes of one name would overwrite.
    if (!stems.insert(scenes.back()->name).second)
      throw InputError(fmt::format("{}: another scene of the league is also named '{}' (field 'name')", n,
                                   scenes.back()->name));
  }
  return scenes;
}

}  // namespace

bool LeagueResult::complete() const {
  return stop_signal == 0 && std::all_of(league.runs.begin(), league.runs.end(), [](const RunResult& r) { return r.complete; });
}

LeagueResult run_league(const LeagueOptions& o) {
  const std::vector<std::unique_ptr<Scene>> scenes = league_scenes(o);
  LeagueResult result;
  League& league = result.league;
  league.controllers = checked_controller_names(o.controllers.empty() ? default_controllers(Roster::kLeague) : o.controllers,
                                                o.option_prefix + "controllers");
  const double duration = optional_duration(o.duration, o.option_prefix + "duration");
  const size_t jobs = checked_pool_size(o.jobs, o.option_prefix + "jobs");
  // Every controller built on every scene (its table, its files, its sample time) before any output.
  std::vector<std::unique_ptr<SceneStepper>> steppers;
  for (const std::unique_ptr<Scene>& s : scenes) {
    league.scenes.push_back({s->name, s->description, s->file});
    for (const std::string& c : league.controllers) steppers.push_back(std::make_unique<SceneStepper>(*s, c));
  }
  const std::string gnuplot = o.figures ? find_plot_program() : "";
  Staged out(o.out, Staged::Kind::kDirectory, o.option_prefix + "out");
  result.out = o.out;

  const size_t total = steppers.size(), per_scene = league.controllers.size();
  league.runs.resize(total);
  BatchProgress progress(total, "league", o.quiet);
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
    result.stop_signal = sig;
    result.stop_reason = fmt::format("stopped by {} after {} of {} runs\n", signal_name(sig), claimed, total);
    write_file(out.path() + "/" + kIncompleteName, result.stop_reason);
    out.commit("armsim league", true);
    return result;
  }
  result.table = league_markdown(league, o.figures);
  result.json = league_json(league);
  write_file(out.path() + "/league.md", result.table);
  write_file(out.path() + "/league.json", result.json.dump(2) + "\n");
  if (o.figures) {
    const std::string dir = out.path() + "/figures";
    std::filesystem::create_directories(dir);
    plot_league(league, gnuplot, dir);
    result.figure = o.out + "/figures/league_mse.png";
  }
  out.commit("armsim league", !result.complete());
  return result;
}

}  // namespace armsim
