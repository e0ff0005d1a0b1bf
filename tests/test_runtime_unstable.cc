// No silently wrong run (issue 8): a plant that blows up stops the run with exit 1, naming the
// time and the quantity; MuJoCo writes nothing to stdout nor MUJOCO_LOG.TXT; the outputs so far
// are kept and marked incomplete. MuJoCo errors become exceptions.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include <armsim/arm/plant.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"
#include "runtime.h"

namespace armsim {
namespace {
namespace fs = std::filesystem;

// The time the blow-up scene (test::blowup_scene) becomes unstable: just after the release, on
// the step MuJoCo flags.
const std::regex kBlowUpTime("t = 1\\.50[0-9] s");

TEST(RuntimeUnstable, PlantStepThrowsNamingTimeAndQuantity) {
  const Scene s = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  Plant p(s.plant_model.get());
  p.reset(s.q0, s.qdot0);
  for (int k = 0; k < 100; ++k) p.step();  // a healthy plant steps on
  p.set_disturbance(Eigen::Vector3d(0, 1e12, 0));
  try {
    for (int k = 0; k < 10; ++k) p.step();
    FAIL() << "no PlantUnstable";
  } catch (const PlantUnstable& e) {
    EXPECT_NEAR(e.time, 0.1, 1e-9);
    EXPECT_NE(std::string(e.what()).find("t = 0.100 s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad qacc"), std::string::npos) << e.what();
  }
}

TEST(RuntimeUnstable, RunSceneEndsEarlyAndSaysWhy) {
  const std::string dir = test::temp_dir("scene");
  const Scene s = load_validated_scene(test::blowup_scene(dir));
  RunOptions o;
  o.duration = 3;
  const RunResult r = run_scene(s, "ctc", o);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.stop_signal, 0);
  EXPECT_TRUE(std::regex_search(r.incomplete_reason, kBlowUpTime)) << r.incomplete_reason;
  // Rows up to the failing step only, none after MuJoCo's reset to q = 0.
  const int t = r.series.column("t"), q2 = r.series.column("q2");
  ASSERT_GT(r.series.rows(), 100u);
  EXPECT_LE(r.series.at(r.series.rows() - 1, t), 1.51 + 1e-9);
  for (size_t row = 0; row < r.series.rows(); ++row) ASSERT_TRUE(std::isfinite(r.series.at(row, q2)));
  EXPECT_GT(r.sim_time, 1.5);
  EXPECT_LT(r.sim_time, 1.51);
}

TEST(RuntimeUnstable, CliExitsOneKeepsOutputsMarkedIncompleteAndMuJoCoWritesNoLog) {
  const std::string dir = test::temp_dir("cwd");
  const std::string scene = test::blowup_scene(dir);
  const test::Outcome r = test::run_in(dir, "run " + scene + " -c ctc --duration 3 -q --out out");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_TRUE(std::regex_search(r.err, std::regex("plant became unstable at t = 1\\.50[0-9] s: MuJoCo warning 'bad qacc'")))
      << r.err;
  EXPECT_EQ(r.out.find("WARNING"), std::string::npos) << "MuJoCo printed on stdout:\n" << r.out;
  EXPECT_FALSE(fs::exists(dir + "/MUJOCO_LOG.TXT"));
  ASSERT_TRUE(fs::exists(dir + "/out/INCOMPLETE")) << r.err;
  EXPECT_NE(test::read_file(dir + "/out/INCOMPLETE").find("unstable"), std::string::npos);
  const auto summary = nlohmann::json::parse(test::read_file(dir + "/out/summary.json"));
  EXPECT_EQ(summary["complete"], false);
  EXPECT_NE(summary["incomplete_reason"].get<std::string>().find("bad qacc"), std::string::npos);
  EXPECT_TRUE(summary["warnings"].is_array());
  EXPECT_GT(summary["sim_time_s"].get<double>(), 1.5);
  EXPECT_LT(summary["sim_time_s"].get<double>(), 1.51);
  EXPECT_TRUE(test::partials(dir).empty());
}

TEST(RuntimeUnstable, CompareStopsAtTheUnstableRunWithoutATable) {
  const std::string dir = test::temp_dir("cwd");
  const std::string scene = test::blowup_scene(dir);
  const test::Outcome r = test::run_in(dir, "compare " + scene + " --controllers ctc,constant --duration 3 -q --out c");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_TRUE(fs::exists(dir + "/c/ctc/INCOMPLETE"));
  EXPECT_FALSE(fs::exists(dir + "/c/comparison.md"));
  const std::string why = test::read_file(dir + "/c/INCOMPLETE");
  EXPECT_NE(why.find("ctc: plant became unstable"), std::string::npos) << why;
  EXPECT_NE(why.find("constant: not run"), std::string::npos) << why;
  EXPECT_FALSE(fs::exists(dir + "/MUJOCO_LOG.TXT"));
}

TEST(RuntimeUnstable, SummaryOfACompleteRunSaysSo) {
  const std::string dir = test::temp_dir("cwd");
  const test::Outcome r = test::run_in(dir, "run rectangle -c ctc --duration 1 -q --out out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(test::read_file(dir + "/out/summary.json"));
  EXPECT_EQ(summary["complete"], true);
  EXPECT_TRUE(summary["incomplete_reason"].is_null());
  EXPECT_EQ(summary["warnings"], nlohmann::json::array());
  EXPECT_FALSE(fs::exists(dir + "/out/INCOMPLETE"));
}

TEST(RuntimeUnstable, MujocoErrorsBecomeExceptions) {
  install_mujoco_handlers();
  const std::string dir = test::temp_dir("cwd");
  const fs::path old = fs::current_path();
  fs::current_path(dir);  // where MuJoCo's default handler would write MUJOCO_LOG.TXT
  const Scene s = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  ModelPtr m = copy_model(s.plant_model.get());
  m->nstack = 16;  // far too small: mj_step's first stack allocation fails inside MuJoCo
  DataPtr d = make_data(m.get());
  EXPECT_THROW(mj_step(m.get(), d.get()), MujocoError);
  fs::current_path(old);
  EXPECT_FALSE(fs::exists(dir + "/MUJOCO_LOG.TXT"));
}

}  // namespace
}  // namespace armsim
