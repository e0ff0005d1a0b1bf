#include "support.h"

#include <armsim/core/errors.h>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <armsim/arm/motor.h>
#include <armsim/core/subprocess.h>
#include <armsim/sim/simulation.h>

namespace armsim::test {
namespace fs = std::filesystem;

bool tools_required() {
  const char* v = std::getenv("ARMSIM_REQUIRE_TOOLS");
  return v && std::string(v) == "1";
}

std::string temp_dir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  // One folder per build (its binary's path), so that two builds' suites (a release and a
  // sanitizer tree, or two work trees) can run at once without overwriting each other's files.
  static const std::string build = std::to_string(std::hash<std::string>{}(ARMSIM_BINARY) % 1000000007u);
  fs::path dir = fs::temp_directory_path() / "armsim_tests" / build /
                 (info ? std::string(info->test_suite_name()) + "." + info->name() : "global") / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string write_temp_file(const std::string& name, const std::string& text) {
  const fs::path path = fs::path(temp_dir("files")).parent_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

Scene shipped_scene(const std::string& name) { return load_validated_scene(source_path("models/scenes/" + name + ".toml")); }

bool have_tool(const std::string& program) { return !find_executable(program).empty(); }

std::string shipped_scene_text(const std::string& name) {
  return relocated_scene_text(read_file(source_path("models/scenes/" + name + ".toml")));
}

// Expects `make` to throw std::invalid_argument whose message names the offending argument.
std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expect_invalid(const std::function<void()>& make, const std::string& argument) {
  try {
    make();
    ADD_FAILURE() << "no exception for invalid " << argument;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(argument), std::string::npos)
        << "message \"" << error.what() << "\" does not name " << argument;
  }
}

std::string paper_motors(const std::vector<std::pair<std::string, int>>& joint_gears) {
  std::string block = "  <actuator>\n";
  for (size_t i = 0; i < joint_gears.size(); ++i)
    block += fmt::format("    <general name=\"m{}\" joint=\"{}\" gear=\"{}\" ctrllimited=\"true\" ctrlrange=\"-12 12\" "
                         "gaintype=\"user\" biastype=\"user\" gainprm=\"5.3 0.28 0.48 64e-4 1\"/>\n",
                         i + 1, joint_gears[i].first, joint_gears[i].second);
  return block + "  </actuator>\n";
}

std::string relocated_scene_text(std::string text) {
  const std::string model = "\"../arm3.xml\"", nmpc = "[controllers.nmpc]";
  text.replace(text.find(model), model.size(), "\"" + arm_model_path() + "\"");
  if (text.find(nmpc) != std::string::npos && text.find("\nweights =") == std::string::npos)
    text.replace(text.find(nmpc), nmpc.size(), nmpc + "\nweights = \"" + source_path("models/arm3.neural.json") + "\"");
  // nmpc-rti's networks (20 ms), named relative to models/scenes/.
  const std::string rti = "\"../arm3.20ms.neural.json\"";
  if (text.find(rti) != std::string::npos)
    text.replace(text.find(rti), rti.size(), "\"" + source_path("models/arm3.20ms.neural.json") + "\"");
  return text;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

ModelPtr load_model_text(const std::string& xml) {
  static int counter = 0;
  install_motor_callbacks();
  const std::string path = write_temp_file("model" + std::to_string(counter++) + ".xml", xml);
  char error[1000] = "";
  ModelPtr m(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  if (!m) ADD_FAILURE() << "MJCF did not load: " << error;
  return m;
}

CommandResult run_command(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 65536> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), pipe)) output.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

CommandResult run_armsim(const std::string& args) {
  return run_command(std::string(ARMSIM_BINARY) + " " + args + " 2>&1");
}

}  // namespace armsim::test
