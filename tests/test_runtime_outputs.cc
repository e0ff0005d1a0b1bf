// Atomic, honest outputs (issue 8): bad input leaves nothing behind, a full disk leaves nothing
// half-written, an output directory armsim did not write is never touched, an old armsim
// output is replaced whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include <armsim/report/outputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"
#include "runtime.h"
#include <armsim/render/video_encoder.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/text.h>
#include <armsim/controllers/controller.h>
#include <fmt/format.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

TEST(RuntimeOutputs, SceneWarningsReachTheSummary) {
  Scene s = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  s.warnings = {"event at 99 s comes after the end (36 s)", "second warning"};
  RunOptions o;
  o.duration = 0.2;
  const nlohmann::json j = summary_json(run_scene(s, "ctc", o));
  EXPECT_EQ(j["warnings"], nlohmann::json(s.warnings));
  EXPECT_EQ(j["complete"], true);
}

// Beside each CSV of a run, NAME.columns.csv names every column in the CSV's order with a unit
// and a meaning: every built-in controller's diagnostics, the timing parts and the sensor columns
// of a scene with encoders (figure8) included.
TEST(RuntimeOutputs, EveryCsvColumnHasItsUnitBeside) {
  const std::string dir = test::temp_dir("columns");
  std::vector<std::string> controllers;
  for (const ControllerEntry& c : controller_registry())
    if (c.plugin.empty()) controllers.push_back(c.name);  // the built-in ones
  ASSERT_GE(controllers.size(), 6u);
  for (const std::string scene : {"rectangle", "figure8"})
    for (const std::string& c : controllers) {
      if (scene == "figure8" && c != "ctc") continue;
      const std::string out = dir + "/" + scene + "_" + c;
      const test::CommandResult r = test::run_armsim(fmt::format("run {} -c {} --duration 0.4 -q -o {}", scene, c, out));
      ASSERT_EQ(r.exit_code, 0) << r.output;
      for (const char* csv : {"timeseries", "timing"}) {
        std::ifstream data(out + "/" + csv + ".csv"), docs(out + "/" + csv + ".columns.csv");
        ASSERT_TRUE(docs.good()) << out << ": no " << csv << ".columns.csv";
        std::string header, line;
        std::getline(data, header);
        std::getline(docs, line);
        EXPECT_EQ(line, "column,unit,meaning");
        std::vector<std::string> columns = csv_fields(header), documented;
        while (std::getline(docs, line)) {
          const std::vector<std::string> f = csv_fields(line);
          ASSERT_EQ(f.size(), 3u) << line;
          EXPECT_FALSE(f[1].empty()) << c << ": " << f[0] << " has no unit";
          EXPECT_FALSE(f[2].empty()) << c << ": " << f[0] << " has no meaning";
          documented.push_back(f[0]);
        }
        EXPECT_EQ(documented, columns) << out << "/" << csv;
      }
      if (scene == "figure8") {
        EXPECT_NE(test::read_file(out + "/timeseries.columns.csv").find("\nqm1,rad,"), std::string::npos);
      }
    }
}

TEST(RuntimeOutputs, RefusesADirectoryArmsimDidNotWrite) {
  const std::string dir = test::temp_dir("cwd");
  fs::create_directories(dir + "/mine");
  std::ofstream(dir + "/mine/notes.txt") << "mine";
  const test::Outcome r = test::run_in(dir, "run rectangle -c ctc --duration 0.5 -q --out mine");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::tree(dir), (std::vector<std::string>{"mine", "mine/notes.txt"}));
}

