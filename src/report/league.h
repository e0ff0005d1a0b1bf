// The league: every controller on every scene, ranked per metric. The runs themselves are
// RunResults (their time series may be dropped once written); this layer ranks and reports.
//
// Ranking, per metric of the metric table that has a direction (MetricColumn::better) and per
// scene: 1 for the best value, equal values share the better rank, and a run without a value (it
// never reached the path, so it has no error after reaching) ranks behind every run with one. A
// scene where no run has a value (e.g. no speed limit stated) is left out of that metric. Each
// controller's figure for a metric is its mean rank over the scenes ranked, and the scenes it won.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include <armsim/report/metric_table.h>
#include <armsim/sim/simulation.h>

namespace armsim {

struct LeagueScene {
  std::string name, description, file;
};

struct League {
  std::vector<LeagueScene> scenes;
  std::vector<std::string> controllers;
  // runs[s * controllers.size() + c]: controller c on scene s.
  std::vector<RunResult> runs;
  const RunResult& run(size_t scene, size_t controller) const { return runs[scene * controllers.size() + controller]; }
};

// Ranks of every controller on one scene for one metric (0: the scene is not ranked on it).
std::vector<int> league_ranks(const League& league, size_t scene, const MetricColumn& column);

struct LeagueStanding {
  double mean_rank = 0;  // NaN when no scene is ranked on the metric
  int wins = 0;          // scenes ranked first (ties included)
  int scenes = 0;        // scenes ranked
};
// One standing per controller.
std::vector<LeagueStanding> league_standings(const League& league, const MetricColumn& column);

// Markdown: the standings per metric, then per-scene tables of the main metrics (best in bold).
std::string league_markdown(const League& league);
// JSON: scenes, controllers, every run's summary (summary.json's keys, with its scene), the ranks
// and standings per metric.
nlohmann::json league_json(const League& league);

// Draws OUT/league_mse.{png,svg} (MSE after reaching, scene x controller, log colour scale, runs
// that never reach the path in grey) with its script OUT/league.gp; returns the figures' paths.
std::vector<std::string> plot_league(const League& league, const std::string& gnuplot, const std::string& out_dir);

}  // namespace armsim
