// SIGINT and SIGTERM (issue 8): armsim stops promptly with 128 + the signal, removes every
// temporary file (and kills ffmpeg), and leaves either nothing or runs marked INCOMPLETE.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support.h"
#include "runtime.h"
#include <armsim/render/video_encoder.h>
#include <armsim/core/subprocess.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

class RuntimeSignals : public ::testing::TestWithParam<int> {};

TEST_P(RuntimeSignals, DuringCompareTheRunsSoFarAreKeptAndMarkedIncomplete) {
  const int sig = GetParam();
  const std::string dir = test::temp_dir("cwd");
  // Once ctc's run is written, the oracle nmpc-model (about 30 s) is running: the signal lands in it.
  const test::Outcome r =
      test::run_and_signal(dir, {"compare", "rectangle", "--controllers", "ctc,nmpc-model", "--no-figures", "-q", "--out", "c"},
                           sig, dir + "/c.partial-{pid}/ctc/summary.json", 0.5);
  EXPECT_EQ(r.exit_code, 128 + sig) << r.out << r.err;
  EXPECT_TRUE(test::partials(dir).empty());
  ASSERT_TRUE(fs::exists(dir + "/c/INCOMPLETE")) << r.err;
  EXPECT_NE(test::read_file(dir + "/c/INCOMPLETE").find(sig == SIGINT ? "SIGINT" : "SIGTERM"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/c/comparison.md"));
  EXPECT_EQ(nlohmann::json::parse(test::read_file(dir + "/c/ctc/summary.json"))["complete"], true);
  const auto partial = nlohmann::json::parse(test::read_file(dir + "/c/nmpc-model/summary.json"));
  EXPECT_EQ(partial["complete"], false);
  EXPECT_LT(partial["sim_time_s"].get<double>(), 36.0);
  EXPECT_TRUE(fs::exists(dir + "/c/nmpc-model/INCOMPLETE"));
}

TEST_P(RuntimeSignals, DuringRenderNothingIsLeft) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("ffmpeg") && test::have_tool("ffprobe"), "no ffmpeg/ffprobe (Debian package ffmpeg)");
  const int sig = GetParam();
  const std::string dir = test::temp_dir("cwd");
  // The whole rectangle (900 frames): several seconds of rendering and encoding.
  const test::Outcome r = test::run_and_signal(
      dir, {"render", "rectangle", "--controllers", "ctc", "--width", "320", "--height", "240", "-q", "--out", "v/clip.mp4"},
      sig, dir + "/v/clip.mp4.partial", 1.0);
  EXPECT_EQ(r.exit_code, 128 + sig) << r.out << r.err;
  EXPECT_EQ(test::tree(dir), std::vector<std::string>{}) << r.err;
  // ffmpeg was killed and waited for: no process still works in this test's folder (matched by
  // working directory, as the other signal's test runs the same command line at the same time).
  // Under AddressSanitizer, LeakSanitizer's tracer task can outlive armsim's exit by a moment.
  std::string left;
  for (int waited_ms = 0; waited_ms == 0 || (test::kAddressSanitizer && !left.empty() && waited_ms < 2000); waited_ms += 20) {
    if (waited_ms) usleep(20000);
    left.clear();
    for (const auto& proc : fs::directory_iterator("/proc")) {
      std::error_code ec;
      if (fs::read_symlink(proc.path() / "cwd", ec) == fs::path(dir) && !ec) left += proc.path().filename().string() + " ";
    }
  }
  EXPECT_EQ(left, "") << "processes still running in " << dir;
}

INSTANTIATE_TEST_SUITE_P(IntAndTerm, RuntimeSignals, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& info) { return std::string(info.param == SIGINT ? "SIGINT" : "SIGTERM"); });

}  // namespace
}  // namespace armsim