TEST(RuntimeOutputs, ReplacesItsOwnOutputWholeButNotOnceTheUserAddedAFile) {
  const std::string dir = test::temp_dir("cwd");
  ASSERT_EQ(test::run_in(dir, "run rectangle -c ctc --duration 0.5 -q --out r").exit_code, 0);
  const test::Outcome again = test::run_in(dir, "run rectangle -c constant --duration 0.5 -q --out r");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/r/summary.json"))["controller"], "constant");
  EXPECT_EQ(test::tree(dir), (std::vector<std::string>{"r", "r/.armsim-output", "r/summary.json", "r/timeseries.columns.csv",
                                                        "r/timeseries.csv", "r/timing.columns.csv", "r/timing.csv"}));
  std::ofstream(dir + "/r/analysis.py") << "# mine";
  EXPECT_EQ(test::run_in(dir, "run rectangle -c ctc --duration 0.5 -q --out r").exit_code, 2);
  EXPECT_TRUE(fs::exists(dir + "/r/analysis.py"));
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/r/summary.json"))["controller"], "constant");
}

TEST(RuntimeOutputs, BadControllerTableIsCaughtBeforeAnyOutput) {
  const std::string dir = test::temp_dir("cwd");
  std::string scene = test::read_file(test::scene_copy("rectangle", "", dir, "typo.toml"));
  scene.replace(scene.find("prediction_horizon"), 18, "predicton_horizon");  // misspelt
  std::ofstream(dir + "/typo.toml") << scene;
  for (const std::string args : {"compare typo.toml --controllers ctc,nmpc -q --out new/c", "run typo.toml -c nmpc -q --out new/r",
                                 "render typo.toml --controllers ctc,nmpc -q --out new/v.mp4", "check typo.toml"}) {
    const test::Outcome r = test::run_in(dir, args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out << r.err;
    EXPECT_NE(r.err.find("predicton_horizon"), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(test::tree(dir), (std::vector<std::string>{"typo.toml"})) << args;
  }
}

TEST(RuntimeOutputs, CommandLineValuesAreCheckedBeforeAnyOutput) {
  const std::string dir = test::temp_dir("cwd");
  for (const std::string args : {"run rectangle --duration nan --out a/r", "run rectangle --duration 1e9 --out a/r",
                                 "run rectangle --duration -1 --out a/r", "compare rectangle --duration inf --out a/c",
                                 "compare rectangle --controllers ctc,ctc --out a/c",
                                 "render rectangle --duration nan --out a/v.mp4", "run rectangle --out $'a/r\\001'",
                                 "run rectangle --out $'a/r\\n'", "train rectangle --out a"}) {
    if (args == "train rectangle --out a") fs::create_directories(dir + "/a");
    const test::Outcome r = test::run_in(dir, args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out << r.err;
    EXPECT_EQ(test::tree(dir), args == "train rectangle --out a" ? std::vector<std::string>{"a"} : std::vector<std::string>{})
        << args;
  }
}

TEST(RuntimeOutputs, FullDiskDuringRunLeavesNothing) {
  const std::string dir = test::temp_dir("cwd");
  // 50 KiB: the time series of a whole rectangle run (about 1.4 MB) cannot be written.
  const test::Outcome r = test::run_in(dir, "run rectangle -c ctc -q --out deep/r", "ulimit -f 50;");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_EQ(test::tree(dir), std::vector<std::string>{}) << "parent directories it made are removed too";
}

TEST(RuntimeOutputs, FullDiskDuringCompareLeavesThePreviousOutput) {
  const std::string dir = test::temp_dir("cwd");
  ASSERT_EQ(test::run_in(dir, "compare rectangle --controllers ctc --duration 0.5 --no-figures -q --out c").exit_code, 0);
  const std::vector<std::string> before = test::tree(dir);
  const std::string table = test::read_file(dir + "/c/comparison.md");
  const test::Outcome r = test::run_in(dir, "compare rectangle --controllers ctc,constant --no-figures -q --out c",
                                       "ulimit -f 50;");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(test::tree(dir), before);
  EXPECT_EQ(test::read_file(dir + "/c/comparison.md"), table);
}

TEST(RuntimeOutputs, FullDiskDuringTrainingLeavesNoWeightsNorTables) {
  const std::string dir = test::temp_dir("cwd");
  const test::Outcome r = test::run_in(dir, "train circle --epochs 2 -q --out w/weights.json", "ulimit -f 4;");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_EQ(test::tree(dir), std::vector<std::string>{}) << r.err;
}

TEST(RuntimeOutputs, PlotRefusesADirectoryArmsimDidNotWrite) {
  const std::string dir = test::temp_dir("cwd");
  ASSERT_EQ(test::run_in(dir, "run rectangle -c ctc --duration 1 -q --out r").exit_code, 0);
  fs::create_directories(dir + "/figs");
  std::ofstream(dir + "/figs/keep.png") << "mine";
  const test::Outcome r = test::run_in(dir, "plot r --out figs");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::read_file(dir + "/figs/keep.png"), "mine");
  EXPECT_EQ(test::tree(dir + "/figs"), std::vector<std::string>{"keep.png"});
  ASSERT_EQ(test::run_in(dir, "plot r --out figs2").exit_code, 0);
  EXPECT_EQ(test::run_in(dir, "plot r --out figs2").exit_code, 0) << "its own output is replaced";
  EXPECT_TRUE(test::partials(dir).empty());
}

TEST(RuntimeOutputs, FullDiskDuringPlotLeavesNothing) {
  const std::string dir = test::temp_dir("cwd");
  ASSERT_EQ(test::run_in(dir, "run rectangle -c ctc --duration 2 -q --out r").exit_code, 0);
  // 40 KiB: the script and data fit, not every figure; gnuplot's own exit status is not trusted.
  const test::Outcome r = test::run_in(dir, "plot r --out figs", "ulimit -f 40;");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/figs"));
  EXPECT_TRUE(test::partials(dir).empty());
}

TEST(RuntimeOutputs, FullDiskDuringVideoLeavesNothing) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("ffmpeg") && test::have_tool("ffprobe"), "no ffmpeg/ffprobe (Debian package ffmpeg)");
  const std::string dir = test::temp_dir("cwd");
  // 20 KiB: less than the 2-second clip; ffmpeg may still exit 0 ("Error writing trailer").
  const test::Outcome r = test::run_in(
      dir, "render rectangle --controllers ctc --duration 2 --width 320 --height 240 -q --out v/clip.mp4", "ulimit -f 20;");
  EXPECT_NE(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::tree(dir), std::vector<std::string>{}) << r.err;
}

