// --set KEY=VALUE (apply_override, src/config/config.h): a scene changed on the command line is
// the scene file with that key written in it, read as strictly, and recorded in summary.json.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <armsim/config/config.h>
#include <armsim/core/errors.h>
#include "support.h"

namespace armsim {
namespace {

TEST(Override, DottedKeysCreateTablesMergeThemAndReplaceValues) {
  toml::table doc = toml::parse("name = \"x\"\n[controllers.ctc]\nkp = 12.0\nkv = 7.0\n");
  apply_override(doc, "controllers.ctc.kp=20", "--set");
  apply_override(doc, "controllers.\"nmpc@fast\".control_horizon=3", "--set");
  apply_override(doc, "path.kind=circle", "--set");  // a bare word: a string
  apply_override(doc, "plant.ra_scale=[1.2, 1.0, 1.0]", "--set");
  EXPECT_EQ(doc.at_path("controllers.ctc.kp").value<double>(), 20.0);
  EXPECT_EQ(doc.at_path("controllers.ctc.kv").value<double>(), 7.0) << "the rest of the table stays";
  EXPECT_EQ(doc["controllers"]["nmpc@fast"]["control_horizon"].value<int64_t>(), 3);
  EXPECT_EQ(doc.at_path("path.kind").value<std::string>(), "circle");
  ASSERT_TRUE(doc.at_path("plant.ra_scale").is_array());
  EXPECT_EQ(doc.at_path("plant.ra_scale").as_array()->size(), 3u);
  EXPECT_EQ(doc.at_path("name").value<std::string>(), "x");
  for (const char* bad : {"controllers.ctc.kp", "=3", "a b=3", "x.=1"}) {
    try {
      apply_override(doc, bad, "--set");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--set '"), std::string::npos) << e.what();
    }
  }
}

TEST(Override, TheCliRunsTheSceneWithTheKeyWrittenInIt) {
  const std::string dir = test::temp_dir("overrides");
  std::string text = test::shipped_scene_text("rectangle");
  const std::string from = "kp = 12.0";
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << text;
  const std::string edited = test::write_temp_file("rectangle_kp20.toml", text.replace(at, from.size(), "kp = 20.0"));
  const std::string run = " -c ctc --duration 3 -q --out " + dir;
  ASSERT_EQ(test::run_armsim("run rectangle --set controllers.ctc.kp=20" + run + "/set").exit_code, 0);
  ASSERT_EQ(test::run_armsim("run " + edited + run + "/file").exit_code, 0);
  ASSERT_EQ(test::run_armsim("run rectangle" + run + "/plain").exit_code, 0);
  EXPECT_EQ(test::read_file(dir + "/set/timeseries.csv"), test::read_file(dir + "/file/timeseries.csv"));
  EXPECT_NE(test::read_file(dir + "/set/timeseries.csv"), test::read_file(dir + "/plain/timeseries.csv"));
  const nlohmann::json set = nlohmann::json::parse(test::read_file(dir + "/set/summary.json"));
  EXPECT_EQ(set["overrides"], nlohmann::json::array({"controllers.ctc.kp=20"}));
  EXPECT_FALSE(nlohmann::json::parse(test::read_file(dir + "/plain/summary.json")).contains("overrides"));
}

TEST(Override, BadOverridesExitTwoNamingTheFieldAndWriteNothing) {
  const std::string dir = test::temp_dir("overrides_bad");
  const std::pair<const char*, const char*> cases[] = {
      {"run rectangle -c ctc --set controllers.ctc.kpp=1", "controllers.ctc.kpp"},
      {"run rectangle -c ctc --set controllers.ctc.kp=-1", "kp"},
      {"run rectangle -c ctc --set path.speed_mps=fast", "speed_mps"},
      {"compare rectangle --controllers ctc --set controllers.ctc.kp", "--set"},
      {"league rectangle --controllers ctc --set duration_s=0", "duration_s"},
  };
  for (const auto& [args, named] : cases) {
    const test::CommandResult r = test::run_armsim(std::string(args) + " -q --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/out")) << args;
  }
  // A positional after --set stays a positional (one assignment per --set).
  const test::CommandResult league =
      test::run_armsim("league rectangle --set controllers.ctc.kp=20 circle --controllers ctc --duration 1 -q --no-figures --out " + dir + "/l");
  EXPECT_EQ(league.exit_code, 0) << league.output;
  EXPECT_NE(league.output.find("2 scenes"), std::string::npos) << league.output;
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

// summary.json's "parameters": every value the run used, defaults included. Set back, all of
// them, on a scene file stripped of the controller's table, they make the same run.
TEST(RunParameters, SummaryRecordsEveryValueUsedAndTheyReproduceTheRun) {
  const std::string dir = test::temp_dir("parameters");
  const std::string run = " -c nmpc --duration 2 -q --out " + dir;
  ASSERT_EQ(test::run_armsim("run rectangle --set controllers.nmpc.prediction_horizon=4" + run + "/a").exit_code, 0);
  const nlohmann::json p = nlohmann::json::parse(test::read_file(dir + "/a/summary.json"))["parameters"];
  EXPECT_EQ(p["controllers.nmpc.prediction_horizon"], 4);      // --set
  EXPECT_EQ(p["controllers.nmpc.sample_time_s"], 0.2);         // the file's
  EXPECT_EQ(p["controllers.nmpc.max_time_s"], 0);              // a default: not in the file
  EXPECT_EQ(p["log_interval_s"], 0.01);
  EXPECT_EQ(p["path.kind"], "rectangle");
  EXPECT_EQ(p["initial_q_deg"], nlohmann::json::array({-8, 18, -72}));

  toml::table doc = toml::parse(test::shipped_scene_text("rectangle"));
  doc["controllers"].as_table()->erase("nmpc");
  std::ostringstream text;
  text << toml::toml_formatter(doc) << "\n";
  const std::string bare = test::write_temp_file("parameters/bare.toml", text.str());
  std::string sets;
  for (const auto& [key, value] : p.items())
    if (key.rfind("controllers.nmpc.", 0) == 0 && !(value.is_string() && value.get<std::string>().empty()))
      sets += " --set '" + key + "=" + value.dump() + "'";
  ASSERT_EQ(test::run_armsim("run " + bare + sets + run + "/b").exit_code, 0) << sets;
  EXPECT_EQ(test::read_file(dir + "/a/timeseries.csv"), test::read_file(dir + "/b/timeseries.csv"));
  const nlohmann::json q = nlohmann::json::parse(test::read_file(dir + "/b/summary.json"))["parameters"];
  for (const auto& [key, value] : p.items()) {
    if (key.rfind("controllers.", 0) == 0) {
      EXPECT_EQ(q[key], value) << key;
    }
  }
}

}  // namespace
}  // namespace armsim
