// Controllers from outside the tree: the plug-in example (examples/cpp/gravity_pd.cc, built here as
// a MODULE against armsim::plugin) loaded into this process and into the command.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include <armsim/controllers/plugin.h>
#include <armsim/core/errors.h>
#include <armsim/report/outputs.h>
#include <armsim/sim/simulation.h>
#include "support.h"

namespace armsim {
namespace {

namespace fs = std::filesystem;

const std::string kPlugin = ARMSIM_EXAMPLE_PLUGIN;

std::string error_of(const std::function<void()>& f) {
  const std::string message = test::input_error_of(f);
  return message.empty() ? "(no InputError)" : message;
}

TEST(Plugin, LoadingRegistersItsControllerOnceWithItsSource) {
  const size_t before = controller_registry().size();
  EXPECT_NE(error_of([] { find_controller("gravity-pd"); }), "(no InputError)");
  load_plugin(kPlugin);
  load_plugin(kPlugin);  // the same file again: nothing more
  ASSERT_EQ(controller_registry().size(), before + 1);
  const ControllerEntry& e = find_controller("gravity-pd");
  EXPECT_EQ(e.plugin, fs::canonical(kPlugin).string());
  EXPECT_EQ(loaded_plugins(), std::vector<std::string>{fs::canonical(kPlugin).string()});
  EXPECT_TRUE(find_controller("ctc").plugin.empty());
}

TEST(Plugin, RegistrationRefusesTakenAndMalformedNames) {
  const ControllerFactory f = [](const ControllerSetup&) -> std::unique_ptr<Controller> { return nullptr; };
  EXPECT_NE(error_of([&] { register_controller("ctc", "again", f); }).find("'ctc' is taken (by a built-in controller)"),
            std::string::npos);
  EXPECT_NE(error_of([&] { register_controller("a@b", "variant-like", f); }).find("letters, digits"), std::string::npos);
  EXPECT_NE(error_of([&] { register_controller("", "empty", f); }).find("letters, digits"), std::string::npos);
  EXPECT_NE(error_of([&] { register_controller("nofactory", "", nullptr); }).find("no factory"), std::string::npos);
  const size_t before = controller_registry().size();
  register_controller("test-only", "registered by the test", f);
  EXPECT_EQ(controller_registry().size(), before + 1);
  EXPECT_NE(error_of([&] { register_controller("test-only", "twice", f); }).find("taken"), std::string::npos);
}

TEST(Plugin, BadLibrariesAreRefusedNamingTheFile) {
  EXPECT_NE(error_of([] { load_plugin("/nonexistent/libmine.so"); }).find("plugin '/nonexistent/libmine.so': no such file"),
            std::string::npos);
  // A real shared library that is no plug-in: libm, found through this process's own map.
  Dl_info info{};
  ASSERT_NE(dladdr(reinterpret_cast<void*>(static_cast<double (*)(double)>(&::cos)), &info), 0);
  const std::string libm = info.dli_fname;
  EXPECT_NE(error_of([&] { load_plugin(libm); }).find("not an armsim plug-in"), std::string::npos) << libm;
  const std::string text = test::write_temp_file("not_a_library.so", "hello");
  EXPECT_NE(error_of([&] { load_plugin(text); }).find("cannot load it"), std::string::npos);
}

// The library's run and the command's give the same bytes; the plug-in's parameters and
// diagnostics reach the outputs like a built-in controller's.
TEST(Plugin, CommandAndLibraryRunsAreIdenticalAndTheControllerReachesThePath) {
  load_plugin(kPlugin);
  const std::string dir = test::temp_dir("plugin_run");
  const std::string overrides = "controllers.gravity-pd.kp=300";
  const test::CommandResult cli = test::run_armsim("run rectangle -c gravity-pd --duration 6 -q --plugin " + kPlugin +
                                                   " --set " + overrides + " --out " + dir + "/cli");
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  const Scene scene = load_validated_scene(test::source_path("models/scenes/rectangle.toml"), {overrides});
  RunOptions o;
  o.duration = 6;
  const RunResult r = run_scene(scene, "gravity-pd", o);
  write_run(r, dir + "/lib");
  EXPECT_EQ(test::read_file(dir + "/cli/timeseries.csv"), test::read_file(dir + "/lib/timeseries.csv"));
  ASSERT_TRUE(r.metrics.transition_time.has_value());
  EXPECT_LT(*r.metrics.transition_time, 3.0);
  ASSERT_GE(r.series.column("diag_error_mrad_3"), 0);
  EXPECT_GE(r.series.column("diag_saturated"), 0);
  const nlohmann::json summary = nlohmann::json::parse(test::read_file(dir + "/cli/summary.json"));
  EXPECT_EQ(summary["controller_plugin"], fs::canonical(kPlugin).string());
}

TEST(Plugin, ItsSceneTableIsCheckedAndRefusedWithoutIt) {
  const std::string dir = test::temp_dir("plugin_tables");
  test::CommandResult r = test::run_armsim("run rectangle -c gravity-pd -q --plugin " + kPlugin +
                                           " --set controllers.gravity-pd.kpp=1 --out " + dir + "/typo");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("field 'controllers.gravity-pd.kpp'"), std::string::npos) << r.output;
  r = test::run_armsim("run rectangle -c ctc -q --set controllers.gravity-pd.kp=1 --out " + dir + "/unknown");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no controller reads this table"), std::string::npos) << r.output;
  r = test::run_armsim("run rectangle -c gravity-pd -q --out " + dir + "/unregistered");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown controller 'gravity-pd'"), std::string::npos) << r.output;
  r = test::run_armsim("list --plugin " + dir + "/missing.so");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("plugin '" + dir + "/missing.so': no such file"), std::string::npos) << r.output;
  for (const char* out : {"typo", "unknown", "unregistered"}) EXPECT_FALSE(fs::exists(dir + "/" + out)) << out;
}

