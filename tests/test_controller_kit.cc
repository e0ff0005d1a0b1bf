// The controller kit (controllers/controller.h, src/config/config.h): keys read once with their
// default and range, unknown keys refused by the framework rather than by each controller,
// diagnostics declared once, each NMPC prediction model reading its own keys, and registry
// summaries made from the defaults the controllers read.
#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <string>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/nmpc/nmpc_table.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

// Registered by the first test under this name; skipped where the built-in controllers are meant.
constexpr const char* kSilent = "kit-silent";

// A controller that reads no key at all and never checks its table.
class SilentController : public Controller {
 public:
  explicit SilentController(const ControllerSetup& s) : volts_(Eigen::VectorXd::Zero(s.motors.size())) {}
  double sample_time() const override { return 0.001; }
  Eigen::VectorXd compute(const MeasuredState&) override { return volts_; }

 private:
  Eigen::VectorXd volts_;
};

// The rectangle scene with `extra` TOML appended and `overrides` (--set's KEY=VALUE) applied.
Scene rectangle_with(const std::string& extra, const std::string& file, const std::vector<std::string>& overrides = {}) {
  return load_scene(test::write_temp_file(file, test::shipped_scene_text("rectangle") + "\n" + extra + "\n"), overrides);
}

std::string build_failure(const Scene& scene, const std::string& controller) {
  const ModelPtr nominal = copy_model(scene.model.get());
  return test::input_error_of([&] { build_controller(scene, controller, nominal.get()); });
}

TEST(ControllerKit, AnUnknownKeyIsRefusedByTheFrameworkForAControllerThatNeverMentionsIt) {
  register_controller(kSilent, "reads no key", [](const ControllerSetup& s) {
    return std::make_unique<SilentController>(s);
  });
  EXPECT_EQ(build_failure(rectangle_with("[controllers.kit-silent]\n", "plain.toml"), "kit-silent"), "");
  const std::string why = build_failure(rectangle_with("[controllers.kit-silent]\ntypo = 1.0\n", "typo.toml"), "kit-silent");
  EXPECT_NE(why.find("typo.toml: field 'controllers.kit-silent.typo': unknown key"), std::string::npos) << why;
  // A variant's merged table is checked the same way.
  const std::string variant =
      build_failure(rectangle_with("[controllers.kit-silent]\n[controllers.\"kit-silent@v\"]\nkp = 1.0\n", "variant.toml"),
                    "kit-silent@v");
  EXPECT_NE(variant.find("field 'controllers.\"kit-silent@v\".kp': unknown key"), std::string::npos) << variant;
}

TEST(ControllerKit, ABuiltInControllerNoLongerChecksItsOwnTable) {
  // The constructor accepts a key it does not read; build_controller is what refuses it.
  const Scene scene = rectangle_with("[controllers.pid]\nkpp = 1.0\n", "pid.toml");
  const ModelPtr nominal = copy_model(scene.model.get());
  EXPECT_NO_THROW(find_controller("pid").make(make_controller_setup(scene, "pid", nominal.get())));
  EXPECT_NE(build_failure(scene, "pid").find("field 'controllers.pid.kpp': unknown key"), std::string::npos);
}

TEST(ControllerKit, AKeyIsReadOnceWithItsDefaultAndRange) {
  constexpr NumberKey kGain{"kp", 12.0, Range::nonnegative(1e6)};
  const toml::table empty;
  auto log = std::make_shared<ParameterLog>();
  TableReader absent(&empty, "t.toml", "controllers.x");
  absent.record_into(log);
  EXPECT_EQ(absent.number(kGain), 12.0);
  EXPECT_EQ(log->at("controllers.x.kp"), "12");  // the default is logged as the value used
  EXPECT_NO_THROW(absent.reject_unknown_keys());

  const toml::table set = toml::parse("kp = 30.0\nnegative = -1.0\nhuge = 2e6\nzero = 0.0\nv = [1.0, 13.0]");
  const TableReader r(&set, "t.toml", "controllers.x");
  EXPECT_EQ(r.number(kGain), 30.0);
  EXPECT_EQ(test::input_error_of([&] { r.number("negative", 1.0, Range::nonnegative(1e6)); }),
            "t.toml: field 'controllers.x.negative': must be >= 0 and <= 1000000 (got -1)");
  EXPECT_EQ(test::input_error_of([&] { r.number("huge", 1.0, Range::nonnegative(1e6)); }),
            "t.toml: field 'controllers.x.huge': must be >= 0 and <= 1000000 (got 2000000)");
  EXPECT_EQ(test::input_error_of([&] { r.number("zero", 1.0, Range::positive()); }),
            "t.toml: field 'controllers.x.zero': must be > 0 (got 0)");
  EXPECT_EQ(test::input_error_of([&] { r.vector("v", Eigen::Vector2d(0, 0), Range::between(-12, 12)); }),
            "t.toml: field 'controllers.x.v': must be between -12 and 12 (got 13)");
  // The checks of a value read elsewhere give the same words.
  EXPECT_EQ(test::input_error_of([&] { require_nonnegative(r, "negative", -1.0, 1e6); }),
            test::input_error_of([&] { r.number("negative", 1.0, Range::nonnegative(1e6)); }));
}

