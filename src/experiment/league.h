// league: every controller on every scene, run in parallel (one plant and one controller, each
// with its own mjData, per run), ranked per metric (report/league.h). The numbers do not depend
// on `jobs`: each run is the same run `armsim run` makes. What `armsim league` and armsim.league()
// both call.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include <armsim/report/league.h>

namespace armsim {

struct LeagueOptions {
  std::vector<std::string> scenes;       // names or files; none: every shipped scene
  bool with_shipped = false;             // the shipped scenes as well as those given
  std::vector<std::string> controllers;  // none: default_controllers(Roster::kLeague)
  std::vector<std::string> overrides;    // KEY=VALUE, applied to every scene
  std::string out;                       // output directory (required)
  std::optional<double> duration;        // s; none: each scene's
  int jobs = 0;                          // runs at once; 0: one per core
  bool figures = true, quiet = false;
  std::string option_prefix = "--";      // inputs.h
};

struct LeagueResult {
  League league;  // the runs keep their figures, not their series (those are on disk)
  std::string table;  // league.md (empty when stopped)
  nlohmann::json json;  // league.json (null when stopped)
  std::string out, figure;  // the output directory; OUT/figures/league_mse.png or empty
  // Stopped by a signal: the runs finished so far are kept, OUT is marked INCOMPLETE (stop_reason
  // says why) and there is no table.
  int stop_signal = 0;
  std::string stop_reason;
  bool complete() const;  // not stopped, and every run complete (league.md lists those that are not)
};

// Every scene and every controller on it checked (tables, files, sample times) before anything is
// written; then OUT/<scene>/<controller>/ per run, OUT/league.md, OUT/league.json and, with
// figures, OUT/figures/league_mse.png and league_pareto.png (and .svg, .pdf, league.gp).
LeagueResult run_league(const LeagueOptions& options);

}  // namespace armsim
