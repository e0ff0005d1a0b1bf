// Shared helpers of the test suite.
#pragma once

#include <mujoco/mujoco.h>

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <armsim/arm/model.h>
#include <armsim/scene/scene.h>

namespace armsim::test {

// Whether the suite (and so the armsim it runs, built in the same tree) uses AddressSanitizer,
// whose shadow memory and LeakSanitizer tracer some checks must allow for.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

// A test that needs an outside tool (gnuplot, ffmpeg, xvfb-run, EGL, chromium, Slurm) skips where
// it is missing, unless ARMSIM_REQUIRE_TOOLS=1 (.ci/run sets it): then the missing tool fails the
// test, so that CI cannot pass by skipping. Use as a statement in a test's body.
bool tools_required();
#define ARMSIM_SKIP_WITHOUT(available, why)                                                        \
  if (!(available)) {                                                                               \
    if (::armsim::test::tools_required()) FAIL() << (why) << " (and ARMSIM_REQUIRE_TOOLS=1)";        \
    GTEST_SKIP() << (why);                                                                          \
  }

inline std::string source_path(const std::string& relative) { return std::string(ARMSIM_SOURCE_DIR) + "/" + relative; }
inline std::string arm_model_path() { return source_path("models/arm3.xml"); }

// A shipped scene's text (models/scenes/NAME.toml) with its model and network-weights paths made
// absolute, so that a copy loads from any folder (scenes are validated whole, weights included).
std::string shipped_scene_text(const std::string& name);
std::string relocated_scene_text(std::string text);  // the same for a scene's text

// A shipped scene (models/scenes/NAME.toml), loaded and validated.
Scene shipped_scene(const std::string& name);

// Whether an outside program is on PATH (gnuplot, ffmpeg, xvfb-run).
bool have_tool(const std::string& program);

// Writes `text` to a fresh file under the test's temporary directory and returns its path.
std::string write_temp_file(const std::string& name, const std::string& text);
std::string read_file(const std::string& path);
std::string temp_dir(const std::string& name);

// An MJCF <actuator> block: one paper motor (gainprm = Ra KE KT Bm 1, +-12 V) per (joint, gear).
std::string paper_motors(const std::vector<std::pair<std::string, int>>& joint_gears);

// The message of the InputError `f` throws; "" when it throws none.
std::string input_error_of(const std::function<void()>& f);

// Expects `make` to throw std::invalid_argument whose message names the offending argument.
void expect_invalid(const std::function<void()>& make, const std::string& argument);

// Loads any MJCF given as text (through a temporary file), with the motor callbacks installed.
ModelPtr load_model_text(const std::string& xml);

struct CommandResult {
  int exit_code;
  std::string output;
};
// Runs a shell command and returns its stdout (binary-safe) and exit status.
CommandResult run_command(const std::string& command);
// Runs the armsim executable with `args` (a shell-quoted string); stderr joins the output.
CommandResult run_armsim(const std::string& args);

}  // namespace armsim::test
