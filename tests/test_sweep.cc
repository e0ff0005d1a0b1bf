// Sweeps (src/sim/sweep.h, armsim sweep / merge) and controller variants: cases reproducible from
// their index and seed, each case's written scene rerunning to the same numbers, shards and
// resumed sweeps merging to the unsharded sweep's bytes, and bad specs refused before any output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <csignal>
#include <set>

#include <armsim/config/config.h>
#include <armsim/core/errors.h>
#include <armsim/sim/sweep.h>
#include "support.h"
#include "runtime.h"

namespace armsim {
namespace {
namespace fs = std::filesystem;

const std::string kSmall = test::source_path("tests/data/sweep_small.toml");

std::string spec_file(const std::string& name, const std::string& body) {
  return test::write_temp_file(name, "name = \"t\"\nscene = \"" + test::source_path("models/scenes/rectangle.toml") +
                                         "\"\ncontrollers = [\"ctc\"]\nduration_s = 2.0\n" + body);
}

TEST(Sweep, AGridEnumeratesEveryCombinationOnceLastVariableFastest) {
  const SweepSpec s = load_sweep_spec(spec_file("grid.toml",
      "[[vary]]\nkey = \"path.speed_mps\"\nvalues = [0.01, 0.02]\n"
      "[[vary]]\nkey = \"initial_q_deg[2]\"\nrange = [-80.0, -70.0, 3]\n"));
  ASSERT_EQ(s.cases, 6u);
  std::set<std::vector<std::string>> seen;
  for (size_t i = 0; i < s.cases; ++i) seen.insert(sweep_case_values(s, i));
  EXPECT_EQ(seen.size(), 6u);
  EXPECT_EQ(sweep_case_values(s, 0), (std::vector<std::string>{"0.01", "-80.0"}));
  EXPECT_EQ(sweep_case_values(s, 1), (std::vector<std::string>{"0.01", "-75.0"}));
  EXPECT_EQ(sweep_case_values(s, 5), (std::vector<std::string>{"0.02", "-70.0"}));
  EXPECT_EQ(sweep_case_overrides(s, 4).back(), "initial_q_deg[2]=-75.0");
}

// A range's points are the decimals the user means (0.8 + 0.4 * 3 / 4 is 1.1000000000000001 in
// doubles), and still evenly spaced where no short decimal is near (a third of 1).
TEST(Sweep, RangePointsAreTheShortestDecimalsNearTheGrid) {
  const SweepSpec s = load_sweep_spec(spec_file("range.toml",
      "[[vary]]\nkey = \"path.speed_mps\"\nrange = [0.8, 1.2, 5]\n"
      "[[vary]]\nkey = \"initial_q_deg[2]\"\nrange = [0.0, 1.0, 4]\n"));
  std::vector<std::string> speeds, angles;
  for (size_t i = 0; i < s.cases; ++i) {
    const std::vector<std::string> v = sweep_case_values(s, i);
    if (i % 4 == 0) speeds.push_back(v[0]);
    if (i < 4) angles.push_back(v[1]);
  }
  EXPECT_EQ(speeds, (std::vector<std::string>{"0.8", "0.9", "1.0", "1.1", "1.2"}));
  ASSERT_EQ(angles.size(), 4u);
  EXPECT_EQ(angles[0], "0.0");
  EXPECT_DOUBLE_EQ(std::stod(angles[1]), 1.0 / 3);
  EXPECT_DOUBLE_EQ(std::stod(angles[2]), 2.0 / 3);
  EXPECT_EQ(angles[3], "1.0");
}

TEST(Sweep, RandomCasesDependOnTheirIndexAndSeedAloneAndFollowTheirDistributions) {
  const std::string body = "sampling = \"random\"\ncases = 4000\n"
                           "[[vary]]\nkey = \"path.speed_mps\"\nuniform = [0.01, 0.03]\n"
                           "[[vary]]\nkey = \"initial_q_deg[0]\"\nnormal = [-8.0, 2.0]\n"
                           "[[vary]]\nkey = \"elbow\"\nvalues = [\"up\", \"down\"]\n";
  const SweepSpec a = load_sweep_spec(spec_file("r1.toml", "seed = 5\n" + body));
  const SweepSpec b = load_sweep_spec(spec_file("r2.toml", "seed = 6\n" + body));
  EXPECT_EQ(sweep_case_values(a, 1234), sweep_case_values(a, 1234));
  EXPECT_NE(sweep_case_values(a, 1234), sweep_case_values(b, 1234));
  EXPECT_NE(sweep_case_values(a, 1234), sweep_case_values(a, 1235));
  // Moments against the distributions' own: mean and variance within 5 standard errors.
  double su = 0, suu = 0, sn = 0, snn = 0;
  int up = 0;
  const double n = static_cast<double>(a.cases);
  for (size_t i = 0; i < a.cases; ++i) {
    const std::vector<std::string> v = sweep_case_values(a, i);
    const double u = std::stod(v[0]), g = std::stod(v[1]);
    ASSERT_GE(u, 0.01);
    ASSERT_LT(u, 0.03);
    su += u, suu += u * u, sn += g, snn += g * g;
    up += v[2].find("up") != std::string::npos;
  }
  const double uniform_sd = 0.02 / std::sqrt(12.0);
  EXPECT_NEAR(su / n, 0.02, 5 * uniform_sd / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(suu / n - (su / n) * (su / n)), uniform_sd, 5 * uniform_sd / std::sqrt(2 * n));
  EXPECT_NEAR(sn / n, -8.0, 5 * 2.0 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(snn / n - (sn / n) * (sn / n)), 2.0, 5 * 2.0 / std::sqrt(2 * n));
  EXPECT_NEAR(up / n, 0.5, 5 * 0.5 / std::sqrt(n));
}

TEST(Sweep, ShardsAreIndicesModuloN) {
  EXPECT_EQ(parse_shard("2/5"), (std::pair<size_t, size_t>{2, 5}));
  for (const char* bad : {"5/5", "1", "a/2", "-1/2", "0/0", "1/2/3", ""})
    EXPECT_THROW(parse_shard(bad), InputError) << bad;
}

// Every row of results.csv, and the report, byte for byte: the way the cases were split never shows.
void expect_same_merge(const std::string& a, const std::string& b) {
  for (const char* f : {"results.csv", "report/report.json", "report/report.md", "report/report.csv"})
    EXPECT_EQ(test::read_file(a + "/" + f), test::read_file(b + "/" + f)) << f;
}

TEST(SweepCli, ShardedAndResumedSweepsMergeToTheUnshardedBytes) {
  const std::string dir = test::temp_dir("sweep_shards");
  const std::string common = " --no-figures -q --jobs 2";
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " --out " + dir + "/whole" + common).exit_code, 0);
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " --out " + dir + "/split --shard 1/2" + common).exit_code, 0);
  const test::CommandResult early = test::run_armsim("merge " + dir + "/split --no-figures -q");
  EXPECT_EQ(early.exit_code, 1) << early.output;
  EXPECT_NE(early.output.find("have no result yet"), std::string::npos) << early.output;
  const test::CommandResult other_shard = test::run_armsim("sweep " + kSmall + " --out " + dir + "/split --shard 0/2" + common);
  ASSERT_EQ(other_shard.exit_code, 0) << other_shard.output;
  ASSERT_EQ(test::run_armsim("merge " + dir + "/split --no-figures -q").exit_code, 0);
  expect_same_merge(dir + "/whole", dir + "/split");

  // Resumed: some results gone (as after an interruption), the rest kept and not redone.
  fs::copy(dir + "/whole", dir + "/resumed", fs::copy_options::recursive);
  fs::remove(dir + "/resumed/cases/000001/pid.json");
  fs::remove(dir + "/resumed/cases/000003/ctc.json");
  fs::remove(dir + "/resumed/results.csv");
  const std::string kept = test::read_file(dir + "/resumed/cases/000000/ctc.json");
  const test::CommandResult again = test::run_armsim("sweep " + kSmall + " --out " + dir + "/resumed" + common);
  EXPECT_EQ(again.exit_code, 2) << "results exist: --resume is needed\n" << again.output;
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " --out " + dir + "/resumed --resume" + common).exit_code, 0);
  EXPECT_EQ(test::read_file(dir + "/resumed/cases/000000/ctc.json"), kept) << "a finished run was redone";
  expect_same_merge(dir + "/whole", dir + "/resumed");
}

