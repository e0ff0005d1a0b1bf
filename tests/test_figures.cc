// The figures as a reader gets them: every figure in PNG, SVG and PDF, the same bytes twice,
// plots.gp redrawing them from any folder, a zoomed panel and a logarithmic axis when one
// controller's error dwarfs the others', legends outside the data.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include <armsim/core/subprocess.h>
#include <armsim/core/staging.h>
#include <armsim/report/outputs.h>

#include "support.h"

namespace armsim {
namespace {
namespace fs = std::filesystem;


// The figure files (PNG, SVG, PDF) of a folder, by name.
std::vector<std::string> figure_files_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".png" || ext == ".svg" || ext == ".pdf") out.push_back(e.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// One figure's commands in plots.gp (its PNG pass): from its "# ---- NAME" line to the next.
std::string script_section(const std::string& script, const std::string& figure) {
  const size_t at = script.find("# ---- " + figure + "\n");
  if (at == std::string::npos) return "";
  return script.substr(at, script.find("set terminal svg", at) - at);
}

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A copy of run `from` whose position errors are `factor` times larger, named `label`: a
// controller that dwarfs the other.
void scaled_error_run(const std::string& from, const std::string& to, const std::string& label, double factor) {
  fs::create_directories(to);
  TimeSeries s = read_series_csv(from + "/timeseries.csv");
  for (const char* c : {"err_x", "err_y", "err_z", "dp"}) {
    const int col = s.column(c);
    for (size_t row = 0; row < s.rows(); ++row) s.values[row * s.columns.size() + col] *= factor;
  }
  std::string csv;
  for (size_t c = 0; c < s.columns.size(); ++c) csv += (c ? "," : "") + s.columns[c];
  csv += "\n";
  for (size_t row = 0; row < s.rows(); ++row) {
    for (size_t c = 0; c < s.columns.size(); ++c) csv += fmt::format("{}{}", c ? "," : "", s.at(row, c));
    csv += "\n";
  }
  write_file(to + "/timeseries.csv", csv);
  std::string summary = test::read_file(from + "/summary.json");
  summary = std::regex_replace(summary, std::regex("\"controller\": \"[^\"]*\""), "\"controller\": \"" + label + "\"");
  write_file(to + "/summary.json", summary);
}

// Two short runs per test, in the test's own folder (CTest runs the tests at once).
class Figures : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::temp_dir("figures");
    for (const char* c : {"ctc", "pid"})
      ASSERT_EQ(test::run_armsim(fmt::format("run rectangle -c {} --duration 3 -q -o {}/{}", c, dir_, c)).exit_code, 0);
  }
  std::string dir_;
};

TEST_F(Figures, EveryFigureInPngSvgAndPdfTheSameBytesTwice) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  for (const char* out : {"a", "b"}) {
    const test::CommandResult r = test::run_armsim(fmt::format("plot {0}/ctc {0}/pid --out {0}/{1}", dir_, out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(r.output.find("arning"), std::string::npos) << "gnuplot warned:\n" << r.output;
  }
  const std::vector<std::string> files = figure_files_in(dir_ + "/a");
  std::set<std::string> stems;
  for (const std::string& f : files) stems.insert(fs::path(f).stem().string());
  ASSERT_GE(stems.size(), 8u);
  for (const std::string& stem : stems) {
    for (const char* ext : {".png", ".svg", ".pdf"}) {
      const std::string name = stem + ext;
      ASSERT_TRUE(fs::exists(dir_ + "/a/" + name)) << name << " missing";
      const std::string a = test::read_file(dir_ + "/a/" + name), b = test::read_file(dir_ + "/b/" + name);
      EXPECT_TRUE(a == b) << name << ": two plots of the same runs differ";
    }
    const std::string pdf = test::read_file(dir_ + "/a/" + stem + ".pdf");
    EXPECT_EQ(pdf.substr(0, 5), "%PDF-") << stem;
    EXPECT_EQ(pdf.find("/CreationDate"), std::string::npos) << stem << ": the drawing time is stamped in";
    EXPECT_GT(pdf.size(), 2000u) << stem;
  }
}

// plots.gp names its files relative to its folder and goes there first: gnuplot redraws every
// figure from another working directory, to the same PNG bytes.
TEST_F(Figures, ScriptRedrawsFromAnotherFolder) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  const test::CommandResult r = test::run_armsim(fmt::format("plot {0}/ctc {0}/pid --out {0}/moved/figs", dir_));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Move the runs and their figures together, then redraw from elsewhere.
  fs::create_directories(dir_ + "/moved");
  fs::copy(dir_ + "/ctc", dir_ + "/moved/ctc");
  fs::copy(dir_ + "/pid", dir_ + "/moved/pid");
  fs::rename(dir_ + "/moved", dir_ + "/elsewhere");
  const std::string figs = dir_ + "/elsewhere/figs";
  const std::string script = test::read_file(figs + "/plots.gp");
  EXPECT_EQ(script.find(dir_), std::string::npos) << "plots.gp names an absolute path";
  std::map<std::string, std::string> before;
  for (const std::string& f : figure_files_in(figs)) {
    if (fs::path(f).extension() == ".png") before[f] = test::read_file(figs + "/" + f);
    fs::remove(figs + "/" + f);
  }
  ASSERT_FALSE(before.empty());
  const std::string other = test::temp_dir("figures_cwd");
  const test::CommandResult redraw = test::run_command("cd " + other + " && gnuplot " + figs + "/plots.gp 2>&1");
  ASSERT_EQ(redraw.exit_code, 0) << redraw.output;
  for (const auto& [name, bytes] : before) EXPECT_TRUE(test::read_file(figs + "/" + name) == bytes) << name;
  EXPECT_TRUE(figure_files_in(other).empty()) << "figures were written into the working directory";
  EXPECT_EQ(figure_files_in(figs).size(), 3 * before.size());
}

