// The experiment layer (src/experiment/) as the front ends call it: one rule for the controllers
// a league or a bench runs, and one outcome for a comparison whose run does not complete.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/experiment/compare.h>
#include <armsim/experiment/inputs.h>
#include "runtime.h"
#include "support.h"

namespace armsim {
namespace {
namespace fs = std::filesystem;

bool holds(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

TEST(ExperimentRoster, TheLeagueLeavesOutTheOpenLoopBaselineTheBenchKeepsIt) {
  const std::vector<std::string> league = default_controllers(Roster::kLeague), bench = default_controllers(Roster::kBench);
  EXPECT_FALSE(holds(league, kOpenLoopController));
  EXPECT_TRUE(holds(bench, kOpenLoopController));
  // Otherwise the same: every registered controller, in the registry's order.
  std::vector<std::string> bench_but_baseline = bench;
  bench_but_baseline.erase(std::find(bench_but_baseline.begin(), bench_but_baseline.end(), kOpenLoopController));
  EXPECT_EQ(league, bench_but_baseline);
  EXPECT_EQ(bench.size(), controller_registry().size());
  EXPECT_TRUE(holds(league, "ctc") && holds(league, "nmpc"));
}

TEST(ExperimentInputs, ControllerNamesAreCheckedNamingTheCallersOption) {
  EXPECT_EQ(checked_controller_names({"ctc", "pid"}, "--controllers"), (std::vector<std::string>{"ctc", "pid"}));
  try {
    checked_controller_names({"ctc", "ctc"}, "controllers");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "controllers: 'ctc' is named twice");
  }
  EXPECT_THROW(checked_controller_names({}, "--controllers"), InputError);
  EXPECT_THROW(checked_controller_names({"nosuch"}, "--controllers"), InputError);
}

TEST(ExperimentCompare, AnIncompleteRunEndsTheComparisonKeepingItsOutputsMarked) {
  const std::string dir = test::temp_dir("experiment_compare");
  const Scene scene = load_validated_scene(test::blowup_scene(dir));
  CompareOptions o;
  o.duration = 3;
  o.out = dir + "/out";
  o.figures = false;
  o.quiet = true;
  const CompareResult r = run_compare(scene, build_controllers(scene, {"ctc", "pid"}), o);
  EXPECT_FALSE(r.complete());
  ASSERT_EQ(r.runs.size(), 1u);
  EXPECT_FALSE(r.runs[0].complete);
  EXPECT_EQ(r.not_run, std::vector<std::string>{"pid"});
  EXPECT_TRUE(r.table.empty());
  EXPECT_EQ(r.out, o.out);
  EXPECT_TRUE(fs::is_regular_file(o.out + "/ctc/timeseries.csv"));
  EXPECT_FALSE(fs::exists(o.out + "/pid"));
  EXPECT_FALSE(fs::exists(o.out + "/comparison.md"));
  const std::string why = test::read_file(o.out + "/INCOMPLETE");
  EXPECT_EQ(why.rfind("ctc: ", 0), 0u) << why;
  EXPECT_NE(why.find("pid: not run\n"), std::string::npos) << why;
}

TEST(ExperimentCompare, BadOptionsAreRefusedBeforeAnythingIsWritten) {
  const std::string dir = test::temp_dir("experiment_bad");
  const Scene scene = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  CompareOptions o;
  o.out = dir + "/out";
  o.figures = false;
  o.baseline = "nmpc";
  o.option_prefix = "";
  try {
    run_compare(scene, build_controllers(scene, {"ctc", "pid"}), o);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "baseline nmpc: not one of controllers (ctc, pid)");
  }
  o.baseline = "";
  o.duration = -1;
  EXPECT_THROW(run_compare(scene, build_controllers(scene, {"ctc"}), o), InputError);
  EXPECT_FALSE(fs::exists(o.out));
}

}  // namespace
}  // namespace armsim