TEST(SweepCli, AnInterruptedSweepResumesToTheUninterruptedBytes) {
  const std::string dir = test::temp_dir("sweep_interrupted");
  // The small sweep with longer runs, so that the signal lands between its first and last result.
  std::string text = test::read_file(kSmall);
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("duration_s = 3.0", "duration_s = 20.0");
  replace("\"../../models/scenes/rectangle.toml\"", "\"" + test::source_path("models/scenes/rectangle.toml") + "\"");
  const std::string spec = test::write_temp_file("long.toml", text);
  const std::string out = dir + "/s";
  const test::Outcome stopped = test::run_and_signal(dir, {"sweep", spec, "--out", out, "-j", "1", "-q", "--no-figures"},
                                                     SIGINT, out + "/cases/000000/ctc.json", 0.0);
  ASSERT_EQ(stopped.exit_code, 130) << stopped.err;
  EXPECT_NE(stopped.err.find("--resume"), std::string::npos) << stopped.err;
  EXPECT_TRUE(test::partials(out).empty());
  EXPECT_FALSE(fs::exists(out + "/results.csv")) << "no table from a partial sweep";
  size_t results = 0;
  for (const auto& e : fs::recursive_directory_iterator(out + "/cases"))
    results += e.path().extension() == ".json" && e.path().filename() != "case.json";
  EXPECT_GE(results, 1u);
  EXPECT_LT(results, 10u) << "the signal came after the last run: nothing was interrupted";
  ASSERT_EQ(test::run_armsim("sweep " + spec + " --out " + out + " --resume -q --no-figures").exit_code, 0);
  ASSERT_EQ(test::run_armsim("sweep " + spec + " --out " + dir + "/whole -q --no-figures").exit_code, 0);
  expect_same_merge(dir + "/whole", out);
}

