// The command line end to end: list, check, run and compare write what they promise.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <armsim/core/version.h>
#include "support.h"

namespace armsim {
namespace {

TEST(Cli, ListNamesScenesAndControllers) {
  const test::CommandResult r = test::run_armsim("list");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"rectangle", "circle", "ctc", "nmpc", "nmpc-model"})
    EXPECT_NE(r.output.find(name), std::string::npos) << name << "\n" << r.output;
}

// --version: the library's version and revision (the same strings the build wrote) and the MuJoCo
// that is linked, whatever command line follows; exit 0.
TEST(Cli, VersionNamesArmsimItsRevisionAndMujoco) {
  const test::CommandResult r = test::run_armsim("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.output, fmt::format("armsim {} (git {}), MuJoCo {}\n", version(), git_revision(), mj_versionString()));
  EXPECT_NE(std::string(git_revision()), "");
}

TEST(Cli, CheckReportsFeasibility) {
  const test::CommandResult r = test::run_armsim("check circle");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("25.00-50.00 s, event at 25 s: payload 8 kg: voltages"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("INFEASIBLE"), std::string::npos) << r.output;
}

TEST(Cli, RunWritesTheTimeSeriesAndASummary) {
  const std::string out = test::temp_dir("run");
  const test::CommandResult r = test::run_armsim("run rectangle -c ctc --duration 3 -q --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rectangle / ctc"), std::string::npos);
  const std::string csv = test::read_file(out + "/timeseries.csv");
  EXPECT_EQ(csv.rfind("t,q1,q2,q3,qd1", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 301);  // header + 0..3 s every 10 ms
  const auto summary = nlohmann::json::parse(test::read_file(out + "/summary.json"));
  for (const char* key : {"scene", "controller", "transition_time_s", "mse_after_reach_mm2", "rmse_after_reach_mm",
                          "max_error_after_reach_mm", "step_time_us", "sample_time_s", "sim_time_s", "wall_time_s"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_EQ(summary["controller"], "ctc");
  EXPECT_DOUBLE_EQ(summary["sim_time_s"].get<double>(), 3.0);
  EXPECT_TRUE(summary["step_time_us"].contains("median") && summary["step_time_us"].contains("p99"));
  EXPECT_EQ(summary["armsim"], nlohmann::json({{"version", version()}, {"git_revision", git_revision()},
                                               {"mujoco", mj_versionString()}}));
  // The files' SHA-256, against coreutils' sha256sum.
  const std::string sums = test::run_command("sha256sum " + test::source_path("models/scenes/rectangle.toml") + " " +
                                             test::source_path("models/arm3.xml")).output;
  EXPECT_EQ(sums.substr(0, 64), summary["scene_sha256"].get<std::string>());
  EXPECT_EQ(sums.substr(sums.find('\n') + 1, 64), summary["model_sha256"].get<std::string>());
}

TEST(Cli, CompareWritesTableFiveForEachController) {
  const std::string out = test::temp_dir("compare");
  const test::CommandResult r = test::run_armsim("compare circle --controllers nmpc,ctc --duration 4 -q --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| Performance factor | nmpc | ctc | nmpc/ctc |"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Mean of squared errors after reaching the path"), std::string::npos);
  EXPECT_NE(r.output.find("Transition time"), std::string::npos);
  for (const char* f : {"nmpc/timeseries.csv", "ctc/summary.json", "comparison.md", "comparison.json"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  const auto j = nlohmann::json::parse(test::read_file(out + "/comparison.json"));
  EXPECT_EQ(j["runs"].size(), 2u);
  EXPECT_TRUE(j.contains("paper_table5"));
}

// Progress into a file or a pipe comes as whole lines (no carriage returns), few of them, and ends
// with each network's last epoch; on a terminal it is one line redrawn.
TEST(Cli, ProgressIntoAFileIsWholeLines) {
  const std::string out = test::temp_dir("train_progress");
  const test::CommandResult r = test::run_armsim("train rectangle --epochs 40 --out " + out + "/w.json 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << r.output;
  EXPECT_LT(std::count(r.output.begin(), r.output.end(), '\n'), 40) << r.output;
  for (int i = 1; i <= 6; ++i)
    EXPECT_NE(r.output.find(fmt::format("({}/6) epoch", i)), std::string::npos) << i << "\n" << r.output;
}

TEST(Cli, HelpExplainsEveryCommand) {
  const test::CommandResult r = test::run_armsim("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* c : {"list", "check", "run", "compare", "Exit codes"}) EXPECT_NE(r.output.find(c), std::string::npos) << c;
  EXPECT_EQ(test::run_armsim("").exit_code, 2);  // no command
  EXPECT_EQ(test::run_armsim("frobnicate").exit_code, 2);
}

}  // namespace
}  // namespace armsim
