#include <armsim/report/league.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>

namespace armsim {
namespace {

// The metrics the Markdown shows scene by scene (all are in the standings and the JSON).
const std::vector<std::string> kSceneTables = {
    "mse_after_reach_mm2",        "transition_time_s",  "max_error_after_reach_mm",
    "fraction_at_voltage_limit",  "max_any_joint_speed_after_settle_deg_s",
    "fraction_above_speed_limit", "step_time_us.median"};

// Orders values so that smaller is better.
double cost(const MetricColumn& column, double value) { return column.better == Better::kHigher ? -value : value; }

}  // namespace

std::vector<int> league_ranks(const League& league, size_t scene, const MetricColumn& column) {
  const size_t n = league.controllers.size();
  std::vector<double> values(n);
  bool any = false;
  for (size_t c = 0; c < n; ++c) {
    const RunResult& r = league.run(scene, c);
    values[c] = r.complete ? column.value(r) : NAN;  // a failed run ranks last
    any = any || std::isfinite(values[c]);
  }
  std::vector<int> ranks(n, 0);
  if (!any) return ranks;
  for (size_t c = 0; c < n; ++c) {
    int better = 0;
    for (size_t o = 0; o < n; ++o) {
      if (!std::isfinite(values[o])) continue;
      better += !std::isfinite(values[c]) || cost(column, values[o]) < cost(column, values[c]);
    }
    ranks[c] = better + 1;
  }
  return ranks;
}

std::vector<LeagueStanding> league_standings(const League& league, const MetricColumn& column) {
  std::vector<LeagueStanding> standings(league.controllers.size());
  for (size_t s = 0; s < league.scenes.size(); ++s) {
    const std::vector<int> ranks = league_ranks(league, s, column);
    for (size_t c = 0; c < ranks.size(); ++c) {
      if (ranks[c] == 0) continue;
      standings[c].mean_rank += ranks[c];
      standings[c].wins += ranks[c] == 1;
      ++standings[c].scenes;
    }
  }
  for (LeagueStanding& st : standings) st.mean_rank = st.scenes ? st.mean_rank / st.scenes : NAN;
  return standings;
}

std::string league_markdown(const League& league) {
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  const auto header = [&](const std::string& first) {
    fmt::format_to(out, "| {} |", first);
    for (const std::string& c : league.controllers) fmt::format_to(out, " {} |", c);
    fmt::format_to(out, "\n|---|");
    for (size_t i = 0; i < league.controllers.size(); ++i) fmt::format_to(out, "---:|");
    fmt::format_to(out, "\n");
  };
  const size_t scenes = league.scenes.size(), controllers = league.controllers.size();
  fmt::format_to(out, "## League: {} scene{} x {} controller{}\n\n", scenes, scenes == 1 ? "" : "s", controllers,
                 controllers == 1 ? "" : "s");
  fmt::format_to(out,
                 "Mean rank over the scenes (1 = best; a run without a value, e.g. one that never reaches the path, "
                 "ranks last) and, in brackets, the scenes won.\n\n");
  header("metric");
  for (const MetricColumn& column : metric_columns()) {
    const std::vector<LeagueStanding> standings = league_standings(league, column);
    if (std::all_of(standings.begin(), standings.end(), [](const LeagueStanding& s) { return s.scenes == 0; })) continue;
    fmt::format_to(out, "| {} |", column.label);
    for (const LeagueStanding& s : standings)
      fmt::format_to(out, " {} |", s.scenes ? fmt::format("{:.2f} ({})", s.mean_rank, s.wins) : std::string("n/a"));
    fmt::format_to(out, "\n");
  }
  for (const std::string& key : kSceneTables) {
    const MetricColumn& column = metric_column(key);
    fmt::format_to(out, "\n### {}\n\n", column.label);
    header("scene");
    for (size_t s = 0; s < league.scenes.size(); ++s) {
      const std::vector<int> ranks = league_ranks(league, s, column);
      fmt::format_to(out, "| {} |", league.scenes[s].name);
      for (size_t c = 0; c < league.controllers.size(); ++c) {
        const RunResult& r = league.run(s, c);
        const std::string v = r.complete ? display_value(column, r) : std::string("FAILED");
        fmt::format_to(out, " {} |", ranks[c] == 1 ? "**" + v + "**" : v);
      }
      fmt::format_to(out, "\n");
    }
  }
  std::vector<std::string> failed;
  for (const RunResult& r : league.runs)
    if (!r.complete) failed.push_back(fmt::format("{} / {}: {}", r.scene, r.controller, r.incomplete_reason));
  if (!failed.empty()) fmt::format_to(out, "\nRuns that did not complete:\n- {}\n", fmt::join(failed, "\n- "));
  return fmt::to_string(b);
}

nlohmann::json league_json(const League& league) {
  nlohmann::json j;
  j["controllers"] = league.controllers;
  for (const LeagueScene& s : league.scenes)
    j["scenes"].push_back({{"name", s.name}, {"description", s.description}, {"file", s.file}});
  j["runs"] = nlohmann::json::array();
  for (const RunResult& r : league.runs) j["runs"].push_back(summary_json(r));
  for (const MetricColumn& column : metric_columns()) {
    nlohmann::json& m = j["metrics"][column.key];
    m["better"] = column.better == Better::kHigher ? "higher" : "lower";
    const std::vector<LeagueStanding> standings = league_standings(league, column);
    for (size_t c = 0; c < league.controllers.size(); ++c) {
      const LeagueStanding& st = standings[c];
      m["standings"][league.controllers[c]] = {{"mean_rank", st.scenes ? nlohmann::json(st.mean_rank) : nlohmann::json()},
                                               {"wins", st.wins},
                                               {"scenes_ranked", st.scenes}};
    }
    for (size_t s = 0; s < league.scenes.size(); ++s) {
      const std::vector<int> ranks = league_ranks(league, s, column);
      for (size_t c = 0; c < league.controllers.size(); ++c)
        m["ranks"][league.scenes[s].name][league.controllers[c]] = ranks[c] ? nlohmann::json(ranks[c]) : nlohmann::json();
    }
  }
  return j;
}

std::vector<std::string> plot_league(const League& league, const std::string& gnuplot, const std::string& out_dir) {
  const MetricColumn& mse = metric_column("mse_after_reach_mm2");
  // One cell per run: x = controller, y = scene (first scene at the top).
  std::string reached, never;
  double lowest = INFINITY, highest = 0;
  const size_t rows = league.scenes.size(), cols = league.controllers.size();
  for (size_t s = 0; s < rows; ++s)
    for (size_t c = 0; c < cols; ++c) {
      const RunResult& r = league.run(s, c);
      const double v = mse.value(r);
      const double y = static_cast<double>(rows - 1 - s);
      if (r.complete && std::isfinite(v)) {
        reached += fmt::format("{} {} {:.17g} {}\n", c, y, v, display_value(mse, r));
        lowest = std::min(lowest, v), highest = std::max(highest, v);
      }
      else
        never += fmt::format("{} {} 1 {}\n", c, y, r.complete ? "never" : "failed");
    }
  // gnuplot reads an empty file as an error: a placeholder row outside the plot.
  write_file(out_dir + "/league_reached.dat", reached.empty() ? "-10 -10 1 none\n" : reached);
  write_file(out_dir + "/league_never.dat", never.empty() ? "-10 -10 1 none\n" : never);
  // The colour scale spans the values (a decade around a single one; gnuplot refuses an empty range).
  const bool spread = std::isfinite(lowest) && highest > lowest;
  const double colour_low = spread ? lowest : std::isfinite(lowest) ? lowest / 3 : 0.1;
  const double colour_high = spread ? highest : std::isfinite(lowest) ? lowest * 3 : 1.0;
  std::string xtics, ytics;
  for (size_t c = 0; c < cols; ++c) xtics += fmt::format("{}{} {}", c ? ", " : "", gnuplot_string(league.controllers[c]), c);
  for (size_t s = 0; s < rows; ++s)
    ytics += fmt::format("{}{} {}", s ? ", " : "", gnuplot_string(league.scenes[s].name), rows - 1 - s);
  const std::string body = fmt::format(
      "reset\n"
      "set title 'Mean of squared errors after reaching the path (mm^2), each controller on each scene'\n"
      "set label 'grey: never reaches the path (or the run failed)' at screen 0.01, screen 0.03\n"
      "set xrange [-0.5:{}]\nset yrange [-0.5:{}]\n"
      "set xtics ({}) nomirror rotate by -30 left\nset ytics ({}) nomirror\n"
      "set logscale cb\nset cbrange [{:.6g}:{:.6g}]\nset cblabel 'MSE after reaching (mm^2), log scale'\n"
      // viridis-like: ordered in lightness, readable with the common colour-vision deficiencies.
      "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n"
      "set style textbox opaque noborder\nunset key\nset tmargin 3\nset bmargin 6\n"
      "plot 'league_reached.dat' using 1:2:(0.5):(0.5):3 with boxxyerror fs solid 1.0 noborder lc palette, \\\n"
      "     'league_never.dat' using 1:2:(0.5):(0.5) with boxxyerror fs solid 1.0 noborder lc rgb '#bdbdbd', \\\n"
      "     'league_reached.dat' using 1:2:4 with labels boxed, \\\n"
      "     'league_never.dat' using 1:2:4 with labels boxed\n",
      static_cast<double>(cols) - 0.5, static_cast<double>(rows) - 0.5, xtics, ytics, colour_low, colour_high);
  const int width = std::max(700, 150 * static_cast<int>(cols) + 350), height = std::max(400, 45 * static_cast<int>(rows) + 200);
  write_file(out_dir + "/league.gp",
             gnuplot_script_header("armsim league") + gnuplot_figure("league_mse", width, height, body));
  const std::vector<std::string> figures = figure_files("league_mse");
  run_gnuplot_script(gnuplot, out_dir, "league.gp", figures);
  std::vector<std::string> paths;
  for (const std::string& f : figures) paths.push_back((std::filesystem::path(out_dir) / f).string());
  return paths;
}

}  // namespace armsim
