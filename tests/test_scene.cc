// Scenes load, shipped scenes are feasible, and every kind of bad input gets one clear message
// naming the file and the field, exit code 2 and no crash.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include <armsim/core/errors.h>
#include <armsim/scene/feasibility.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

std::string rectangle_text() { return test::read_file(test::source_path("models/scenes/rectangle.toml")); }

// Writes a variant of the rectangle scene next to a copy of the model (the scene's model path is relative).
std::string write_scene(const std::string& text, const std::string& name = "scene") {
  const std::string dir = test::temp_dir(name);
  std::filesystem::create_directories(dir + "/scenes");
  std::filesystem::copy_file(test::arm_model_path(), dir + "/arm3.xml");
  std::filesystem::copy_file(test::source_path("models/arm3.neural.json"), dir + "/arm3.neural.json");
  std::filesystem::copy_file(test::source_path("models/arm3.20ms.neural.json"), dir + "/arm3.20ms.neural.json");
  const std::string path = dir + "/scenes/variant.toml";
  std::ofstream(path) << text;
  return path;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "the scene no longer contains: " << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

void expect_input_error(const std::string& scene_path, const std::string& field) {
  try {
    load_validated_scene(scene_path);
    ADD_FAILURE() << "no error for a bad " << field;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(scene_path), std::string::npos) << message;
    EXPECT_NE(message.find(field), std::string::npos) << message;
  }
}

TEST(Scene, ShippedScenesLoad) {
  for (const char* name : {"rectangle", "circle"}) {
    const Scene s = load_validated_scene(test::source_path(std::string("models/scenes/") + name + ".toml"));
    EXPECT_EQ(s.name, name);
    EXPECT_GT(s.duration, 0);
    // Off the path at the start, as in the paper.
    const Eigen::Vector3d start = s.kinematics->position(s.q0);
    EXPECT_GT(s.path->distance(start), 0.01) << name;
  }
}

TEST(Scene, CircleMatchesThePaper) {
  const Scene s = load_validated_scene(test::source_path("models/scenes/circle.toml"));
  EXPECT_DOUBLE_EQ(s.path->speed(), 0.02);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_DOUBLE_EQ(s.events[0].time, 25.0);
  EXPECT_DOUBLE_EQ(s.events[0].payload_kg, 8.0);
  const Scene r = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  EXPECT_DOUBLE_EQ(r.path->speed(), 0.01);
  EXPECT_TRUE(r.events.empty());
}

TEST(Scene, ShippedScenesAreFeasibleWithinTheVoltageLimitPayloadIncluded) {
  for (const char* name : {"rectangle", "circle"}) {
    const Scene s = load_validated_scene(test::source_path(std::string("models/scenes/") + name + ".toml"));
    for (const PlantPhase& phase : plant_phases(s)) {
      const FeasibilityReport f = path_feasibility(s, phase);
      EXPECT_TRUE(f.feasible(s.voltage_limit)) << name << " from " << phase.start << " s (" << phase.cause << ") needs "
                                               << f.max_abs_voltage.transpose() << " V";
      EXPECT_GT(f.max_abs_voltage.maxCoeff(), 0.1);  // the check computed something
    }
  }
  // The same check does flag an infeasible case: the circle with a 14 kg payload overloads the elbow.
  const Scene s = load_validated_scene(test::source_path("models/scenes/circle.toml"));
  EXPECT_FALSE(path_feasibility(s, 14.0).feasible(s.voltage_limit));
}

TEST(Scene, UnknownKeyIsRejected) {
  expect_input_error(write_scene(replace(rectangle_text(), "speed_mps = 0.01", "speed_mps = 0.01\nsped_mps = 0.02")),
                     "path.sped_mps");
}

TEST(Scene, MissingFieldIsRejected) {
  expect_input_error(write_scene(replace(rectangle_text(), "duration_s = 36.0\n", "")), "duration_s");
}

TEST(Scene, NegativeSpeedIsRejected) {
  expect_input_error(write_scene(replace(rectangle_text(), "speed_mps = 0.01", "speed_mps = -0.01")), "path.speed_mps");
}

TEST(Scene, PathOutsideTheWorkspaceIsRejected) {
  expect_input_error(write_scene(replace(rectangle_text(), "corner = [0.42, -0.05, 0.10]", "corner = [0.9, -0.05, 0.10]")),
                     "path");
}