// A controller whose error is 50 times another's: fig. 7 gets a second column zoomed to the
// better one (the dwarfing run drawn in the first column only), fig. 21 a logarithmic axis; two
// comparable controllers keep one column and a linear axis.
TEST_F(Figures, DwarfedControllersGetAZoomedPanelAndALogAxis) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  scaled_error_run(dir_ + "/ctc", dir_ + "/collapsed", "collapsing", 50);
  scaled_error_run(dir_ + "/ctc", dir_ + "/close", "close", 3);
  const struct {
    std::string other, out;
    bool dwarfed;
  } cases[] = {{"collapsed", "dwarfed", true}, {"close", "comparable", false}};
  for (const auto& c : cases) {
    const test::CommandResult r = test::run_armsim(fmt::format("plot {0}/ctc {0}/{1} --out {0}/{2}", dir_, c.other, c.out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(r.output.find("arning"), std::string::npos) << "gnuplot warned:\n" << r.output;
    const std::string script = test::read_file(dir_ + "/" + c.out + "/plots.gp");
    const std::string fig07 = script_section(script, "fig07_position_errors");
    const std::string fig21 = script_section(script, "fig21_squared_error_sum");
    ASSERT_FALSE(fig07.empty() || fig21.empty());
    EXPECT_EQ(fig07.find("layout 3,2") != std::string::npos, c.dwarfed) << c.out;
    EXPECT_EQ(fig21.find("set logscale y") != std::string::npos, c.dwarfed) << c.out;
    EXPECT_EQ(count(fig07, "'../ctc/timeseries.csv'"), c.dwarfed ? 6u : 3u) << c.out;
    EXPECT_EQ(count(fig07, "'../" + c.other + "/timeseries.csv'"), 3u) << c.out;
    if (c.dwarfed) {
      EXPECT_NE(fig07.find("zoomed to ctc"), std::string::npos);
      EXPECT_NE(test::read_file(dir_ + "/" + c.out + "/fig21_squared_error_sum.svg").find("logarithmic axis"), std::string::npos);
    }
  }
}

// The legend stands right of the data area in every figure: its left edge (screen fraction)
// past the right margin of the data, in one-panel figures and multiplots alike.
TEST_F(Figures, LegendsStandOutsideTheData) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  const test::CommandResult r = test::run_armsim(fmt::format("plot {0}/ctc {0}/pid --out {0}/legends", dir_));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string script = test::read_file(dir_ + "/legends/plots.gp");
  const std::regex key(R"(set key at screen ([0-9.]+), screen)"), margin(R"(set rmargin at screen ([0-9.]+))"),
      layout(R"(margins [0-9.]+,([0-9.]+),)");
  int keys = 0;
  for (auto it = std::sregex_iterator(script.begin(), script.end(), key); it != std::sregex_iterator(); ++it) {
    ++keys;
    const double key_left = std::stod((*it)[1]);
    // The data's right edge set after this key line, for the figure it belongs to.
    const std::string rest = script.substr(it->position(), 2000);
    for (const std::regex& right : {margin, layout}) {
      std::smatch m;
      if (std::regex_search(rest, m, right)) {
        EXPECT_GT(key_left, std::stod(m[1])) << "a legend over the data";
      }
    }
  }
  EXPECT_GE(keys, 8);
  // Every length in the workspace figure is in mm, like the others.
  const std::string svg = test::read_file(dir_ + "/legends/fig06_path_3d.svg");
  for (const char* label : {"x (mm)", "y (mm)", "z (mm)"}) EXPECT_NE(svg.find(label), std::string::npos) << label;
  EXPECT_EQ(svg.find("(m)<"), std::string::npos);
}

}  // namespace
}  // namespace armsim
