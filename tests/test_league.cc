// The league (src/report/league.h, `armsim league`): ranks by hand-made figures, and the CLI's
// runs are those of `armsim run`, whatever the number of jobs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <armsim/report/league.h>
#include <armsim/report/metric_table.h>
#include "support.h"

namespace armsim {
namespace {

RunResult with_mse(double mse, double real_time_factor = 100, bool complete = true) {
  RunResult r;
  r.metrics.mse_after_reach_mm2 = mse;
  r.sim_time = real_time_factor;
  r.wall_time = 1;
  r.complete = complete;
  return r;
}

// Three controllers on three scenes: ties share the better rank, no value ranks last, a failed
// run ranks last whatever its figures, and a higher-is-better metric ranks the other way.
League three_by_three() {
  League l;
  l.scenes = {{"a", "", ""}, {"b", "", ""}, {"c", "", ""}};
  l.controllers = {"x", "y", "z"};
  l.runs = {with_mse(1.0, 300), with_mse(2.0, 200), with_mse(NAN, 100),    // a
            with_mse(5.0, 100), with_mse(5.0, 100), with_mse(0.1, 100, false),  // b: z failed
            with_mse(NAN), with_mse(NAN), with_mse(NAN)};                  // c: nobody reaches
  return l;
}

TEST(League, RanksTiesShareTheBetterRankMissingAndFailedRankLast) {
  const League l = three_by_three();
  const MetricColumn& mse = metric_column("mse_after_reach_mm2");
  EXPECT_EQ(league_ranks(l, 0, mse), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(league_ranks(l, 1, mse), (std::vector<int>{1, 1, 3}));
  EXPECT_EQ(league_ranks(l, 2, mse), (std::vector<int>{0, 0, 0})) << "no value anywhere: not ranked";
  const std::vector<LeagueStanding> st = league_standings(l, mse);
  EXPECT_DOUBLE_EQ(st[0].mean_rank, 1.0);
  EXPECT_DOUBLE_EQ(st[1].mean_rank, 1.5);
  EXPECT_DOUBLE_EQ(st[2].mean_rank, 3.0);
  EXPECT_EQ(st[0].wins, 2);
  EXPECT_EQ(st[1].wins, 1);
  EXPECT_EQ(st[2].wins, 0);
  EXPECT_EQ(st[0].scenes, 2);
  // Real-time factor: higher is better.
  EXPECT_EQ(league_ranks(l, 0, metric_column("real_time_factor")), (std::vector<int>{1, 2, 3}));
  const std::string md = league_markdown(l);
  EXPECT_NE(md.find("| a | **1** | 2 | n/a |"), std::string::npos) << md;
  EXPECT_NE(md.find("| b | **5** | **5** | FAILED |"), std::string::npos) << md;
  const nlohmann::json j = league_json(l);
  EXPECT_EQ(j["metrics"]["mse_after_reach_mm2"]["ranks"]["b"]["y"], 1);
  EXPECT_TRUE(j["metrics"]["mse_after_reach_mm2"]["ranks"]["c"]["x"].is_null());
  EXPECT_EQ(j["metrics"]["mse_after_reach_mm2"]["standings"]["x"]["wins"], 2);
}

TEST(League, CliRunsAreThoseOfArmsimRunWhateverTheJobs) {
  const std::string dir = test::temp_dir("league_cli");
  const std::string common = " rectangle circle --controllers ctc,constant --duration 4 -q";
  const test::CommandResult two = test::run_armsim("league" + common + " -j 2 --out " + dir + "/j2");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  const test::CommandResult one = test::run_armsim("league" + common + " -j 1 --no-figures --out " + dir + "/j1");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const test::CommandResult alone = test::run_armsim("run circle -c ctc --duration 4 -q --out " + dir + "/alone");
  ASSERT_EQ(alone.exit_code, 0) << alone.output;
  EXPECT_EQ(test::read_file(dir + "/j2/circle/ctc/timeseries.csv"), test::read_file(dir + "/alone/timeseries.csv"));
  EXPECT_EQ(test::read_file(dir + "/j1/circle/ctc/timeseries.csv"), test::read_file(dir + "/j2/circle/ctc/timeseries.csv"));
  const nlohmann::json league = nlohmann::json::parse(test::read_file(dir + "/j2/league.json"));
  ASSERT_EQ(league["runs"].size(), 4u);
  for (const nlohmann::json& run : league["runs"]) {
    const std::string at = dir + "/j2/" + run["scene"].get<std::string>() + "/" + run["controller"].get<std::string>();
    nlohmann::json on_disk = nlohmann::json::parse(test::read_file(at + "/summary.json"));
    EXPECT_EQ(on_disk["mse_after_reach_mm2"], run["mse_after_reach_mm2"]) << at;
    EXPECT_EQ(on_disk["transition_time_s"], run["transition_time_s"]) << at;
  }
  // ctc reaches both paths within 4 s, `constant` neither: ctc wins the MSE on both scenes.
  EXPECT_EQ(league["metrics"]["mse_after_reach_mm2"]["standings"]["ctc"]["wins"], 2);
  EXPECT_EQ(league["metrics"]["mse_after_reach_mm2"]["standings"]["constant"]["mean_rank"], 2.0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/j2/figures/league_mse.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/j2/figures/league_pareto.png"));  // both scenes state a limit
  EXPECT_TRUE(std::filesystem::exists(dir + "/j2/figures/league.gp"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/j1/figures"));
  EXPECT_NE(two.output.find("## League: 2 scenes x 2 controllers"), std::string::npos) << two.output;
}

// A scene with a limit where no run reaches the path still gets its (empty) Pareto panel:
// gnuplot cannot autoscale a panel without markers.
TEST(League, ParetoFigureIsDrawnWhenNoRunReachesThePath) {
  const std::string dir = test::temp_dir("league_pareto");
  const test::CommandResult r = test::run_armsim("league rectangle --controllers constant --duration 1 -q --out " + dir + "/out");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/figures/league_pareto.png"));
  EXPECT_NE(test::read_file(dir + "/out/figures/league.gp").find("no run reached the path"), std::string::npos);
}

TEST(League, BadInputExitsTwoAndWritesNothing) {
  const std::string dir = test::temp_dir("league_bad");
  for (const std::string& args : {std::string("rectangle --controllers ctc,nosuch"), std::string("rectangle --controllers ctc,ctc"),
                                  std::string("nosuchscene --controllers ctc"), std::string("rectangle -j 0")}) {
    const test::CommandResult r = test::run_armsim("league " + args + " -q --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/out")) << args;
  }
  // Two scene files with one name would write into one directory.
  const std::string copy = test::write_temp_file("league_copy.toml", test::shipped_scene_text("rectangle"));
  const test::CommandResult r = test::run_armsim("league rectangle " + copy + " --controllers ctc -q --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("field 'name'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out"));
}

}  // namespace
}  // namespace armsim
