#include <armsim/report/league.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/core/units.h>
#include <armsim/report/outputs.h>
#include <armsim/report/palette.h>
#include <armsim/report/plots.h>

namespace armsim {
namespace {

// The metrics the Markdown shows scene by scene (all are in the standings and the JSON).
const std::vector<std::string> kSceneTables = {
    "mse_after_reach_mm2",        "transition_time_s",  "max_error_after_reach_mm",
    "fraction_at_voltage_limit",  "max_any_joint_speed_after_settle_deg_s",
    "fraction_above_speed_limit", "speed_excess_integral_deg", "max_speed_ratio", "step_time_us.median"};

// Orders values so that smaller is better.
double cost(const MetricColumn& column, double value) { return column.better == Better::kHigher ? -value : value; }

std::string ratio_text(double ratio) { return std::isfinite(ratio) ? fmt::format("{:.3g}", ratio) : std::string("n/a"); }

// The Pareto figure's gnuplot commands, its data written to OUT/league_pareto.dat: one panel per
// scene with a speed limit, one marker per controller that reached the path (x: fastest joint over
// the limit, y: MSE after reaching, log), labelled with its name and median compute per sample.
// Empty when no scene states a limit.
std::string pareto_figure(const League& league, const std::string& out_dir) {
  const MetricColumn& mse = metric_column("mse_after_reach_mm2");
  const MetricColumn& compute = metric_column("step_time_us.median");
  std::string data, panels;
  int panel = 0;
  for (size_t s = 0; s < league.scenes.size(); ++s) {
    if (!std::isfinite(league.run(s, 0).metrics.joint_speed_limit)) continue;
    std::vector<std::string> unplotted;
    std::string rows;
    for (size_t c = 0; c < league.controllers.size(); ++c) {
      const RunResult& r = league.run(s, c);
      const double y = mse.value(r), x = r.metrics.max_speed_ratio;
      if (!r.complete || !std::isfinite(y) || !std::isfinite(x) || y <= 0) {
        unplotted.push_back(league.controllers[c]);
        continue;
      }
      // A data file's text column is double-quoted (controller names hold no quote: registry names).
      rows += fmt::format("{:.17g} {:.17g} {} {} \"{} {} us\"\n", x, y, c % kControllerColours + 1,
                          c / kControllerColours * 2 + 7, league.controllers[c], display_value(compute, r));
    }
    // gnuplot's `index` counts blocks separated by two blank lines; a block without markers
    // holds one point outside the plot.
    data += (rows.empty() ? "-1 1 1 7 \"\"\n" : rows) + "\n\n";
    const std::string title = league.scenes[s].name + (unplotted.empty() ? "" : " (not drawn: " + join_names(unplotted) + ")");
    // Without a marker gnuplot cannot autoscale: the panel gets fixed ranges and says why it is empty.
    const std::string empty_on = rows.empty() ? "set xrange [0:2]\nset yrange [0.01:100]\nset label 2 'no run reached the path' at graph 0.5, 0.5 center\n" : "";
    const std::string empty_off = rows.empty() ? "set xrange [0:*]\nset autoscale y\nunset label 2\n" : "";
    panels += fmt::format("set title {}\n{}plot 'league_pareto.dat' index {} using 1:2:4:3 with points pt variable ps 1.6 lc variable, \\\n"
                          "     '' index {} using 1:2:5 with labels left offset 1,0.4 font ',8'\n{}",
                          gnuplot_string(title), empty_on, panel, panel, empty_off);
    ++panel;
  }
  if (panel == 0) return "";
  write_file(out_dir + "/league_pareto.dat", data);
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(panel))));
  const int rows = (panel + columns - 1) / columns;
  std::string colours;
  for (int i = 0; i < kControllerColours; ++i)
    colours += fmt::format("set linetype {} lc rgb '{}'\n", i + 1, hex_colour(controller_colour(i)));
  const std::string body = fmt::format(
      "reset\n{}"
      "set multiplot layout {},{} title 'MSE after reaching against the fastest joint / limit (dashed: the rule, {}); "
      "labels: median compute per sample'\n"
      "set logscale y\nset xrange [0:*]\nset offsets 0, graph 0.35, graph 0.1, graph 0.1\nunset key\n"
      "set xlabel 'fastest joint / limit'\nset ylabel 'MSE after reaching (mm^2)'\n"
      "set arrow 1 from {}, graph 0 to {}, graph 1 nohead dt 2 lc rgb '#555555'\n{}unset multiplot\n",
      colours, rows, columns, kComplianceSpeedFactor, kComplianceSpeedFactor, kComplianceSpeedFactor, panels);
  return gnuplot_figure("league_pareto", std::max(900, 420 * columns), 340 * rows + 40, body);
}

}  // namespace