TEST(ControllerKit, DiagnosticsAreDeclaredOnceWithTheirUnitsAndReadTheLiveValues) {
  bool saturated = false;
  Eigen::Vector3d error(1, 2, 3);
  Diagnostics list;
  add_per_joint(list, "e", "rad", 3, [&error](int i) { return error[i]; });
  list.push_back(flag_diagnostic("saturated", saturated));
  std::vector<double> values;
  read_diagnostics(list, values);
  EXPECT_EQ(values, (std::vector<double>{1, 2, 3, 0}));
  saturated = true;
  error[2] = 7;
  read_diagnostics(list, values);
  EXPECT_EQ(values, (std::vector<double>{1, 2, 7, 1}));
  EXPECT_EQ(list[0].name, "e1");
  EXPECT_EQ(list[2].name, "e3");
  EXPECT_EQ(list[3].unit, "flag");
}

TEST(ControllerKit, EveryBuiltInControllersDiagnosticsHaveANameAUnitAndAValue) {
  const Scene scene = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  for (const ControllerEntry& e : controller_registry()) {
    if (e.name == kSilent) continue;
    const ModelPtr nominal = copy_model(scene.model.get());
    BuiltController b = build_controller(scene, e.name, nominal.get());
    b.controller->compute(MeasuredState{0.0, scene.q0, scene.qdot0});
    const Diagnostics list = b.controller->diagnostics();
    std::set<std::string> names;
    for (const Diagnostic& d : list) {
      EXPECT_TRUE(names.insert(d.name).second) << e.name << ": " << d.name << " twice";
      EXPECT_FALSE(d.name.empty()) << e.name;
      EXPECT_FALSE(d.unit.empty()) << e.name << ": " << d.name;
      EXPECT_TRUE(d.value) << e.name << ": " << d.name;
    }
    std::vector<double> values;
    read_diagnostics(list, values);
    EXPECT_EQ(values.size(), list.size()) << e.name;
    EXPECT_EQ(list.empty(), e.name == "constant") << e.name;
  }
}

TEST(ControllerKit, EachNmpcControllerReadsAndChecksEveryPredictionModelsKeys) {
  // nmpc-model uses none of the networks' keys, yet accepts and checks them: they share its table.
  const Scene ok = rectangle_with("", "shared.toml", {"controllers.nmpc.online_mu=5.0", "controllers.nmpc.online_window=2"});
  EXPECT_EQ(build_failure(ok, "nmpc-model"), "");
  const ModelPtr nominal = copy_model(ok.model.get());
  const NmpcTable table = read_nmpc_table(make_controller_setup(ok, "nmpc", nominal.get()));
  EXPECT_EQ(table.neural.online.mu, 5.0);
  EXPECT_EQ(table.neural.online.window, 2);
  EXPECT_EQ(table.oracle.timestep, MujocoPredictionSettings{}.timestep);
  const std::string why = build_failure(rectangle_with("", "bad_mu.toml", {"controllers.nmpc.online_mu=-1.0"}), "nmpc-model");
  EXPECT_NE(why.find("field 'controllers.nmpc.online_mu': must be > 0"), std::string::npos) << why;
  // The oracle's step is bounded by the optimiser's sample time (0.2 s on the rectangle).
  const std::string step = build_failure(rectangle_with("", "step.toml", {"controllers.nmpc.prediction_timestep_s=0.5"}), "nmpc");
  EXPECT_NE(step.find("field 'controllers.nmpc.prediction_timestep_s': must be > 0 and <= 0.2"), std::string::npos) << step;
}

// The default a controller reads for `key` with an empty table, as summary.json logs it.
std::string default_read(const Scene& scene, const std::string& controller, const std::string& key) {
  const ControllerEntry& entry = find_controller(controller);
  const std::string table = entry.params_table.empty() ? entry.name : entry.params_table;
  const ModelPtr nominal = copy_model(scene.model.get());
  ControllerSetup setup = make_controller_setup(scene, table, nominal.get());
  const toml::table empty;
  setup.params = TableReader(&empty, scene.file, "controllers." + table);
  auto log = std::make_shared<ParameterLog>();
  setup.params.record_into(log);
  entry.make(setup);
  return log->at("controllers." + table + "." + key);
}

TEST(ControllerKit, RegistrySummariesShowTheDefaultsTheControllersRead) {
  const Scene scene = load_validated_scene(test::source_path("models/scenes/rectangle.toml"));
  struct Shown {
    const char* controller;
    const char* key;
    const char* label;  // how the summary names it, before the value
  };
  for (const Shown& s : {Shown{"ctc", "kp", "Kp "}, Shown{"ctc", "kv", "Kv "}, Shown{"ctc-i", "kp", "Kp "},
                         Shown{"ctc-i", "kv", "Kv "}, Shown{"ctc-i", "ki", "Ki "}, Shown{"pid", "kp", "Kp "},
                         Shown{"pid", "ki", "Ki "}, Shown{"pid", "kd", "Kd "}, Shown{"adaptive", "lambda", "lambda "},
                         Shown{"adaptive", "kd", "kd "}, Shown{"adaptive", "gamma_payload", "gamma "},
                         Shown{"adaptive", "gamma_offset", "/ "}, Shown{"nmpc-plus", "weights_near", "weights_near "}}) {
    const std::string summary = find_controller(s.controller).summary;
    const std::string shown = s.label + default_read(scene, s.controller, s.key);
    EXPECT_NE(summary.find(shown), std::string::npos) << s.controller << ": '" << shown << "' not in: " << summary;
  }
  for (const char* c : {"ctc", "ctc-i", "pid", "adaptive"}) {
    const std::string rate = sample_rate_text(std::stod(default_read(scene, c, "sample_time_s")));
    EXPECT_NE(find_controller(c).summary.find(rate), std::string::npos) << c;
  }
}

}  // namespace
}  // namespace armsim