TEST(RuntimeOutputs, VideoIsCheckedAndRenamedOnlyWhenComplete) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("ffmpeg") && test::have_tool("ffprobe"), "no ffmpeg/ffprobe (Debian package ffmpeg)");
  const std::string dir = test::temp_dir("cwd");
  const test::Outcome r =
      test::run_in(dir, "render rectangle --controllers ctc --duration 1 --width 160 --height 120 -q --out clip.mp4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::tree(dir), std::vector<std::string>{"clip.mp4"});
  EXPECT_EQ(probe_video_frames(dir + "/clip.mp4"), 25);
}

TEST(RuntimeOutputs, FiguresStayUsableWhenTheirDirectoryMoves) {
  const std::string dir = test::temp_dir("cwd");
  ASSERT_EQ(test::run_in(dir, "compare rectangle --controllers ctc --duration 2 -q --out c").exit_code, 0);
  EXPECT_TRUE(test::partials(dir).empty());
  fs::rename(dir + "/c", dir + "/moved");
  const test::CommandResult redraw = test::run_command("cd " + dir + "/moved/figures && gnuplot plots.gp 2>&1");
  EXPECT_EQ(redraw.exit_code, 0) << redraw.output;
}

TEST(RuntimeOutputs, ListReportsABrokenSceneAndGoesOn) {
  const std::string dir = test::temp_dir("cwd");
  fs::create_directories(dir + "/models/scenes");
  test::scene_copy("rectangle", "", dir + "/models/scenes", "good.toml");
  std::ofstream(dir + "/models/scenes/broken.toml") << "name = \"broken\"\nmodel = [1, 2\n";
  const test::Outcome r = test::run_in(dir, "list");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.out.find("INVALID"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rectangle"), std::string::npos) << r.out;  // good.toml's name
  EXPECT_NE(r.out.find("nmpc"), std::string::npos) << r.out;       // controllers still listed
}

}  // namespace
}  // namespace armsim
