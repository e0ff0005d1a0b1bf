#include <armsim/report/comparison.h>

#include <fmt/format.h>

#include <cmath>
#include <map>

#include <armsim/report/metric_table.h>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>

namespace armsim {
namespace {

// The paper's table 5, for the two scenes it reports (units not given in the paper).
struct PaperColumn { double mse_nmpc, mse_ctc, transition_nmpc, transition_ctc; };
const PaperColumn* paper_values(const std::string& scene) {
  static const PaperColumn rectangle{0.0016, 0.0165, 3.4, 5.6}, circle{0.0018, 0.0248, 4.0, 6.0};
  if (scene == "rectangle") return &rectangle;
  if (scene == "circle") return &circle;
  return nullptr;
}

}  // namespace

size_t baseline_index(const std::vector<RunResult>& runs, const std::string& baseline) {
  for (size_t i = 0; i < runs.size(); ++i)
    if (runs[i].controller == baseline) return i;
  std::vector<std::string> names;
  for (const RunResult& r : runs) names.push_back(r.controller);
  throw InputError(fmt::format("--baseline {}: not one of the controllers compared ({})", baseline, join_names(names)));
}

std::string comparison_table_markdown(const Scene& scene, const std::vector<RunResult>& runs, const std::string& baseline) {
  // Ratio columns (numerator, denominator): each other controller over the baseline, or without
  // one the first over the second.
  std::vector<std::pair<size_t, size_t>> ratios;
  if (!baseline.empty()) {
    const size_t base = baseline_index(runs, baseline);
    for (size_t i = 0; i < runs.size(); ++i)
      if (i != base) ratios.emplace_back(i, base);
  } else if (runs.size() >= 2) {
    ratios.emplace_back(0, 1);
  }
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out, "\n### Scene `{}`: {}\n\n| Performance factor |", scene.name, scene.description);
  for (const RunResult& r : runs) fmt::format_to(out, " {} |", r.controller);
  for (const auto& [num, den] : ratios) fmt::format_to(out, " {}/{} |", runs[num].controller, runs[den].controller);
  fmt::format_to(out, "\n|---|");
  for (size_t i = 0; i < runs.size() + ratios.size(); ++i) fmt::format_to(out, "---:|");
  fmt::format_to(out, "\n");
  for (const MetricColumn& column : metric_columns()) {
    fmt::format_to(out, "| {} |", column.label);
    for (const RunResult& r : runs) fmt::format_to(out, " {} |", display_value(column, r));
    for (const auto& [num, den] : ratios) {
      const double q = column.value(runs[num]) / column.value(runs[den]);
      fmt::format_to(out, " {} |", std::isfinite(q) ? fmt::format("{:.3g}", q) : std::string("n/a"));
    }
    fmt::format_to(out, "\n");
  }
  for (const RunResult& r : runs) {
    std::map<std::string, double> m(r.controller_metrics.begin(), r.controller_metrics.end());
    if (m.count("fraction_delta_v_nonpositive_after_reach"))
      fmt::format_to(out,
                     "\n{}: dV(k) <= 0 on {:.1f}% of the samples before reaching the path and {:.1f}% after "
                     "(paper, figs. 12-13: mostly negative); dV(k) within the bound (39) on {:.1f}%; {} solver fallbacks.",
                     r.controller, 100 * m["fraction_delta_v_nonpositive_before_reach"],
                     100 * m["fraction_delta_v_nonpositive_after_reach"], 100 * m["fraction_delta_v_within_bound_39"],
                     m["solver_fallbacks"]);
  }
  if (const PaperColumn* p = paper_values(scene.paper_table)) {
    fmt::format_to(out,
                   "\nThe paper's table 5 for this scene (units not stated): mean of squared errors NMPC {} / "
                   "CTC {} (ratio {:.3g}); transition time NMPC {} s / CTC {} s (ratio {:.3g}).\n",
                   p->mse_nmpc, p->mse_ctc, p->mse_nmpc / p->mse_ctc, p->transition_nmpc, p->transition_ctc,
                   p->transition_nmpc / p->transition_ctc);
  }
  return fmt::to_string(b);
}

nlohmann::json comparison_json(const Scene& scene, const std::vector<RunResult>& runs) {
  nlohmann::json j;
  j["scene"] = scene.name;
  j["scene_file"] = scene.file;
  for (const RunResult& r : runs) j["runs"].push_back(summary_json(r));
  if (const PaperColumn* p = paper_values(scene.paper_table))
    j["paper_table5"] = {{"mse_nmpc", p->mse_nmpc}, {"mse_ctc", p->mse_ctc},
                         {"transition_time_nmpc_s", p->transition_nmpc}, {"transition_time_ctc_s", p->transition_ctc}};
  return j;
}

std::string write_comparison(const Scene& scene, const std::vector<RunResult>& runs, const std::string& dir,
                             bool figures, size_t* figure_count, const std::string& baseline) {
  std::vector<std::string> run_dirs;
  for (const RunResult& r : runs) run_dirs.push_back(dir + "/" + r.controller);
  const std::string table = comparison_table_markdown(scene, runs, baseline);
  write_file(dir + "/comparison.md", table);
  write_file(dir + "/comparison.json", comparison_json(scene, runs).dump(2) + "\n");
  size_t drawn = 0;
  if (figures) drawn = plot_runs(run_dirs, dir + "/figures").figures.size();
  if (figure_count) *figure_count = drawn;
  return table;
}

}  // namespace armsim