int compliance_group(const RunResult& run) {
  if (!run.complete) return 2;
  return speed_compliance(run.metrics) == Compliance::kExceeded ? 1 : 0;
}

std::vector<int> league_ranks(const League& league, size_t scene, const MetricColumn& column) {
  const size_t n = league.controllers.size();
  std::vector<double> values(n);
  std::vector<int> groups(n);
  bool any = false;
  for (size_t c = 0; c < n; ++c) {
    const RunResult& r = league.run(scene, c);
    groups[c] = compliance_group(r);
    values[c] = r.complete ? column.value(r) : NAN;
    any = any || std::isfinite(values[c]);
  }
  std::vector<int> ranks(n, 0);
  if (!any) return ranks;
  // o ranks ahead of c: a better group, or the same group and a value where c has none or a better one.
  const auto ahead = [&](size_t o, size_t c) {
    if (groups[o] != groups[c]) return groups[o] < groups[c];
    return std::isfinite(values[o]) && (!std::isfinite(values[c]) || cost(column, values[o]) < cost(column, values[c]));
  };
  for (size_t c = 0; c < n; ++c) {
    int better = 0;
    for (size_t o = 0; o < n; ++o) better += ahead(o, c);
    ranks[c] = better + 1;
  }
  return ranks;
}

std::vector<LeagueCompliance> league_compliance(const League& league) {
  const MetricColumn& compute = metric_column("step_time_us.median");
  std::vector<LeagueCompliance> out(league.controllers.size());
  for (size_t c = 0; c < league.controllers.size(); ++c) {
    LeagueCompliance& lc = out[c];
    std::vector<double> computes;
    for (size_t s = 0; s < league.scenes.size(); ++s) {
      const RunResult& r = league.run(s, c);
      if (std::isfinite(compute.value(r))) computes.push_back(compute.value(r));
      const Compliance verdict = speed_compliance(r.metrics);
      if (verdict == Compliance::kNoLimit) continue;
      ++lc.scenes_with_limit;
      lc.kept += r.complete && verdict == Compliance::kCompliant;
      if (!(lc.largest_speed_ratio >= r.metrics.max_speed_ratio)) lc.largest_speed_ratio = r.metrics.max_speed_ratio;
    }
    if (!computes.empty()) lc.median_compute_us = percentiles(computes).median;
  }
  return out;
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

std::string league_markdown(const League& league, bool figures) {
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
  fmt::format_to(out, "Compliance rule: {}.\n\n", compliance_rule());
  const std::vector<LeagueCompliance> compliance = league_compliance(league);
  header("compliance");
  fmt::format_to(out, "| Scenes where the speed limit was kept |");
  for (const LeagueCompliance& lc : compliance)
    fmt::format_to(out, " {} |", lc.scenes_with_limit ? fmt::format("{}/{}", lc.kept, lc.scenes_with_limit) : std::string("no limit"));
  fmt::format_to(out, "\n| Largest excess, fastest joint / limit |");
  for (const LeagueCompliance& lc : compliance) fmt::format_to(out, " {} |", ratio_text(lc.largest_speed_ratio));
  fmt::format_to(out, "\n| Compute per sample, median over the scenes (us) |");
  for (const LeagueCompliance& lc : compliance)
    fmt::format_to(out, " {} |", std::isfinite(lc.median_compute_us) ? fmt::format("{:.1f}", lc.median_compute_us) : "n/a");
  fmt::format_to(out, "\n\n");
  if (figures)
    fmt::format_to(out, "Figures: figures/league_pareto.png (.svg, .pdf): per scene with a limit, MSE after reaching (log "
                        "axis) against the fastest joint over the limit, each controller's median compute per sample "
                        "beside its marker; figures/league_mse.png: MSE after reaching, scene x controller.\n\n");
  fmt::format_to(out,
                 "Mean rank over the scenes (1 = best; on a scene with a speed limit every compliant run ranks above "
                 "every non-compliant one; a run without a value, e.g. one that never reaches the path, ranks last "
                 "in its group; a failed run last) and, in brackets, the scenes won.\n\n");
  header("metric");
  for (const MetricColumn& column : metric_columns()) {
    const std::vector<LeagueStanding> standings = league_standings(league, column);
    if (std::all_of(standings.begin(), standings.end(), [](const LeagueStanding& s) { return s.scenes == 0; })) continue;
    fmt::format_to(out, "| {} |", column.label);
    for (const LeagueStanding& s : standings)
      fmt::format_to(out, " {} |", s.scenes ? fmt::format("{:.2f} ({})", s.mean_rank, s.wins) : std::string("n/a"));
    fmt::format_to(out, "\n");
  }
  // Per scene: each controller's verdict and its fastest joint.
  const MetricColumn& fastest = metric_column("max_any_joint_speed_deg_s");
  fmt::format_to(out, "\n### Compliance: verdict (fastest joint, deg/s; the scene's limit)\n\n");
  header("scene");
  for (size_t s = 0; s < league.scenes.size(); ++s) {
    const double limit = league.run(s, 0).metrics.joint_speed_limit;
    fmt::format_to(out, "| {} ({}) |", league.scenes[s].name,
                   std::isfinite(limit) ? fmt::format("{:.1f} deg/s", to_degrees(limit)) : std::string("no limit"));
    for (size_t c = 0; c < league.controllers.size(); ++c) {
      const RunResult& r = league.run(s, c);
      const Compliance verdict = speed_compliance(r.metrics);
      const std::string word = !r.complete ? "FAILED" : verdict == Compliance::kExceeded ? "**NO**" : verdict == Compliance::kCompliant ? "yes" : "-";
      fmt::format_to(out, " {} ({}) |", word, display_value(fastest, r));
    }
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
  // The rule, each controller's compliance over the scenes, and each run's verdict.
  nlohmann::json& cj = j["compliance"];
  cj["rule"] = compliance_rule();
  cj["speed_factor"] = kComplianceSpeedFactor;
  const std::vector<LeagueCompliance> compliance = league_compliance(league);
  for (size_t c = 0; c < league.controllers.size(); ++c) {
    const LeagueCompliance& lc = compliance[c];
    cj["controllers"][league.controllers[c]] = {{"scenes_kept", lc.kept},
                                                {"scenes_with_limit", lc.scenes_with_limit},
                                                {"largest_speed_ratio", number_or_null(lc.largest_speed_ratio)},
                                                // a wall-clock figure: under the key every timing filter knows
                                                {"step_time_us", {{"median_over_scenes", number_or_null(lc.median_compute_us)}}}};
    for (size_t s = 0; s < league.scenes.size(); ++s) {
      const RunResult& r = league.run(s, c);
      cj["scenes"][league.scenes[s].name][league.controllers[c]] = {
          {"verdict", r.complete ? compliance_name(speed_compliance(r.metrics)) : "failed"},
          {"max_any_joint_speed_deg_s", number_or_null(to_degrees(r.metrics.max_any_joint_speed))},
          {"max_speed_ratio", number_or_null(r.metrics.max_speed_ratio)},
          {"speed_excess_integral_deg", number_or_null(to_degrees(r.metrics.speed_excess_integral))},
          {"group", compliance_group(r)}};
    }
  }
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
  std::vector<std::string> figures = figure_files("league_mse");
  std::string script = gnuplot_script_header("armsim league") + gnuplot_figure("league_mse", width, height, body);
  if (const std::string pareto = pareto_figure(league, out_dir); !pareto.empty()) {
    script += pareto;
    for (const std::string& f : figure_files("league_pareto")) figures.push_back(f);
  }
  write_file(out_dir + "/league.gp", script);
  run_gnuplot_script(gnuplot, out_dir, "league.gp", figures);
  std::vector<std::string> paths;
  for (const std::string& f : figures) paths.push_back((std::filesystem::path(out_dir) / f).string());
  return paths;
}

}  // namespace armsim