TEST(SweepCli, EachCaseIsWrittenAsASceneThatRerunsAloneToTheSameNumbers) {
  const std::string dir = test::temp_dir("sweep_rerun");
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " --out " + dir + "/s --series --no-figures -q").exit_code, 0);
  const std::string cased = dir + "/s/cases/000002";
  // Run from elsewhere, so that relative file names in the written scene would fail.
  const test::CommandResult r =
      test::run_command("cd / && " + std::string(ARMSIM_BINARY) + " run " + cased + "/scene.toml -c pid --duration 3 -q --out " + dir + "/alone 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::read_file(dir + "/alone/timeseries.csv"), test::read_file(cased + "/pid/timeseries.csv"));
  const nlohmann::json alone = nlohmann::json::parse(test::read_file(dir + "/alone/summary.json"));
  const nlohmann::json swept = nlohmann::json::parse(test::read_file(cased + "/pid.json"));
  EXPECT_EQ(alone["mse_after_reach_mm2"], swept["mse_after_reach_mm2"]);
  EXPECT_EQ(alone["control_effort_v2s"], swept["control_effort_v2s"]);
  // The case's values are those its index gives (the scene holds them).
  const nlohmann::json described = nlohmann::json::parse(test::read_file(cased + "/case.json"));
  EXPECT_EQ(described["case"], 2);
  const std::vector<std::string> values = sweep_case_values(load_sweep_spec(kSmall), 2);
  EXPECT_EQ(described["values"]["path.speed_mps"], values[1]);
}

