// The league: every controller on every scene, ranked per metric. The runs themselves are
// RunResults (their time series may be dropped once written); this layer ranks and reports.
//
// Ranking, per metric of the metric table that has a direction (MetricColumn::better) and per
// scene: 1 for the best value, equal values share the better rank, and a run without a value (it
// never reached the path, so it has no error after reaching) ranks behind every run with one. A
// scene where no run has a value (e.g. no speed limit stated) is left out of that metric. Each
// controller's figure for a metric is its mean rank over the scenes ranked, and the scenes it won.
//
// Compliance comes first (sim/metrics.h, speed_compliance: the rule): on a scene with a speed
// limit, every compliant run ranks above every non-compliant one, whatever the metric, and a failed
// run ranks last; the value decides within each group. A scene without a limit ranks by value.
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

// Ranking group of a run: 0 compliant (or no limit stated), 1 non-compliant, 2 failed.
int compliance_group(const RunResult& run);

// A controller over the league's scenes: the scenes with a limit where it kept it, the largest
// ratio of its fastest joint to the limit (NaN when no scene states one), the median over the
// scenes of its median compute per sample (us).
struct LeagueCompliance {
  int kept = 0, scenes_with_limit = 0;
  double largest_speed_ratio = NAN, median_compute_us = NAN;
};
std::vector<LeagueCompliance> league_compliance(const League& league);

// Markdown: the compliance rule, each controller's compliance, the standings per metric, then
// per-scene tables (compliance, the main metrics; rank 1 in bold). `figures`: list the figures.
std::string league_markdown(const League& league, bool figures = false);
// JSON: scenes, controllers, every run's summary (summary.json's keys, with its scene), the ranks
// and standings per metric.
nlohmann::json league_json(const League& league);

// Draws OUT/league_mse.{png,svg,pdf} (MSE after reaching, scene x controller, log colour scale, runs
// that never reach the path in grey) and OUT/league_pareto.{png,svg,pdf} (one panel per scene with
// a speed limit: MSE after reaching, log axis, against the fastest joint over the limit, one
// marker per controller labelled with its name and median compute per sample; the rule's
// 1.05 as a dashed line) with their script OUT/league.gp; returns the figures' paths.
std::vector<std::string> plot_league(const League& league, const std::string& gnuplot, const std::string& out_dir);

}  // namespace armsim
