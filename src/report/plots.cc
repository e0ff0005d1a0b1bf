#include <armsim/report/plots.h>

#include <fmt/format.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include <armsim/core/errors.h>
#include <armsim/report/outputs.h>
#include <armsim/report/palette.h>
#include <armsim/sim/simulation.h>
#include <armsim/core/staging.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/text.h>

namespace armsim {
namespace fs = std::filesystem;

namespace {

constexpr int kMaxPointsPerLine = 2500;  // thinned beyond this: the figures look the same, files stay small
constexpr double kPi = 3.14159265358979323846;

struct RunData {
  std::string dir, label, scene;
  std::string series_file, timing_file;  // read from here; then relative to the output, as the script names them
  TimeSeries series;
  bool has_timing = false;
  long timing_rows = 0;
  double sample_time = 0;
  double settle_time = 0;         // s: the start-up transient, left out when runs' errors are compared
  std::vector<std::string> diag;  // the diag_* columns
  std::map<std::string, std::string> units;  // by column, from timeseries.columns.csv when it is there
  int joints = 0;                 // n: columns q1..qn, qd1..qdn and v1..vn
  bool has(const std::string& column) const { return series.column(column) >= 0; }
};

RunData load_run(const std::string& dir) {
  RunData r;
  r.dir = dir;
  const fs::path base = fs::absolute(dir);
  if (!fs::is_directory(base)) throw InputError(fmt::format("{}: not a run directory", dir));
  r.series_file = (base / "timeseries.csv").string();
  r.timing_file = (base / "timing.csv").string();
  const std::string summary_file = (base / "summary.json").string();
  if (!fs::exists(r.series_file)) throw InputError(fmt::format("{}: missing (is {} a run directory?)", r.series_file, dir));
  if (!fs::exists(summary_file)) throw InputError(fmt::format("{}: missing (is {} a run directory?)", summary_file, dir));
  nlohmann::json summary;
  try {
    std::ifstream in(summary_file);
    summary = nlohmann::json::parse(in);
    r.label = summary.at("controller").get<std::string>();
    r.scene = summary.value("scene", std::string());
    r.sample_time = summary.value("sample_time_s", 0.0);
    if (summary.contains("parameters")) r.settle_time = summary["parameters"].value("metrics.settle_time_s", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: {}", summary_file, e.what()));
  }
  r.series = read_series_csv(r.series_file);
  for (const char* c : {"t", "ref_x", "ref_y", "ref_z", "ref_vx", "ref_vy", "ref_vz", "ee_x", "ee_y", "ee_z", "ee_vx",
                        "ee_vy", "ee_vz", "err_x", "err_y", "err_z", "dp", "q1", "qd1", "v1"})
    if (!r.has(c)) throw InputError(fmt::format("{}: no column '{}'", r.series_file, c));
  // The arm's number of joints from the header: q1, q2, ... as far as they go, each with its
  // velocity and voltage.
  while (r.has(fmt::format("q{}", r.joints + 1))) ++r.joints;
  for (int j = 1; j <= r.joints; ++j)
    for (const char* prefix : {"qd", "v"})
      if (!r.has(fmt::format("{}{}", prefix, j)))
        throw InputError(fmt::format("{}: no column '{}{}' ({} joints: q1..q{})", r.series_file, prefix, j, r.joints, r.joints));
  if (r.series.rows() < 2) throw InputError(fmt::format("{}: fewer than two rows", r.series_file));
  if (r.series.at(r.series.rows() - 1, r.series.column("t")) <= r.settle_time) r.settle_time = 0;  // ends before settling
  for (const std::string& c : r.series.columns)
    if (c.rfind("diag_", 0) == 0) r.diag.push_back(c);
  if (std::ifstream docs{(base / "timeseries.columns.csv").string()}) {
    std::string line;
    std::getline(docs, line);  // the header
    while (std::getline(docs, line))
      if (const std::vector<std::string> f = csv_fields(line); f.size() >= 2) r.units[f[0]] = f[1];
  }
  if (fs::exists(r.timing_file)) {
    const TimeSeries timing = read_series_csv(r.timing_file);
    if (timing.column("t") < 0 || timing.column("compute_us") < 0)
      throw InputError(fmt::format("{}: needs columns t and compute_us", r.timing_file));
    r.has_timing = timing.rows() > 0;
    r.timing_rows = static_cast<long>(timing.rows());
  }
  return r;
}

// A gnuplot string literal: single quotes take everything literally except '' for a quote.
std::string q(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string every(long rows) { return fmt::format("every {}", std::max(1L, (rows + kMaxPointsPerLine - 1) / kMaxPointsPerLine)); }
std::string every(const RunData& r) { return every(static_cast<long>(r.series.rows())); }

// "ctc" -> a file-name-safe stem.
std::string stem(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return out;
}

// The row of the reference's first corner: where its direction turns by more than 45 degrees
// from one logged instant to the next. 0 for smooth paths (the first row is never a corner).
size_t first_corner(const RunData& r) {
  const TimeSeries& s = r.series;
  const int vx = s.column("ref_vx");
  for (size_t row = 1; row < s.rows(); ++row) {
    Eigen::Vector3d a(s.at(row - 1, vx), s.at(row - 1, vx + 1), s.at(row - 1, vx + 2));
    Eigen::Vector3d b(s.at(row, vx), s.at(row, vx + 1), s.at(row, vx + 2));
    if (a.norm() > 0 && b.norm() > 0 && a.dot(b) < std::cos(kPi / 4) * a.norm() * b.norm()) return row;
  }
  return 0;
}

struct Figure {
  std::string name;  // file stem
  std::string body;  // gnuplot commands, independent of the terminal
  double height_factor = 1, width_factor = 1;
};

// The data area ends at kDataRight (screen fraction); the legend stands right of it, outside the
// data, in every figure and in the first panel of a multiplot only.
// Line type k + 1 is controller k's colour (palette.h), as in the videos.
std::string controller_line_types() {
  std::string out;
  for (int k = 0; k < kControllerColours; ++k)
    out += fmt::format("set linetype {} lc rgb '{}'\n", k + 1, hex_colour(controller_colour(k)));
  return out + fmt::format("set linetype cycle {}\n", kControllerColours);
}

constexpr double kDataLeft = 0.09, kDataRight = 0.76, kDataBottom = 0.08, kDataTop = 0.91;
const std::string kPrologue = fmt::format(
    "reset\n"
    "set datafile separator ','\n"
    "set grid lw 0.5 lc rgb '#d0d0d0'\n"
    "set key at screen {0}, screen {4} left top box Left reverse samplen 2 width 1\n"
    "set lmargin at screen {1}\nset rmargin at screen {2}\nset bmargin at screen {3}\nset tmargin at screen {4}\n"
    "set style data lines\n"
    "set autoscale xfix\n",
    kDataRight + 0.01, kDataLeft, kDataRight, kDataBottom, kDataTop) + controller_line_types();

// Panels in `rows` x `columns`, aligned (the same data width in every row) and leaving the
// legend's column free; the title above. `height_factor`: the figure's height over the usual, so
// that the room above, below and between panels stays the same in pixels in a tall figure.
struct PanelGrid {
  int rows, columns;
  double height_factor = 1;
  double top() const { return 1 - (1 - kDataTop) / height_factor; }
  double bottom() const { return kDataBottom / height_factor; }
  double spacing() const { return 0.045 / height_factor; }
  double row_height() const { return (top() - bottom() - (rows - 1) * spacing()) / rows; }
  // A legend beside row `row` (0 at the top), outside the data.
  std::string key_beside(int row) const {
    return fmt::format("set key at screen {}, screen {} left top\n", kDataRight + 0.01, top() - row * (row_height() + spacing()));
  }
};
std::string multiplot(const PanelGrid& g, const std::string& title) {
  return fmt::format("set multiplot layout {},{} columnsfirst margins {},{},{},{} spacing {},{} title {} noenhanced\n",
                     g.rows, g.columns, kDataLeft, kDataRight, g.bottom(), g.top(), g.columns > 1 ? 0.08 : 0.0, g.spacing(),
                     q(title));
}

// A controller whose values dwarf the others' (a collapsing arm: 500 mm against 2 mm) flattens
// them to zero on a shared linear axis. Given each run's peak, the runs a zoomed panel keeps: those
// within kDwarfRatio of the smallest peak; empty when no run is dwarfed by another.
constexpr double kDwarfRatio = 10;
std::vector<size_t> runs_to_zoom(const std::vector<double>& peaks) {
  const double least = *std::min_element(peaks.begin(), peaks.end());
  std::vector<size_t> keep;
  for (size_t k = 0; k < peaks.size(); ++k)
    if (peaks[k] <= kDwarfRatio * least) keep.push_back(k);
  return keep.size() == peaks.size() || !(least > 0) ? std::vector<size_t>{} : keep;
}

// The largest |position error| of a run after its settling time (m): every controller starts off
// the path, so the start-up transient would hide a collapse later on.
double peak_error(const RunData& r) {
  const int dp = r.series.column("dp"), t = r.series.column("t");
  double peak = 0;
  for (size_t row = 0; row < r.series.rows(); ++row)
    if (std::isfinite(r.series.at(row, dp)) && r.series.at(row, t) >= r.settle_time)
      peak = std::max(peak, std::abs(r.series.at(row, dp)));
  return peak;
}

std::string after_settling(const RunData& r) {
  return r.settle_time > 0 ? fmt::format(", after the {:g} s settling time", r.settle_time) : "";
}

// "nmpc and ctc" from runs' labels.
std::string label_list(const std::vector<RunData>& runs, const std::vector<size_t>& which) {
  std::string out;
  for (size_t i = 0; i < which.size(); ++i)
    out += (i == 0 ? "" : i + 1 == which.size() ? " and " : ", ") + runs[which[i]].label;
  return out;
}

std::string run_line(const RunData& r, size_t k, const std::string& x, const std::string& y,
                     const std::string& extra = "", const std::string& title_suffix = "") {
  return fmt::format("{} {} using {}:{} lc {} lw 1.5 {} title {} noenhanced", q(r.series_file), every(r), x, y, k + 1,
                     extra, q(r.label + title_suffix));
}

std::string join_plot(const std::vector<std::string>& items, const char* command = "plot") {
  std::string out = std::string(command) + " ";
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", \\\n     " : "") + items[i];
  return out + "\n";
}

std::string scene_title(const std::vector<RunData>& runs) {
  std::set<std::string> scenes;
  for (const RunData& r : runs) scenes.insert(r.scene);
  std::string out;
  for (const std::string& s : scenes) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "" : " (" + out + ")";
}

// Axis ranges for a workspace figure: the desired path and whatever of the actual paths stays
// within `reach` of it (a controller that lets the arm fall must not shrink the path to a dot).
std::array<std::pair<double, double>, 3> workspace_box(const std::vector<RunData>& runs, double reach) {
  const TimeSeries& d = runs[0].series;
  const int rx = d.column("ref_x");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t row = 0; row < d.rows(); ++row) {
    const Eigen::Vector3d p(d.at(row, rx), d.at(row, rx + 1), d.at(row, rx + 2));
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d dlo = lo - Eigen::Vector3d::Constant(reach), dhi = hi + Eigen::Vector3d::Constant(reach);
  for (const RunData& r : runs) {
    const int ex = r.series.column("ee_x");
    for (size_t row = 0; row < r.series.rows(); ++row) {
      const Eigen::Vector3d p(r.series.at(row, ex), r.series.at(row, ex + 1), r.series.at(row, ex + 2));
      if ((p.array() >= dlo.array()).all() && (p.array() <= dhi.array()).all()) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
  }
  std::array<std::pair<double, double>, 3> box;
  const double margin = 0.05 * (hi - lo).maxCoeff() + 1e-3;
  for (int k = 0; k < 3; ++k) box[k] = {lo[k] - margin, hi[k] + margin};
  return box;
}

Figure path_3d(const std::vector<RunData>& runs) {
  std::string b = kPrologue;
  const auto box = workspace_box(runs, 0.1);
  b += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\nset zrange [{}:{}]\n", 1000 * box[0].first, 1000 * box[0].second,
                   1000 * box[1].first, 1000 * box[1].second, 1000 * box[2].first, 1000 * box[2].second);
  b += fmt::format("set title {} noenhanced\n", q("Desired and actual end-effector path in the workspace" + scene_title(runs)));
  b += "unset lmargin\nunset rmargin\nunset bmargin\nunset tmargin\n";
  // x and y to one scale, z stretched to the same height: a planar path shows its shape, a
  // shallow one its depth.
  b += "set xlabel 'x (mm)'\nset ylabel 'y (mm)'\nset zlabel 'z (mm)' rotate parallel\n"
       "set view 60, 35, 1.25\nset view equal xy\nset xyplane relative 0\nset clip two\n";
  std::vector<std::string> items;
  for (size_t k = 0; k < runs.size(); ++k)
    items.push_back(fmt::format("{} {} using (1000*column('ee_x')):(1000*column('ee_y')):(1000*column('ee_z')) lc {} lw 1.5 "
                                "title {} noenhanced",
                                q(runs[k].series_file), every(runs[k]), k + 1, q(runs[k].label)));
  // Last, so that the dashes show on top of a controller that follows it closely.
  items.push_back(fmt::format("{} {} using (1000*column('ref_x')):(1000*column('ref_y')):(1000*column('ref_z')) lc rgb 'black' "
                              "dt 2 lw 2 title 'desired'",
                              q(runs[0].series_file), every(runs[0])));
  b += join_plot(items, "splot");
  return {"fig06_path_3d", b, 1.4};
}

// The y range of a panel: automatic, but a panel whose lines are all one constant (the y axis of
// an arm that moves in the x-z plane, a joint that never moves) gets one of its own, as gnuplot
// would warn on it. `lines`: each run's column, drawn times `scale`.
std::string panel_yrange(const std::vector<std::pair<const RunData*, std::string>>& lines, double scale) {
  double lo = 1e300, hi = -1e300;
  for (const auto& [run, name] : lines) {
    const int c = run->series.column(name);
    for (size_t row = 0; row < run->series.rows(); ++row) {
      const double v = scale * run->series.at(row, c);
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  return lo == hi ? fmt::format("set yrange [{}:{}]\n", lo - 1, hi + 1) : "set yrange [*:*]\n";
}

// Three stacked panels of one quantity per axis, every run in each; `desired` adds the reference.
// `zoom`: the runs of a second column of panels, drawn without the ones that dwarf them (none:
// one column).
Figure three_axes(const std::string& name, const std::string& title, const std::vector<RunData>& runs,
                  const std::vector<std::string>& columns, const std::vector<std::string>& ylabels, double scale,
                  const std::vector<std::string>& desired = {}, const std::vector<size_t>& zoom = {}) {
  std::vector<size_t> all(runs.size());
  for (size_t k = 0; k < runs.size(); ++k) all[k] = k;
  const int panel_columns = zoom.empty() ? 1 : 2;
  std::string b = kPrologue + multiplot({3, panel_columns}, title + scene_title(runs));
  for (int column = 0; column < panel_columns; ++column) {
    const std::vector<size_t>& shown = column == 0 ? all : zoom;
    for (int axis = 0; axis < 3; ++axis) {
      if (panel_columns > 1 && axis == 0)
        b += fmt::format("set title {} noenhanced\n",
                         q(column == 0 ? "every controller, the whole run"
                                       : "zoomed to " + label_list(runs, zoom) + after_settling(runs[zoom[0]])));
      else
        b += "unset title\n";
      // The zoomed column leaves out the start-up transient, so that its y axis fits the steady error.
      if (column == 1 && runs[zoom[0]].settle_time > 0) b += fmt::format("set xrange [{}:*]\n", runs[zoom[0]].settle_time);
      b += fmt::format("set ylabel {} noenhanced\n", q(ylabels[axis]));
      b += axis == 2 ? "set xlabel 't (s)'\n" : "unset xlabel\n";
      if (column + axis > 0) b += "unset key\n";  // the legend once, beside the first panel
      std::vector<std::pair<const RunData*, std::string>> lines;
      if (!desired.empty()) lines.emplace_back(&runs[0], desired[axis]);
      for (size_t k : shown) lines.emplace_back(&runs[k], columns[axis]);
      b += panel_yrange(lines, scale);
      std::vector<std::string> items;
      if (!desired.empty())
        items.push_back(fmt::format("{} {} using 't':({}*column({})) lc rgb 'black' dt 2 lw 2 title 'desired'",
                                    q(runs[0].series_file), every(runs[0]), scale, q(desired[axis])));
      for (size_t k : shown)
        items.push_back(run_line(runs[k], k, "'t'", fmt::format("({}*column({}))", scale, q(columns[axis]))));
      b += join_plot(items);
    }
  }
  b += "unset multiplot\n";
  Figure f{name, b};
  f.width_factor = panel_columns > 1 ? 1.5 : 1;
  return f;
}

// One row per joint (as many as the arm with the most joints has), velocity left and voltage
// right, every run that has the joint in each.
Figure joint_velocities_voltages(const std::vector<RunData>& runs) {
  int joints = 0;
  for (const RunData& r : runs) joints = std::max(joints, r.joints);
  std::string b = kPrologue;
  // The paper's three rows at 1.25 times the usual height; the same room per row for more joints.
  const double height_factor = std::max(1.0, 1.25 * joints / 3.0);
  b += multiplot({joints, 2, height_factor}, "Joint velocities and motor voltages" + scene_title(runs));
  for (int column = 0; column < 2; ++column)
    for (int j = 1; j <= joints; ++j) {
      b += column == 0 ? fmt::format("set ylabel 'dq{}/dt (deg/s)'\n", j) : fmt::format("set ylabel 'v{} (V)'\n", j);
      b += j == joints ? "set xlabel 't (s)'\n" : "unset xlabel\n";
      if (column + j > 1) b += "unset key\n";  // the legend once, in the first panel
      std::vector<std::pair<const RunData*, std::string>> lines;
      for (const RunData& r : runs)
        if (j <= r.joints) lines.emplace_back(&r, fmt::format("{}{}", column == 0 ? "qd" : "v", j));
      b += panel_yrange(lines, column == 0 ? 180 / kPi : 1);
      std::vector<std::string> items;
      for (size_t k = 0; k < runs.size(); ++k) {
        if (j > runs[k].joints) continue;  // an arm with fewer joints
        items.push_back(column == 0 ? run_line(runs[k], k, "'t'", fmt::format("(column('qd{}')*{})", j, 180 / kPi))
                                    : run_line(runs[k], k, "'t'", fmt::format("'v{}'", j)));
      }
      b += join_plot(items);
    }
  b += "unset multiplot\n";
  return {"fig09_joint_velocities_voltages", b, height_factor};
}

Figure compute_time(const std::vector<RunData>& runs) {
  std::string b = kPrologue;
  b += fmt::format("set title {} noenhanced\n", q("Computation time of each controller sample" + scene_title(runs)));
  b += "set logscale y\nset xlabel 't (s)'\nset ylabel 'time (ms)'\nset format y '%g'\n";
  std::vector<std::string> items;
  for (size_t k = 0; k < runs.size(); ++k) {
    const RunData& r = runs[k];
    if (!r.has_timing) continue;
    items.push_back(fmt::format("{} {} using 't':(column('compute_us')/1000) with points pt 7 ps 0.3 lc {} title {} noenhanced",
                                q(r.timing_file), every(r.timing_rows), k + 1, q(r.label)));
    if (r.sample_time > 0)
      items.push_back(fmt::format("{} with lines lc {} dt 2 lw 2 title {} noenhanced", 1000 * r.sample_time, k + 1,
                                  q(fmt::format("{}: {:g} ms sample", r.label, 1000 * r.sample_time))));
  }
  b += join_plot(items);
  return {"fig11_compute_time", b};
}

// Figures 12-13 end 2 cm of path after the first corner, as the paper's do; their titles say so.
double corner_end(double corner_t, double speed) { return corner_t > 0 && speed > 0 ? corner_t + 0.02 / speed : -1; }
std::string corner_range(double corner_t, double speed) {
  return corner_end(corner_t, speed) > 0 ? fmt::format("set xrange [0:{}]\n", corner_end(corner_t, speed)) : "";
}
std::string corner_title(double corner_t, double speed) {
  return corner_end(corner_t, speed) > 0 ? fmt::format(", first {:.1f} s (2 cm past the first corner)", corner_end(corner_t, speed))
                                         : "";
}

Figure lyapunov(const std::vector<RunData>& runs, double corner_t, double speed) {
  bool weights = false;
  for (const RunData& r : runs) weights = weights || r.has("diag_q_weight") || r.has("diag_r_weight");
  std::string b = kPrologue;
  b += corner_range(corner_t, speed);
  const PanelGrid grid{weights ? 2 : 1, 1};
  b += multiplot(grid, "Value of the Lyapunov function (the optimal cost)" + scene_title(runs) + corner_title(corner_t, speed));
  b += "set ylabel 'V'\n";
  b += weights ? "unset xlabel\n" : "set xlabel 't (s)'\n";
  std::vector<std::string> items;
  for (size_t k = 0; k < runs.size(); ++k)
    if (runs[k].has("diag_cost")) items.push_back(run_line(runs[k], k, "'t'", "'diag_cost'"));
  b += join_plot(items);
  if (weights) {
    b += "set ylabel 'weight'\nset xlabel 't (s)'\n" + grid.key_beside(1);
    items.clear();
    for (size_t k = 0; k < runs.size(); ++k) {
      if (runs[k].has("diag_q_weight")) items.push_back(run_line(runs[k], k, "'t'", "'diag_q_weight'", "dt 1", ": Q"));
      if (runs[k].has("diag_r_weight")) items.push_back(run_line(runs[k], k, "'t'", "'diag_r_weight'", "dt 3", ": R"));
    }
    b += join_plot(items);
  }
  b += "unset multiplot\n";
  return {"fig12_lyapunov", b};
}

Figure lyapunov_difference(const std::vector<RunData>& runs, double corner_t, double speed) {
  std::string b = kPrologue;
  b += corner_range(corner_t, speed);
  b += fmt::format("set title {} noenhanced\n", q("Difference of the Lyapunov function and its bound" + scene_title(runs) +
                                                  corner_title(corner_t, speed)));
  b += "set xlabel 't (s)'\nset ylabel 'ΔV'\n";
  std::vector<std::string> items;
  for (size_t k = 0; k < runs.size(); ++k) {
    if (runs[k].has("diag_delta_v")) items.push_back(run_line(runs[k], k, "'t'", "'diag_delta_v'", "", ": ΔV"));
    if (runs[k].has("diag_bound")) items.push_back(run_line(runs[k], k, "'t'", "'diag_bound'", "dt 2", ": bound"));
  }
  b += join_plot(items);
  return {"fig13_lyapunov_difference", b};
}

Figure corner_xy(const std::vector<RunData>& runs, size_t corner_row, double speed) {
  const TimeSeries& s = runs[0].series;
  const double corner_t = s.at(corner_row, s.column("t"));
  const double half = 0.015 / speed;  // 1.5 cm of path either side of the corner
  const std::string in_window = fmt::format("(column('t') >= {} && column('t') <= {})", corner_t - half, corner_t + half);
  std::string b = kPrologue;
  b += fmt::format("set title {} noenhanced\n",
                   q(fmt::format("End-effector path in the x-y plane at the first corner (t = {:g} s)", corner_t) +
                     scene_title(runs)));
  b += "set xlabel 'x (mm)'\nset ylabel 'y (mm)'\nset size ratio -1\n";
  // Zoomed on the corner: 1 cm either side shows a millimetre overshoot.
  const double cx = 1000 * s.at(corner_row, s.column("ref_x")), cy = 1000 * s.at(corner_row, s.column("ref_y"));
  b += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\n", cx - 10, cx + 10, cy - 10, cy + 10);
  std::vector<std::string> items;
  for (size_t k = 0; k < runs.size(); ++k)
    items.push_back(fmt::format("{} using ({} ? 1000*column('ee_x') : NaN):(1000*column('ee_y')) lc {} lw 1.5 title {} noenhanced",
                                q(runs[k].series_file), in_window, k + 1, q(runs[k].label)));
  items.push_back(fmt::format("{} using ({} ? 1000*column('ref_x') : NaN):(1000*column('ref_y')) lc rgb 'black' dt 2 lw 2 "
                              "title 'desired'", q(runs[0].series_file), in_window));
  b += join_plot(items);
  return {"fig14_corner_xy", b};
}

// Running integral of the squared position error, written as data beside the script.
Figure squared_error_sum(const std::vector<RunData>& runs, const std::string& out_dir, std::vector<std::string>& data_files) {
  std::vector<double> peaks;
  for (const RunData& r : runs) peaks.push_back(peak_error(r));
  const std::vector<size_t> zoom = runs_to_zoom(peaks);
  std::string b = kPrologue;
  // A logarithmic axis when one run's error dwarfs another's: each curve stays readable.
  b += fmt::format("set title {} noenhanced\n", q("Accumulated squared position error" + scene_title(runs) +
                                                  (zoom.empty() ? "" : " (logarithmic axis)")));
  b += "set datafile separator whitespace\nset xlabel 't (s)'\nset ylabel '∫ |e|² dt (mm² s)'\n";
  if (!zoom.empty()) b += "set logscale y\nset format y '%g'\nset mytics 10\n";
  std::vector<std::string> items;
  for (size_t k = 0; k < runs.size(); ++k) {
    const TimeSeries& s = runs[k].series;
    const int t = s.column("t"), dp = s.column("dp");
    fmt::memory_buffer data;
    fmt::format_to(std::back_inserter(data), "# t (s)  integral of (1000 dp)^2 dt (mm^2 s), trapezoidal\n");
    double sum = 0;
    for (size_t row = 0; row < s.rows(); ++row) {
      if (row > 0) {
        const double e0 = 1000 * s.at(row - 1, dp), e1 = 1000 * s.at(row, dp);
        sum += 0.5 * (e0 * e0 + e1 * e1) * (s.at(row, t) - s.at(row - 1, t));
      }
      fmt::format_to(std::back_inserter(data), "{} {}\n", s.at(row, t), sum);
    }
    const std::string file = fmt::format("fig21_data_{}_{}.dat", k + 1, stem(runs[k].label));
    write_file(out_dir + "/" + file, fmt::to_string(data));
    data_files.push_back(file);
    items.push_back(fmt::format("{} {} using 1:2 lc {} lw 1.5 title {} noenhanced", q(file), every(static_cast<long>(s.rows())),
                                k + 1, q(runs[k].label)));
  }
  b += join_plot(items);
  return {"fig21_squared_error_sum", b};
}

// Every diag_* column, one panel each, stacked.
Figure diagnostics(const RunData& r, size_t k) {
  const size_t n = r.diag.size();
  std::string b = kPrologue;
  const double height_factor = std::max(1.0, n / 3.0);
  b += multiplot({static_cast<int>(n), 1, height_factor}, fmt::format("Controller diagnostics: {} ({})", r.label, r.scene)) +
       "unset key\n";
  for (size_t i = 0; i < n; ++i) {
    const auto unit = r.units.find(r.diag[i]);
    const bool has_unit = unit != r.units.end() && !unit->second.empty();
    b += fmt::format("set ylabel {} noenhanced\n", q(r.diag[i].substr(5) + (has_unit ? " (" + unit->second + ")" : "")));
    b += i + 1 == n ? "set xlabel 't (s)'\n" : "unset xlabel\n";
    // A constant column (e.g. a flag never raised) gets a range of its own: gnuplot would warn.
    const int c = r.series.column(r.diag[i]);
    double lo = 1e300, hi = -1e300;
    for (size_t row = 0; row < r.series.rows(); ++row)
      if (std::isfinite(r.series.at(row, c))) lo = std::min(lo, r.series.at(row, c)), hi = std::max(hi, r.series.at(row, c));
    b += lo == hi ? fmt::format("set yrange [{}:{}]\n", lo - 1, hi + 1) : "set yrange [*:*]\n";
    b += "plot " + run_line(r, k, "'t'", q(r.diag[i])) + "\n";
  }
  b += "unset multiplot\n";
  return {"diagnostics_" + stem(r.label), b, height_factor};
}

// gnuplot may exit 0 after a failed write: a PNG must end with its IEND chunk, an SVG with
// </svg>, a PDF with %%EOF.
bool complete_figure(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : 0;
  if (size < 16) return false;
  std::string tail(16, '\0');
  in.seekg(size - 16);
  in.read(tail.data(), 16);
  return tail.find(ends_with(path, ".png") ? "IEND" : ends_with(path, ".pdf") ? "%%EOF" : "</svg>") != std::string::npos;
}

// cairo stamps each PDF with the time it was drawn (and ignores SOURCE_DATE_EPOCH): blanked, with
// as many spaces, so that the file's offsets hold and the same runs give the same bytes.
void blank_pdf_creation_date(const std::string& path) {
  std::string pdf = read_whole_file(path);
  const std::string key = "/CreationDate (";
  const size_t at = pdf.find(key);
  if (at == std::string::npos) return;
  const size_t end = pdf.find(')', at);
  if (end == std::string::npos) return;
  std::fill(pdf.begin() + static_cast<std::ptrdiff_t>(at), pdf.begin() + static_cast<std::ptrdiff_t>(end) + 1, ' ');
  write_file(path, pdf);
}

}  // namespace

double reference_speed(const TimeSeries& s) {
  const int vx = s.column("ref_vx");
  double speed = 0;
  if (vx < 0) return speed;
  for (size_t row = 0; row < s.rows(); ++row)
    speed = std::max(speed, Eigen::Vector3d(s.at(row, vx), s.at(row, vx + 1), s.at(row, vx + 2)).norm());
  return speed;
}

std::string gnuplot_script_header(const std::string& writer) {
  return fmt::format("# Written by `{}`. Redraw with: gnuplot plots.gp (from any folder).\n"
                     "# Every file below is named relative to this script's folder, where gnuplot goes first.\n"
                     "if (strstrt(ARG0, '/') > 0) {{ d = ARG0; while (d[strlen(d):strlen(d)] ne '/') {{ d = d[1:strlen(d)-1] }}; cd d }}\n",
                     writer);
}

std::vector<std::string> figure_files(const std::string& stem) { return {stem + ".png", stem + ".svg", stem + ".pdf"}; }

std::string gnuplot_figure(const std::string& stem, int width, int height, const std::string& body) {
  // pngcairo draws at 72 pixels an inch: the PDF at width/72 inches looks like the PNG.
  return fmt::format("\n# ---- {0}\nset terminal pngcairo size {1},{2} noenhanced font 'DejaVu Sans,11'\nset output {3}\n{6}"
                     "unset output\n"
                     "set terminal svg size {1},{2} dynamic noenhanced font 'DejaVu Sans,11'\nset output {4}\n{6}unset output\n"
                     "set terminal pdfcairo size {7:.3f}in,{8:.3f}in noenhanced font 'DejaVu Sans,11'\nset output {5}\n{6}"
                     "unset output\n",
                     stem, width, height, q(stem + ".png"), q(stem + ".svg"), q(stem + ".pdf"), body, width / 72.0,
                     height / 72.0);
}

std::string gnuplot_string(const std::string& s) { return q(s); }

void run_gnuplot_script(const std::string& gnuplot, const std::string& dir, const std::string& script,
                        const std::vector<std::string>& figures) {
  const int status = run_child({gnuplot, script}, dir);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(fmt::format("gnuplot failed on {}/{} ({}); its message is above", dir, script,
                                         describe_status(status)));
  for (const std::string& f : figures)
    if (!complete_figure((fs::path(dir) / f).string()))
      throw std::runtime_error(fmt::format("gnuplot did not write {} completely (disk full?)", f));
  for (const std::string& f : figures)
    if (ends_with(f, ".pdf")) blank_pdf_creation_date((fs::path(dir) / f).string());
}

std::string find_plot_program(const PlotOptions& o) {
  const std::string gnuplot = find_executable(o.gnuplot);
  if (gnuplot.empty())
    throw InputError(fmt::format("'{}' not found on PATH: figures need gnuplot (Debian package gnuplot-nox)", o.gnuplot));
  return gnuplot;
}

PlotResult plot_runs(const std::vector<std::string>& run_dirs, const std::string& final_dir, const PlotOptions& o) {
  if (run_dirs.empty()) throw InputError("plot: give at least one run directory");
  std::vector<RunData> runs;
  for (const std::string& d : run_dirs) runs.push_back(load_run(d));
  const std::string gnuplot = find_plot_program(o);
  // The same controller from several directories: tell them apart in legends and file names.
  std::map<std::string, int> uses;
  for (const RunData& r : runs) ++uses[r.label];
  for (RunData& r : runs)
    if (uses[r.label] > 1) r.label += " (" + fs::path(r.dir).lexically_normal().string() + ")";
  Staged staged(final_dir, Staged::Kind::kDirectory);
  const std::string& out_dir = staged.path();
  for (RunData& r : runs) {
    r.series_file = fs::relative(r.series_file, out_dir).string();
    r.timing_file = fs::relative(r.timing_file, out_dir).string();
  }

  const size_t corner_row = first_corner(runs[0]);
  const double corner_t = corner_row > 0 ? runs[0].series.at(corner_row, runs[0].series.column("t")) : -1;
  const double speed = reference_speed(runs[0].series);
  auto any = [&](const char* column) {
    return std::any_of(runs.begin(), runs.end(), [&](const RunData& r) { return r.has(column); });
  };
  std::vector<std::string> data_files;
  std::vector<Figure> figures;
  figures.push_back(path_3d(runs));
  std::vector<double> peaks;
  for (const RunData& r : runs) peaks.push_back(peak_error(r));
  figures.push_back(three_axes("fig07_position_errors", "Position errors in Cartesian space", runs,
                               {"err_x", "err_y", "err_z"}, {"e_x (mm)", "e_y (mm)", "e_z (mm)"}, 1000, {},
                               runs_to_zoom(peaks)));
  figures.push_back(three_axes("fig08_ee_velocities", "End-effector velocities in Cartesian space", runs,
                               {"ee_vx", "ee_vy", "ee_vz"}, {"v_x (mm/s)", "v_y (mm/s)", "v_z (mm/s)"}, 1000,
                               {"ref_vx", "ref_vy", "ref_vz"}));
  figures.push_back(joint_velocities_voltages(runs));
  if (std::any_of(runs.begin(), runs.end(), [](const RunData& r) { return r.has_timing; })) figures.push_back(compute_time(runs));
  if (any("diag_cost")) figures.push_back(lyapunov(runs, corner_t, speed));
  if (any("diag_delta_v") || any("diag_bound")) figures.push_back(lyapunov_difference(runs, corner_t, speed));
  if (corner_row > 0 && speed > 0) figures.push_back(corner_xy(runs, corner_row, speed));
  figures.push_back(squared_error_sum(runs, out_dir, data_files));
  for (size_t k = 0; k < runs.size(); ++k)
    if (!runs[k].diag.empty()) figures.push_back(diagnostics(runs[k], k));
  std::set<std::string> names;  // the same run twice must not overwrite its own figure
  for (size_t i = 0; i < figures.size(); ++i)
    if (!names.insert(figures[i].name).second) names.insert(figures[i].name += fmt::format("_{}", i));

  // One script, each figure drawn three times: PNG, SVG and PDF.
  PlotResult result;
  const fs::path final_out(staged.final_path());
  std::string script = gnuplot_script_header("armsim plot") + "# Runs:";
  for (const RunData& r : runs) script += " " + fs::path(r.series_file).parent_path().string();
  script += "\n";
  for (const Figure& f : figures) {
    script += gnuplot_figure(f.name, static_cast<int>(o.width * f.width_factor), static_cast<int>(o.height * f.height_factor),
                             f.body);
    for (const std::string& file : figure_files(f.name)) result.figures.push_back(file);
  }
  write_file(out_dir + "/plots.gp", script);
  run_gnuplot_script(gnuplot, out_dir, "plots.gp", result.figures);
  for (std::string& f : result.figures) f = (final_out / f).string();
  staged.commit("armsim plot");
  result.script = (final_out / "plots.gp").string();
  return result;
}

}  // namespace armsim