TEST(SweepCli, BadSpecsAndOptionsExitTwoNamingTheFieldAndWriteNothing) {
  const std::string dir = test::temp_dir("sweep_bad");
  const std::string vary = "[[vary]]\nkey = \"path.speed_mps\"\nvalues = [0.01]\n";
  const std::pair<std::string, std::string> cases[] = {
      {spec_file("syntax.toml", "sampling = \n"), "syntax"},
      {spec_file("unknown_top.toml", "samplin = \"grid\"\n" + vary), "samplin"},
      {spec_file("unknown_key.toml", "[[vary]]\nkey = \"path.speeed_mps\"\nvalues = [0.01]\n"), "speeed_mps"},
      {spec_file("bad_value.toml", "[[vary]]\nkey = \"path.speed_mps\"\nvalues = [-1.0]\n"), "speed_mps"},
      {spec_file("index.toml", "[[vary]]\nkey = \"initial_q_deg[7]\"\nvalues = [1.0]\n"), "initial_q_deg"},
      {spec_file("no_draw.toml", "[[vary]]\nkey = \"path.speed_mps\"\n"), "vary[0]"},
      {spec_file("uniform_grid.toml", "[[vary]]\nkey = \"path.speed_mps\"\nuniform = [0.01, 0.02]\n"), "uniform"},
      {spec_file("random_no_cases.toml", "sampling = \"random\"\n[[vary]]\nkey = \"path.speed_mps\"\nuniform = [0.01, 0.02]\n"), "cases"},
      {test::write_temp_file("no_controller.toml", "name = \"t\"\nscene = \"rectangle\"\ncontrollers = [\"nosuch\"]\n" + vary), "nosuch"},
      {test::write_temp_file("variant.toml", "name = \"t\"\nscene = \"rectangle\"\ncontrollers = [\"ctc@x\"]\n" + vary), "ctc@x"},
  };
  for (const auto& [spec, named] : cases) {
    const test::CommandResult r = test::run_armsim("sweep " + spec + " -q --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << spec << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << spec << "\n" << r.output;
    EXPECT_NE(r.output.find(spec), std::string::npos) << "names the spec file\n" << r.output;
    EXPECT_FALSE(fs::exists(dir + "/out")) << spec;
  }
  for (const std::string& args : {std::string("--shard 2/2"), std::string("--shard x"), std::string("--submit")}) {
    const test::CommandResult r = test::run_armsim("sweep " + kSmall + " -q --out " + dir + "/out " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir + "/out")) << args;
  }
  // Slurm that is not there: --submit with no sbatch on PATH.
  const test::CommandResult no_slurm = test::run_command("PATH=/nonexistent " + std::string(ARMSIM_BINARY) + " sweep " + kSmall +
                                                         " -q --out " + dir + "/out --slurm --submit 2>&1");
  EXPECT_EQ(no_slurm.exit_code, 2) << no_slurm.output;
  EXPECT_NE(no_slurm.output.find("sbatch"), std::string::npos) << no_slurm.output;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  // Another sweep's directory is never written into.
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " -q --no-figures --out " + dir + "/taken --shard 0/5").exit_code, 0);
  const test::CommandResult other = test::run_armsim("sweep " + spec_file("other.toml", vary) + " -q --out " + dir + "/taken");
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("another sweep"), std::string::npos) << other.output;
}