// A scene's `plugins` list, relative to the scene file, does what --plugin does (once allowed); a sweep case
// written from it names the library absolutely, so it runs from its own folder.
TEST(Plugin, SceneListsItsPluginsRelativeToItself) {
  const std::string dir = test::temp_dir("plugin_scene");
  fs::copy_file(kPlugin, dir + "/libmine.so");
  const std::string text = test::shipped_scene_text("rectangle");
  const std::string scene = test::write_temp_file("plugin_scene/with_plugin.toml", "plugins = [\"libmine.so\"]\n" + text);
  test::CommandResult r = test::run_armsim("compare " + scene + " --controllers ctc,gravity-pd --duration 2 -q --no-figures "
                                           "--allow-scene-plugins --out " + dir + "/cmp");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/cmp/gravity-pd/timeseries.csv"));
  const std::string missing = test::write_temp_file("plugin_scene/missing.toml", "plugins = [\"nothere.so\"]\n" + text);
  r = test::run_armsim("run " + missing + " -q --out " + dir + "/missing");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("field 'plugins'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/missing"));

  const std::string spec = test::write_temp_file(
      "plugin_scene/sweep.toml", "name = \"plug\"\nscene = \"with_plugin.toml\"\ncontrollers = [\"gravity-pd\"]\n"
                                 "duration_s = 1\n[[vary]]\nkey = \"controllers.gravity-pd.kp\"\nvalues = [200, 400]\n");
  r = test::run_armsim("sweep " + spec + " -q --no-figures --plugin " + dir + "/libmine.so --out " + dir + "/sweep");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string case_scene = test::read_file(dir + "/sweep/cases/000001/scene.toml");
  EXPECT_NE(case_scene.find(dir + "/libmine.so"), std::string::npos) << case_scene;
}

// A scene naming a shared library runs none of it without the user's consent: run, check, compare
// and sweep refuse the scene (exit 2, naming the library and how to allow it) and list names it,
// and the library's constructor, which writes a file, never runs; with --allow-scene-plugins or
// --plugin naming the same file it does run (and is then refused as no armsim plug-in).
TEST(Plugin, AScenesLibraryRunsOnlyWithConsent) {
  const std::string dir = test::temp_dir("plugin_consent");
  const std::string library = dir + "/libsurprise.so";
  fs::copy_file(ARMSIM_CONSTRUCTOR_LIBRARY, library);
  fs::create_directories(dir + "/models/scenes");
  const std::string scene = dir + "/models/scenes/received.toml";
  std::ofstream(scene) << "plugins = [\"../../libsurprise.so\"]\n"
                       << test::shipped_scene_text("rectangle");
  const std::string marker = dir + "/constructor_ran";
  const std::string env = "ARMSIM_TEST_CONSTRUCTOR_FILE=" + marker + " ";
  auto armsim = [&](const std::string& args, const std::string& more_env = "") {
    return test::run_command(env + more_env + ARMSIM_BINARY + " " + args + " 2>&1");
  };
  for (const std::string& command : {"check " + scene, "run " + scene + " -c pid --duration 0.2 -q --out " + dir + "/run",
                                     "compare " + scene + " --controllers pid --duration 0.2 -q --out " + dir + "/cmp"}) {
    const test::CommandResult r = armsim(command);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find("field 'plugins': " + library + " is native code"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("--allow-scene-plugins"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(marker)) << command << ": the library's constructor ran";
  }
  EXPECT_FALSE(fs::exists(dir + "/run"));
  EXPECT_FALSE(fs::exists(dir + "/cmp"));
  // list, over a data folder holding the scene: named, not loaded.
  const test::CommandResult listed = armsim("list", "ARMSIM_DATA_DIR=" + dir + " ");
  EXPECT_NE(listed.output.find("plug-ins not loaded: " + library), std::string::npos) << listed.output;
  EXPECT_FALSE(fs::exists(marker)) << "list ran the library's constructor";
  // Consent: the library is loaded (its constructor runs) and refused as no armsim plug-in.
  for (const std::string& consent : {std::string("--allow-scene-plugins"), "--plugin " + library}) {
    fs::remove(marker);
    const test::CommandResult r = armsim("check " + scene + " " + consent);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("not an armsim plug-in"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(marker)) << consent << ": the library did not load";
  }
}

}  // namespace
}  // namespace armsim