TEST(Scene, WrongTypeIsRejected) {
  expect_input_error(write_scene(replace(rectangle_text(), "initial_q_deg = [-8.0, 18.0, -72.0]", "initial_q_deg = [1, 2]")),
                     "initial_q_deg");
}

TEST(Scene, MalformedModelIsRejected) {
  const std::string scene = write_scene(rectangle_text());
  std::ofstream(std::filesystem::path(scene).parent_path().parent_path() / "arm3.xml") << "<mujoco><worldbody><body>";
  expect_input_error(scene, "model");
}

TEST(Scene, MalformedTomlNamesTheLine) {
  const std::string scene = write_scene(replace(rectangle_text(), "[path]", "[path"));
  try {
    load_validated_scene(scene);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(":[0-9]+:[0-9]+: TOML syntax error"))) << e.what();
  }
}

// The command line maps all of the above to exit code 2 with one line on stderr.
TEST(SceneCli, BadInputExitsWithTwo) {
  struct Case { std::string args, expected; };
  const std::string bad_speed = write_scene(replace(rectangle_text(), "speed_mps = 0.01", "speed_mps = -0.01"));
  const std::string unknown_key = write_scene(replace(rectangle_text(), "elbow", "elbw"), "scene2");
  const std::string out = test::temp_dir("out");
  const std::vector<Case> cases = {
      {"run /no/such/scene.toml --out " + out, "no such scene file"},
      {"run " + bad_speed + " --out " + out, "path.speed_mps"},
      {"run " + unknown_key + " --out " + out, "elbw"},
      {"run rectangle --controller nosuch --out " + out, "unknown controller 'nosuch'"},
      {"compare rectangle --controllers ctc,nosuch --out " + out, "unknown controller 'nosuch'"},
      {"run rectangle --out /proc/forbidden/dir", "/proc/forbidden/dir"},
      {"run rectangle --duration -3 --out " + out, "--duration"},
  };
  for (const Case& c : cases) {
    const test::CommandResult r = test::run_armsim(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/timeseries.csv"));
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

TEST(Scene, PlantErrorsReachThePlantOnlyNeverTheNominalModel) {
  const std::string path = write_scene(replace(rectangle_text(), "[metrics]", "[plant]\nlink_mass_scale = [1.0, 1.3, 1.2]\n\n[metrics]"),
                                       "plant_errors");
  const Scene s = load_validated_scene(path);
  const int upper = mj_name2id(s.model.get(), mjOBJ_BODY, "upper_arm");
  EXPECT_DOUBLE_EQ(s.model->body_mass[upper], 10.1);
  EXPECT_DOUBLE_EQ(s.plant_model->body_mass[upper], 10.1 * 1.3);
  // Computed torque, which only knows the nominal arm, tracks worse on the heavier plant.
  RunOptions o;
  o.duration = 8;
  const Scene nominal = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  const RunResult exact = run_scene(nominal, "ctc", o), wrong = run_scene(s, "ctc", o);
  auto late_mse = [](const RunResult& r) {
    double sum = 0;
    int n = 0;
    for (size_t row = 0; row < r.series.rows(); ++row)
      if (r.series.at(row, 0) >= 4.0) sum += std::pow(r.series.at(row, r.series.column("dp")), 2), ++n;
    return sum / n;
  };
  EXPECT_GT(late_mse(wrong), 4 * late_mse(exact));
  expect_input_error(write_scene(replace(rectangle_text(), "[metrics]", "[plant]\nlink_mass_scale = [1.0, -1.0, 1.0]\n\n[metrics]"),
                                 "bad_plant"),
                     "plant.link_mass_scale");
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

TEST(Scene, ATableNoControllerReadsIsRejected) {
  // nmpc-model reads [controllers.nmpc]: its own name is not a table anyone reads.
  expect_input_error(write_scene(rectangle_text() + "\n[controllers.nmpc-model]\nbogus = 1\n", "orphan"),
                     "controllers.nmpc-model");
  expect_input_error(write_scene(rectangle_text() + "\n[controllers.bogus]\nkp = 1\n", "unknown_table"), "controllers.bogus");
}

TEST(Scene, MotorsMustShareOneSymmetricVoltageLimit) {
  const std::string scene = write_scene(rectangle_text(), "limits");
  const std::string model = std::filesystem::path(scene).parent_path().parent_path() / "arm3.xml";
  std::string xml = test::read_file(model);
  const std::string limited = R"(ctrllimited="true" ctrlrange="-12 12")";
  xml.replace(xml.find(limited), limited.size(), "");  // the first motor unlimited
  std::ofstream(model) << xml;
  expect_input_error(scene, "ctrlrange");
}

TEST(SceneCli, SampleTimeNotAMultipleOfTheTimestepNamesTheField) {
  const std::string scene = write_scene(replace(rectangle_text(), "sample_time_s = 0.001", "sample_time_s = 0.0015"), "st");
  const test::CommandResult r = test::run_armsim("run " + scene + " -c ctc -q --duration 1 --out " + test::temp_dir("o"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(scene), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("controllers.ctc.sample_time_s"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace armsim

namespace armsim {
namespace {

// The reader's own guarantees, on a table parsed from text: integers are read as 64 bits and
// range-checked (never wrapped), numbers are finite, strings hold no NUL.
TableReader reader_of(const toml::table& t) { return TableReader(&t, "t.toml", ""); }

std::string failure_of(const std::function<void()>& read) { return test::input_error_of(read); }

TEST(TableReader, IntegersBeyond32BitsAreRefusedNotWrapped) {
  const toml::table t = toml::parse("n = 4294967301\nm = 5");
  const TableReader r = reader_of(t);
  EXPECT_EQ(r.integer("m", 0, 1, 50), 5);
  const std::string why = failure_of([&] { r.integer("n", 0, 1, 50); });
  EXPECT_NE(why.find("field 'n'"), std::string::npos) << why;
  EXPECT_NE(why.find("4294967301"), std::string::npos) << why;
}

TEST(TableReader, NonFiniteAndInexactNumbersAreRefusedWithTheField) {
  const toml::table t = toml::parse("a = inf\nb = nan\nc = -inf\nd = 9007199254740993\ne = 9007199254740992\nv = [1.0, nan]");
  const TableReader r = reader_of(t);
  for (const char* key : {"a", "b", "c", "d"})
    EXPECT_NE(failure_of([&] { r.number(key); }).find(std::string("field '") + key + "'"), std::string::npos) << key;
  EXPECT_EQ(r.number("e"), 9007199254740992.0);
  EXPECT_NE(failure_of([&] { r.vector("v", 2); }).find("element 1"), std::string::npos);
}

TEST(TableReader, StringsWithANulAreRefused) {
  const toml::table t = toml::parse("s = \"a\\u0000b\"");
  EXPECT_NE(failure_of([&] { reader_of(t).string("s"); }).find("NUL"), std::string::npos);
}

TEST(TableReader, UpperBoundsNameTheFieldAndTheBound) {
  const toml::table t = toml::parse("x = 11.0");
  const TableReader r = reader_of(t);
  EXPECT_EQ(require_positive(r, "x", 11.0, 11.0), 11.0);
  EXPECT_NE(failure_of([&] { require_positive(r, "x", 11.0, 10.0); }).find("<= 10"), std::string::npos);
  EXPECT_NE(failure_of([&] { require_between(r, "x", -1.0, 0.0, 1.0); }).find("between 0 and 1"), std::string::npos);
}

TEST(Scene, EventsAfterTheEndAndStartsBeyondTheStopsAreWarnedOfNotRefused) {
  std::string text = replace(rectangle_text(), "duration_s = 36.0", "duration_s = 5.0");
  text = replace(text, "initial_q_deg = [-8.0,", "initial_q_deg = [175.0,");  // the waist stops at +-170 deg
  text += "\n[[events]]\ntime_s = 10.0\npayload_kg = 1.0\n";
  const Scene s = load_validated_scene(write_scene(text, "warnings"));
  ASSERT_EQ(s.warnings.size(), 2u);
  EXPECT_NE(s.warnings[0].find("initial_q_deg"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[1].find("after the end"), std::string::npos) << s.warnings[1];
  for (const char* name : {"rectangle", "circle"})
    EXPECT_TRUE(load_validated_scene(test::source_path(std::string("models/scenes/") + name + ".toml")).warnings.empty()) << name;
}

}  // namespace
}  // namespace armsim
