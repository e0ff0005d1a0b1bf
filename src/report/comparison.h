// The comparison of several controllers on one scene, in the shape of the paper's table 5.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace armsim {

// Markdown table: one row per metric, one column per controller, and ratio columns: each other
// controller over `baseline` when one is named (InputError if it is not among the runs), else
// the first over the second when there are at least two.
std::string comparison_table_markdown(const Scene& scene, const std::vector<RunResult>& runs,
                                      const std::string& baseline = "");
nlohmann::json comparison_json(const Scene& scene, const std::vector<RunResult>& runs);

// What `armsim compare` writes into `dir` once every run is complete and written there
// (write_run into dir/CONTROLLER, each as it ends): comparison.md, comparison.json and, if
// `figures`, figures/ (gnuplot). Returns the table; `figure_count` receives the number drawn.
std::string write_comparison(const Scene& scene, const std::vector<RunResult>& runs, const std::string& dir,
                             bool figures, size_t* figure_count = nullptr, const std::string& baseline = "");

}  // namespace armsim