TEST(SweepCli, SlurmScriptsRunTheShardsAndTheMerge) {
  const std::string dir = test::temp_dir("sweep_slurm_scripts");
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " -q --out " + dir + "/s --slurm --shards 2 --jobs 2").exit_code, 0);
  const std::string array = test::read_file(dir + "/s/slurm/sweep.sbatch");
  EXPECT_NE(array.find("#SBATCH --array=0-1"), std::string::npos) << array;
  EXPECT_NE(array.find("--shard \"$SLURM_ARRAY_TASK_ID/2\""), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --cpus-per-task=2"), std::string::npos) << array;
  EXPECT_NE(test::read_file(dir + "/s/slurm/merge.sbatch").find(" merge "), std::string::npos);
  // The array's tasks, run by hand as Slurm would, then the merge: the unsharded sweep's bytes.
  for (int task = 0; task < 2; ++task)
    ASSERT_EQ(test::run_command("SLURM_ARRAY_TASK_ID=" + std::to_string(task) + " bash " + dir + "/s/slurm/sweep.sbatch").exit_code, 0);
  ASSERT_EQ(test::run_command("bash " + dir + "/s/slurm/merge.sbatch > /dev/null").exit_code, 0);
  ASSERT_EQ(test::run_armsim("sweep " + kSmall + " -q --out " + dir + "/whole").exit_code, 0);
  expect_same_merge(dir + "/whole", dir + "/s");
}

TEST(Variants, AVariantRunsItsControllerWithItsTableOverTheControllersOwn) {
  const std::string dir = test::temp_dir("variants");
  const std::string set = " --set 'controllers.\"ctc@stiff\".kp=30'";
  const test::CommandResult both =
      test::run_armsim("compare rectangle --controllers ctc,ctc@stiff --duration 2 -q --no-figures --out " + dir + "/c" + set);
  ASSERT_EQ(both.exit_code, 0) << both.output;
  ASSERT_EQ(test::run_armsim("run rectangle -c ctc --duration 2 -q --out " + dir + "/kp30 --set controllers.ctc.kp=30").exit_code, 0);
  // The variant is ctc with kp 30 and the rest of [controllers.ctc] (kv, sample time): the same bytes.
  EXPECT_EQ(test::read_file(dir + "/c/ctc@stiff/timeseries.csv"), test::read_file(dir + "/kp30/timeseries.csv"));
  EXPECT_NE(test::read_file(dir + "/c/ctc@stiff/timeseries.csv"), test::read_file(dir + "/c/ctc/timeseries.csv"));
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/c/ctc@stiff/summary.json"))["controller"], "ctc@stiff");
  // Checked as strictly as the controller's own table; a variant needs its table.
  const std::pair<std::string, std::string> bad[] = {
      {"run rectangle -c ctc@stiff --set 'controllers.\"ctc@stiff\".kpp=1'", "kpp"},
      {"run rectangle -c ctc@none", "controllers.\"ctc@none\""},
      {"run rectangle -c ctc@", "variant"},
      {"run rectangle -c nosuch@x", "unknown controller"},
      {"run rectangle -c ctc --set 'controllers.\"nosuch@x\".kp=1'", "nosuch@x"},
  };
  for (const auto& [args, named] : bad) {
    const test::CommandResult r = test::run_armsim(args + " --duration 1 -q --out " + dir + "/bad");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir + "/bad")) << args;
  }
}

TEST(Override, AnArrayEntryIsNamedByItsIndex) {
  toml::table doc = toml::parse("[[events]]\ntime_s = 25.0\npayload_kg = 8.0\n[[events]]\ntime_s = 30.0\nq = [1.0, 2.0]\n");
  apply_override(doc, "events[1].q[0]=5.0", "--set");
  apply_override(doc, "events[0].payload_kg=0", "--set");
  EXPECT_EQ(doc["events"][1]["q"][0].value<double>(), 5.0);
  EXPECT_EQ(doc["events"][1]["q"][1].value<double>(), 2.0);
  EXPECT_EQ(doc["events"][0]["payload_kg"].value<int64_t>(), 0);
  EXPECT_EQ(doc["events"][0]["time_s"].value<double>(), 25.0);
  for (const char* bad : {"events[2].time_s=1", "events[x].time_s=1", "events.time_s=1", "events[0]x=1", "nosuch[0]=1"})
    EXPECT_THROW(apply_override(doc, bad, "--set"), InputError) << bad;
}

}  // namespace
}  // namespace armsim
