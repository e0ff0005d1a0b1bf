// The paper's figures (6-21) drawn by gnuplot from run directories (timeseries.csv, timing.csv,
// summary.json as written by write_run). The gnuplot script is left in the output directory
// beside the PNG, SVG and PDF files, so a figure can be restyled and redrawn with `gnuplot plots.gp`.
#pragma once

#include <string>
#include <vector>

namespace armsim {

struct PlotOptions {
  std::string gnuplot = "gnuplot";  // the command (Debian package gnuplot-nox)
  int width = 1100, height = 750;   // pixels (PNG) / points (SVG)
};

struct PlotResult {
  std::string script;                // OUT/plots.gp
  std::vector<std::string> figures;  // every PNG, SVG and PDF written
};

// One figure per paper figure that the runs have data for (the Lyapunov figures need NMPC's
// diag_cost / diag_delta_v / diag_bound columns, the corner figure a path with corners), plus one
// figure of the diag_* columns of each run that has any. Controllers are named in legends by
// summary.json's "controller". Throws InputError naming the file if a run directory lacks
// timeseries.csv or summary.json or a needed column, or if gnuplot is missing; runtime_error if
// gnuplot fails.
// The full path of options.gnuplot; InputError if it is not installed.
std::string find_plot_program(const PlotOptions& options = {});

struct TimeSeries;

// The reference's cruise speed (m/s) in a run's time series: the largest |(ref_vx, ref_vy, ref_vz)|
// over its rows, so that a trapezoid profile's start from rest (speed 0 at row 0) or an open
// path's stop at its end does not shrink it; the corner windows of the figures are sized by it.
// 0 for a series without rows or without ref_vx.
double reference_speed(const TimeSeries& series);

// Writes OUT through a Staged directory (staging.h): figures, data and plots.gp appear together
// or not at all. The script names its files relative to OUT and goes there first (gnuplot
// OUT/plots.gp from any folder), so a run directory and its figures can be moved together.
PlotResult plot_runs(const std::vector<std::string>& run_dirs, const std::string& out_dir,
                     const PlotOptions& options = {});

// The pieces other figure writers share (league.cc, sweep_report.cc): a script's first lines
// (who wrote it; it changes to its own folder, so `gnuplot DIR/SCRIPT` works from anywhere); one
// figure drawn three times, PNG (cairo), SVG and PDF (cairo), as gnuplot commands (`body`
// independent of the terminal) and the three files it writes; a gnuplot string literal; and
// running SCRIPT in `dir`, then checking that each of `figures` (relative to dir) was written
// completely (gnuplot may exit 0 after a failed write), and blanking the PDFs' creation dates so
// that the same data give the same bytes. Throws runtime_error.
std::string gnuplot_script_header(const std::string& writer);
std::string gnuplot_figure(const std::string& stem, int width, int height, const std::string& body);
std::vector<std::string> figure_files(const std::string& stem);
std::string gnuplot_string(const std::string& s);
void run_gnuplot_script(const std::string& gnuplot, const std::string& dir, const std::string& script,
                        const std::vector<std::string>& figures);

}  // namespace armsim
