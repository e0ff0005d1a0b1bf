// The comparison of several controllers on one scene, in the shape of the paper's table 5.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace armsim {

// The table of a comparison: one row per metric, one column per controller, and ratio columns:
// each other controller over `baseline` when one is named (InputError if it is not among the
// runs), else the first over the second when there are at least two. Then sentences about it
// (the NMPC's Lyapunov figures, the paper's own table 5 for its two scenes).
struct ComparisonTable {
  std::string scene, description;
  std::vector<std::string> header;             // "Performance factor", the controllers, the ratios
  std::vector<std::vector<std::string>> rows;  // as displayed, one cell per header column
  std::vector<std::string> notes;
  bool paper_note = false;  // the last note is the paper's table 5
};
ComparisonTable comparison_table(const Scene& scene, const std::vector<RunResult>& runs, const std::string& baseline = "");
// As Markdown (comparison.md, what `compare` prints).
std::string comparison_table_markdown(const ComparisonTable& table);
std::string comparison_table_markdown(const Scene& scene, const std::vector<RunResult>& runs,
                                      const std::string& baseline = "");
nlohmann::json comparison_json(const Scene& scene, const std::vector<RunResult>& runs);

// What `armsim compare` writes into `dir` once every run is complete and written there
// (write_run into dir/CONTROLLER, each as it ends): comparison.md, comparison.json, if `figures`
// figures/ (gnuplot), and report.html (html_report.h) holding the table, the figures and, if
// `video` names one in dir, the video. Returns the table; `figure_count` receives the number drawn.
std::string write_comparison(const Scene& scene, const std::vector<RunResult>& runs, const std::string& dir,
                             bool figures, size_t* figure_count = nullptr, const std::string& baseline = "",
                             const std::string& video = "");

}  // namespace armsim
