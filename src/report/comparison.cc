#include <armsim/report/comparison.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <map>

#include <armsim/report/metric_table.h>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/report/html_report.h>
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

ComparisonTable comparison_table(const Scene& scene, const std::vector<RunResult>& runs, const std::string& baseline) {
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
  ComparisonTable t;
  t.scene = scene.name;
  t.description = scene.description;
  t.header.push_back("Performance factor");
  for (const RunResult& r : runs) t.header.push_back(r.controller);
  for (const auto& [num, den] : ratios) t.header.push_back(runs[num].controller + "/" + runs[den].controller);
  for (const MetricColumn& column : metric_columns()) {
    std::vector<std::string> row{column.label};
    for (const RunResult& r : runs) row.push_back(display_value(column, r));
    for (const auto& [num, den] : ratios) {
      if (column.text) {  // a verdict has no ratio
        row.push_back("");
        continue;
      }
      const double q = column.value(runs[num]) / column.value(runs[den]);
      row.push_back(std::isfinite(q) ? fmt::format("{:.3g}", q) : std::string("n/a"));
    }
    t.rows.push_back(std::move(row));
  }
  for (const RunResult& r : runs) {
    std::map<std::string, double> m(r.controller_metrics.begin(), r.controller_metrics.end());
    if (m.count("fraction_delta_v_nonpositive_after_reach"))
      t.notes.push_back(fmt::format(
          "{}: dV(k) <= 0 on {:.1f}% of the samples before reaching the path and {:.1f}% after "
          "(paper, figs. 12-13: mostly negative); dV(k) within the bound (39) on {:.1f}%; {} solver fallbacks.",
          r.controller, 100 * m["fraction_delta_v_nonpositive_before_reach"], 100 * m["fraction_delta_v_nonpositive_after_reach"],
          100 * m["fraction_delta_v_within_bound_39"], m["solver_fallbacks"]));
  }
  if (const PaperColumn* p = paper_values(scene.paper_table))
    t.notes.push_back(fmt::format(
        "The paper's table 5 for this scene (units not stated): mean of squared errors NMPC {} / "
        "CTC {} (ratio {:.3g}); transition time NMPC {} s / CTC {} s (ratio {:.3g}).",
        p->mse_nmpc, p->mse_ctc, p->mse_nmpc / p->mse_ctc, p->transition_nmpc, p->transition_ctc,
        p->transition_nmpc / p->transition_ctc));
  t.paper_note = paper_values(scene.paper_table) != nullptr;
  return t;
}

std::string comparison_table_markdown(const ComparisonTable& t) {
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out, "\n### Scene `{}`: {}\n\n|", t.scene, t.description);
  for (const std::string& h : t.header) fmt::format_to(out, " {} |", h);
  fmt::format_to(out, "\n|---|");
  for (size_t i = 1; i < t.header.size(); ++i) fmt::format_to(out, "---:|");
  fmt::format_to(out, "\n");
  for (const std::vector<std::string>& row : t.rows) {
    fmt::format_to(out, "|");
    for (const std::string& cell : row) fmt::format_to(out, " {} |", cell);
    fmt::format_to(out, "\n");
  }
  // The paper's sentence, last, ends its line; the controllers' notes follow the table directly.
  for (size_t i = 0; i < t.notes.size(); ++i)
    fmt::format_to(out, "\n{}{}", t.notes[i], t.paper_note && i + 1 == t.notes.size() ? "\n" : "");
  return fmt::to_string(b);
}

std::string comparison_table_markdown(const Scene& scene, const std::vector<RunResult>& runs, const std::string& baseline) {
  return comparison_table_markdown(comparison_table(scene, runs, baseline));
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
                             bool figures, size_t* figure_count, const std::string& baseline, const std::string& video) {
  std::vector<std::string> run_dirs;
  for (const RunResult& r : runs) run_dirs.push_back(r.controller);
  const ComparisonTable table = comparison_table(scene, runs, baseline);
  const std::string markdown = comparison_table_markdown(table);
  write_file(dir + "/comparison.md", markdown);
  write_file(dir + "/comparison.json", comparison_json(scene, runs).dump(2) + "\n");
  std::vector<std::string> drawn;
  if (figures) {
    std::vector<std::string> absolute;
    for (const std::string& r : run_dirs) absolute.push_back(dir + "/" + r);
    drawn = plot_runs(absolute, dir + "/figures").figures;
  }
  if (figure_count) *figure_count = drawn.size();
  ReportContent report{table, run_dirs, {}, video};
  for (const std::string& f : drawn)
    if (ends_with(f, ".png"))
      report.figures.push_back("figures/" + std::filesystem::path(f).filename().string());
  write_report_html(dir, report);
  return markdown;
}

}  // namespace armsim
