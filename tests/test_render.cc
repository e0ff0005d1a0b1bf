// Tests of `armsim render` (through the binary, headless) and of the pieces behind it: the frame
// count, the recorder, and that observing a run changes none of its numbers.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <armsim/arm/plant.h>
#include <armsim/core/errors.h>
#include <armsim/render/decor.h>
#include <armsim/render/render.h>
#include <armsim/render/render_context.h>
#include <armsim/sim/run_recorder.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>
#include "support.h"
#include <armsim/render/video_encoder.h>
#include <armsim/core/subprocess.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 320, kHeight = 240, kFps = 25;
constexpr double kClipSeconds = 2;
// Frames at t = k / fps, k = 0 .. floor(duration * fps) - 1 (render.h): exactly 50 here.
constexpr long kClipFrames = 50;

// stdout of a shell command and its exit status.
struct Shell {
  int status;
  std::string out;
};
Shell shell(const std::string& cmd) {
  const test::CommandResult r = test::run_command(cmd);
  return {r.exit_code, r.output};
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

bool have_ffmpeg() { return test::have_tool("ffmpeg") && test::have_tool("ffprobe"); }

#define REQUIRE_FFMPEG() \
  ARMSIM_SKIP_WITHOUT(have_ffmpeg(), "ffmpeg/ffprobe not installed (Debian package ffmpeg): video tests skipped")

// Everything in `dir` whose name ends in .mp4 or .partial.
std::vector<std::string> video_files(const std::string& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() >= 4 && (name.rfind(".mp4") == name.size() - 4 || name.find(".partial") != std::string::npos))
      found.push_back(e.path().string());
  }
  return found;
}

// A clip of two controllers, kWidth x kHeight at kFps: kClipFrames frames unless `seconds` says otherwise.
std::string clip_args(const std::string& out, const std::string& scene = "rectangle", const std::string& extra = "",
                      double seconds = kClipSeconds) {
  return fmt::format("render {} --controllers ctc,constant --duration {} --width {} --height {} --fps {} -q --out {}{}",
                     scene, seconds, kWidth, kHeight, kFps, quoted(out), extra.empty() ? "" : " " + extra);
}

// A real H.264 stream of kWidth x kHeight with exactly `frames` frames.
void expect_h264(const std::string& video, long frames) {
  const Shell probe = shell("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                            "stream=codec_name,width,height,nb_read_frames -of default=noprint_wrappers=1 " + quoted(video));
  ASSERT_EQ(probe.status, 0) << probe.out;
  EXPECT_NE(probe.out.find("codec_name=h264"), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find(fmt::format("width={}", kWidth)), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find(fmt::format("height={}", kHeight)), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find(fmt::format("nb_read_frames={}\n", frames)), std::string::npos) << probe.out;
}

// The decoded frame at t (s) as RGB24, top row first; empty if ffmpeg fails.
std::string decode_frame(const std::string& video, double t) {
  const Shell frame = shell(fmt::format("ffmpeg -v error -ss {} -i {} -frames:v 1 -f rawvideo -pix_fmt rgb24 -", t, quoted(video)));
  return frame.status == 0 && frame.out.size() == static_cast<size_t>(3 * kWidth * kHeight) ? frame.out : std::string();
}

const unsigned char* pixel(const std::string& rgb, int x, int y) {
  return reinterpret_cast<const unsigned char*>(rgb.data()) + 3 * (y * kWidth + x);
}

// Variance of the grey levels: a picture with content, not one flat colour.
double grey_variance(const std::string& rgb) {
  double sum = 0, sum2 = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const unsigned char* p = pixel(rgb, x, y);
      const double g = (p[0] + p[1] + p[2]) / 3.0;
      sum += g;
      sum2 += g * g;
    }
  const double n = kWidth * kHeight;
  return sum2 / n - (sum / n) * (sum / n);
}

// Mean absolute difference per channel between the regions [x0, x0 + w) of two frames.
double mean_difference(const std::string& a, int ax, const std::string& b, int bx, int w) {
  double diff = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) diff += std::abs(pixel(a, ax + x, y)[c] - pixel(b, bx + x, y)[c]);
  return diff / (3.0 * w * kHeight);
}

// Pixels of the second controller's colour in the overlay (orange: red high, blue low).
long orange_pixels(const std::string& rgb) {
  long n = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const unsigned char* p = pixel(rgb, x, y);
      n += p[0] > 150 && p[1] > 50 && p[1] < 0.8 * p[0] && p[2] < 0.45 * p[0];
    }
  return n;
}

TEST(VideoFrameCount, IsDurationTimesFpsRoundedDown) {
  EXPECT_EQ(video_frame_count(kClipSeconds, kFps), kClipFrames);
  EXPECT_EQ(video_frame_count(36.0, 30), 1080);
  EXPECT_EQ(video_frame_count(0.07, 25), 1);  // 1.75 frames: the one at t = 0
  EXPECT_EQ(video_frame_count(0.001, 25), 1);  // never empty
  EXPECT_EQ(video_frame_count(0.1, 30), 3);    // 3.0000000000000004 in floating point
}

// A two-second, two-controller clip of each shipped scene rendered headless: a real H.264 stream
// with the exact frame count, and a decoded frame that shows something (not one flat colour).
class ComparisonClip : public ::testing::TestWithParam<std::string> {};

TEST_P(ComparisonClip, TwoSecondsSideBySide) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("clip_" + GetParam());
  const std::string out = dir + "/renders/clip.mp4";  // the parent directory is created
  const test::CommandResult r = test::run_armsim(clip_args(out, GetParam()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out)) << r.output;
  EXPECT_FALSE(fs::exists(out + ".partial"));
  expect_h264(out, kClipFrames);

  const std::string frame = decode_frame(out, 1);
  ASSERT_FALSE(frame.empty());
  EXPECT_GT(grey_variance(frame), 100.0) << "decoded frame is (nearly) uniform";
  // The two views (different controllers) are not copies of each other.
  EXPECT_GT(mean_difference(frame, 0, frame, kWidth / 2, kWidth / 2), 1.0) << "the two views look identical";
}

INSTANTIATE_TEST_SUITE_P(ShippedScenes, ComparisonClip,
                         ::testing::Values("rectangle", "circle", "puma_circle", "planar_circle"));

// A short clip of the 6-joint PUMA 560, side by side and overlaid: the same checks as the paper
// arm's clips (exact frame count, a picture with content, two different views, the orange arm).
TEST(RenderCommand, PumaClip) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("puma");
  const test::CommandResult r = test::run_armsim(clip_args(dir + "/puma.mp4", "puma_circle", "", 1.2));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_h264(dir + "/puma.mp4", 30);
  const std::string frame = decode_frame(dir + "/puma.mp4", 1);
  ASSERT_FALSE(frame.empty());
  EXPECT_GT(grey_variance(frame), 100.0) << "decoded frame is (nearly) uniform";
  EXPECT_GT(mean_difference(frame, 0, frame, kWidth / 2, kWidth / 2), 1.0) << "the two views look identical";

  const test::CommandResult o = test::run_armsim(clip_args(dir + "/overlay.mp4", "puma_circle", "--layout overlay", 1.2));
  ASSERT_EQ(o.exit_code, 0) << o.output;
  expect_h264(dir + "/overlay.mp4", 30);
  const std::string overlay = decode_frame(dir + "/overlay.mp4", 1);
  ASSERT_FALSE(overlay.empty());
  // The path camera frames the PUMA's hand, so less of the orange arm is in view than of the
  // paper arm's; side by side only the end-effector marker is orange.
  const long orange_overlay = orange_pixels(overlay), orange_side = orange_pixels(frame);
  EXPECT_GT(orange_overlay, 40) << "no orange arm in the PUMA overlay";
  EXPECT_GT(orange_overlay, 2 * orange_side) << orange_overlay << " orange pixels overlaid, " << orange_side << " side by side";
}

// Pixels that differ by more than `threshold` in some channel between columns [xa, xa + w) of
// `a` and [xb, xb + w) of `b` (RGB images of width x height).
long differing_pixels(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b, int xa, int xb, int w,
                      int width, int height, int threshold = 30) {
  long n = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = 3 * (static_cast<size_t>(y) * width + xa + x), j = 3 * (static_cast<size_t>(y) * width + xb + x);
      n += std::abs(a[i] - b[j]) > threshold || std::abs(a[i + 1] - b[j + 1]) > threshold ||
           std::abs(a[i + 2] - b[j + 2]) > threshold;
    }
  return n;
}

// One recorded state of the scene's plant at joint angles q (the observer the videos use).
RunRecorder record_pose(const Scene& scene, const Eigen::VectorXd& q) {
  Plant plant(scene.plant_model.get());
  plant.reset(q, Eigen::VectorXd::Zero(q.size()));
  RunRecorder rec;
  rec.observer()(plant, scene.path->sample(0));
  return rec;
}

// Every joint of the arm is drawn where its recording has it: two side-by-side views of the
// PUMA 560 that differ only in the wrist (joints 4 to 6) must differ in the picture, and two views
// of the same pose must not (no overlay text: it would differ with the error anyway).
TEST(SceneRendererJoints, EveryJointOfAPumaIsPosed) {
  const Scene scene = load_validated_scene(resolve_scene_path("puma_circle"));
  ASSERT_EQ(scene.plant_model->nq, 6);
  const Eigen::VectorXd q = scene.q0;
  Eigen::VectorXd wrist = q;
  wrist[3] += 1.2, wrist[4] -= 0.9, wrist[5] += 1.5;
  const RunRecorder a = record_pose(scene, q), b = record_pose(scene, wrist), c = record_pose(scene, q);
  FrameOptions o;
  o.width = 640, o.height = 360, o.overlay = false;
  auto frame = [&](const RunRecorder& left, const RunRecorder& right) {
    SceneRenderer renderer(scene, {{"left", &left}, {"right", &right}}, o);
    renderer.draw(0);
    std::vector<unsigned char> rgb(static_cast<size_t>(3) * o.width * o.height);
    renderer.read_rgb(rgb.data());
    return rgb;
  };
  const std::vector<unsigned char> same = frame(a, c), moved = frame(a, b);
  const int half = o.width / 2;
  // Columns [2, half - 2) of each view: the divider between them is drawn over their edges.
  EXPECT_EQ(differing_pixels(same, same, 2, half + 2, half - 4, o.width, o.height), 0) << "two views of one pose differ";
  EXPECT_GT(differing_pixels(moved, moved, 2, half + 2, half - 4, o.width, o.height), 200)
      << "the wrist joints (4-6) are not drawn";
}

// The overlay's voltages: every joint, three a line.
TEST(RenderText, VoltagesOfEveryJoint) {
  int lines = 0;
  Eigen::VectorXd v2(2), v6(6);
  v2 << 1, -0.5;
  v6 << 1, 2, 3, -4, -5, 6.25;
  EXPECT_EQ(format_voltages(v2, lines), "+1.00 -0.50 V");
  EXPECT_EQ(lines, 1);
  EXPECT_EQ(format_voltages(v6, lines), "+1.00 +2.00 +3.00\n-4.00 -5.00 +6.25 V");
  EXPECT_EQ(lines, 2);
}

// --layout overlay: one view of the whole frame, the second controller's arm and trace added in
// orange. The frame differs from the side-by-side one of the same instant, and has far more of the
// overlay colour (side by side, orange is only the small end-effector marker).
TEST(RenderCommand, OverlayClip) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("overlay");
  const test::CommandResult r = test::run_armsim(clip_args(dir + "/overlay.mp4", "rectangle", "--layout overlay"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_h264(dir + "/overlay.mp4", kClipFrames);
  // The side-by-side reference needs only the frames up to t = 1 s.
  const test::CommandResult s = test::run_armsim(clip_args(dir + "/sbs.mp4", "rectangle", "", 1.2));
  ASSERT_EQ(s.exit_code, 0) << s.output;

  const std::string overlay = decode_frame(dir + "/overlay.mp4", 1), side = decode_frame(dir + "/sbs.mp4", 1);
  ASSERT_FALSE(overlay.empty());
  ASSERT_FALSE(side.empty());
  EXPECT_GT(grey_variance(overlay), 100.0) << "decoded overlay frame is (nearly) uniform";
  EXPECT_GT(mean_difference(overlay, 0, side, 0, kWidth), 3.0) << "overlay and side-by-side frames look alike";
  const long orange_overlay = orange_pixels(overlay), orange_side = orange_pixels(side);
  EXPECT_GT(orange_overlay, 500) << "no orange arm in the overlay";
  EXPECT_GT(orange_overlay, 5 * orange_side) << orange_overlay << " orange pixels overlaid, " << orange_side << " side by side";
}

// The same clip through EGL (Mesa's software device here, a GPU elsewhere): only where EGL works.
TEST(RenderCommand, EglBackendRendersTheSameClip) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("egl");
  const test::CommandResult r = test::run_armsim(clip_args(dir + "/egl.mp4") + " --gl egl");
  ARMSIM_SKIP_WITHOUT(!(r.exit_code == 1 && r.output.find("EGL") != std::string::npos), "no usable EGL here:\n" + r.output);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Shell probe = shell("ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=nb_read_frames "
                            "-of csv=p=0 " + quoted(dir + "/egl.mp4"));
  EXPECT_EQ(probe.out, fmt::format("{}\n", kClipFrames));
}

// MuJoCo loads GL functions once per process, so a second platform must be refused.
TEST(GlContext, OneBackendPerProcess) {
  GlContext osmesa(GlBackend::kOsmesa);
  EXPECT_NE(osmesa.description().find("osmesa"), std::string::npos);
  EXPECT_THROW(GlContext{GlBackend::kEgl}, std::runtime_error);
  EXPECT_THROW(claim_gl_platform("glfw"), std::runtime_error);
  GlContext again(GlBackend::kOsmesa);  // the same one again is fine
  EXPECT_THROW(parse_gl_backend("vulkan"), InputError);
}

// Bad input: exit code 2, a message naming the option or file, and no video or partial file left.
TEST(RenderCommand, BadInputsExitWithTwoAndLeaveNoVideo) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("bad");
  const std::string out = dir + "/bad.mp4";
  std::ofstream(dir + "/a_file") << "not a directory";
  const struct {
    std::string args, mentions;
  } cases[] = {
      {"--width 321 --out " + out, "--width"},
      {"--width 8 --out " + out, "--width"},
      {"--height 2162 --out " + out, "--height"},
      {"--width 4000 --out " + out, "--width"},
      {"--fps 0 --out " + out, "--fps"},
      {"--fps 1000 --out " + out, "--fps"},
      {"--camera nowhere --out " + out, "--camera"},
      {"--gl vulkan --out " + out, "--gl"},
      {"--controllers ctc,nobody --out " + out, "nobody"},
      {"--layout diagonal --out " + out, "--layout"},
      {"--layout overlay --controllers ctc,constant,nmpc,ctc,constant,nmpc,ctc,constant,nmpc,ctc --out " + out, "at most 9"},
      {"--width 64 --controllers ctc,constant,nmpc,ctc,constant --out " + out, "--width"},
      {"--out " + dir + "/bad.avi", ".mp4"},
      {"--out " + dir + "/a_file/bad.mp4", "a_file"},
      {"--out /proc/armsim_test.mp4", "/proc/armsim_test.mp4"},
  };
  for (const auto& c : cases) {
    const test::CommandResult r = test::run_armsim("render rectangle --duration 0.2 -q " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mentions), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_TRUE(video_files(dir).empty()) << c.args;
  }
  EXPECT_FALSE(fs::exists("/proc/armsim_test.mp4.partial"));
}

// `render RUN_DIR...` replays what `compare` wrote: not one simulation, and the very bytes of a
// render that simulates (the series holds every logged state exactly; frames fall on them).
TEST(RenderCommand, SavedRunsGiveTheVideoOfASimulatedRender) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("replay");
  const std::string size = " --width 320 --height 240 -q";
  ASSERT_EQ(test::run_armsim("compare circle --controllers ctc,pid --duration 2 -q --no-figures --out " + dir + "/c").exit_code, 0);
  test::CommandResult r = test::run_armsim("render circle --controllers ctc,pid --duration 2" + size + " --out " + dir + "/sim.mp4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_armsim("render " + dir + "/c/ctc " + dir + "/c/pid" + size + " --out " + dir + "/replay.mp4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("from 2 saved runs"), std::string::npos) << r.output;
  EXPECT_EQ(test::read_file(dir + "/sim.mp4"), test::read_file(dir + "/replay.mp4"));
  const std::string frame = decode_frame(dir + "/replay.mp4", 1.2);
  EXPECT_FALSE(frame.empty());
  EXPECT_EQ(decode_frame(dir + "/sim.mp4", 1.2), frame);
  // The overlay too, and a shorter clip of the same runs.
  r = test::run_armsim("render circle --controllers ctc,pid --duration 1 --layout overlay" + size + " --out " + dir + "/sim_o.mp4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_armsim("render " + dir + "/c/ctc " + dir + "/c/pid --duration 1 --layout overlay" + size + " --out " + dir + "/replay_o.mp4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::read_file(dir + "/sim_o.mp4"), test::read_file(dir + "/replay_o.mp4"));
}

TEST(RenderCommand, BadSavedRunsExitWithTwoAndLeaveNoVideo) {
  REQUIRE_FFMPEG();
  const std::string dir = test::temp_dir("replay_bad");
  const std::string scene = test::write_temp_file("replay_bad/mine.toml", test::shipped_scene_text("rectangle"));
  ASSERT_EQ(test::run_armsim("compare " + scene + " --controllers ctc,pid --duration 1 -q --no-figures --out " + dir + "/a").exit_code, 0);
  ASSERT_EQ(test::run_armsim("run circle -c ctc --duration 1 -q --out " + dir + "/circle").exit_code, 0);
  const std::string out = " -q --width 320 --height 240 --out " + dir + "/v.mp4";
  const struct {
    std::string args, mentions;
  } cases[] = {
      {dir + "/a/ctc " + dir + "/circle", "not the scene of"},
      {dir + "/a/ctc " + dir + "/nothing", "not a run directory"},
      {dir + "/a/ctc --controllers pid", "--controllers"},
      {dir + "/a/ctc --set duration_s=2", "--set"},
      {dir + "/a/ctc --duration 5", "the runs hold 1 s"},
  };
  for (const auto& c : cases) {
    const test::CommandResult r = test::run_armsim("render " + c.args + out);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mentions), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_TRUE(video_files(dir).empty()) << c.args;
  }
  // The scene edited since the run: its hash no longer matches.
  std::ofstream(scene, std::ios::app) << "\n# edited\n";
  const test::CommandResult r = test::run_armsim("render " + dir + "/a/ctc" + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("has changed since the run"), std::string::npos) << r.output;
  EXPECT_TRUE(video_files(dir).empty());
}

// ffmpeg missing from PATH: exit 2 before anything is simulated, nothing written.
TEST(RenderCommand, MissingFfmpegExitsWithTwo) {
  const std::string dir = test::temp_dir("noffmpeg");
  const std::string saved = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", (dir + "/empty").c_str(), 1);  // the shell and armsim are found by full path
  const test::CommandResult r = test::run_armsim("render rectangle --duration 0.2 -q --out " + dir + "/v.mp4");
  setenv("PATH", saved.c_str(), 1);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("ffmpeg"), std::string::npos) << r.output;
  EXPECT_TRUE(video_files(dir).empty());
}

// An encoder that fails mid-way: a run-time failure (1), and the partial file is removed.
TEST(RenderCommand, FailingEncoderLeavesNoVideo) {
  const std::string dir = test::temp_dir("badffmpeg");
  fs::create_directories(dir + "/bin");
  const std::string fake = dir + "/bin/ffmpeg";
  std::ofstream(fake) << "#!/bin/sh\necho 'fake ffmpeg: refusing' >&2\nexit 3\n";
  fs::permissions(fake, fs::perms::owner_all);
  const std::string saved = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", (dir + "/bin:" + saved).c_str(), 1);
  const test::CommandResult r = test::run_armsim("render rectangle --duration 0.4 --width 64 --height 48 -q --out " + dir + "/v.mp4");
  setenv("PATH", saved.c_str(), 1);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("ffmpeg"), std::string::npos) << r.output;
  EXPECT_TRUE(video_files(dir).empty());
}

// Rendering hooks into the run as an observer: the time series with the recorder attached is
// byte for byte the one without, and the recorder saw exactly the logged states.
TEST(RunRecorder, ObservingChangesNoSimulatedNumber) {
  const Scene scene = load_validated_scene(resolve_scene_path("circle"));  // with a payload event
  for (const std::string controller : {"ctc", "constant"}) {
    RunOptions plain;
    plain.duration = 26;  // past the payload change at 25 s
    const RunResult a = run_scene(scene, controller, plain);
    RunRecorder recorder;
    RunOptions observed = plain;
    observed.observer = recorder.observer();
    const RunResult b = run_scene(scene, controller, observed);

    ASSERT_EQ(a.series.columns, b.series.columns);
    ASSERT_EQ(a.series.values.size(), b.series.values.size());
    EXPECT_EQ(std::memcmp(a.series.values.data(), b.series.values.data(), a.series.values.size() * sizeof(double)), 0)
        << controller;

    ASSERT_EQ(recorder.states().size(), b.series.rows());
    const int q1 = b.series.column("q1"), ee_x = b.series.column("ee_x"), ref_x = b.series.column("ref_x"),
              v1 = b.series.column("v1"), payload = b.series.column("payload_kg"), t = b.series.column("t");
    for (size_t row = 0; row < b.series.rows(); ++row) {
      const RecordedState& s = recorder.states()[row];
      ASSERT_EQ(s.t, b.series.at(row, t));
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(s.q[k], b.series.at(row, q1 + k));
        ASSERT_EQ(s.ee[k], b.series.at(row, ee_x + k));
        ASSERT_EQ(s.ref[k], b.series.at(row, ref_x + k));
        ASSERT_EQ(s.volts[k], b.series.at(row, v1 + k));
      }
      ASSERT_EQ(s.payload_kg, b.series.at(row, payload));
    }
    EXPECT_EQ(recorder.states().back().payload_kg, 8.0);
  }
}

TEST(RunRecorder, InterpolatesPositionsAndHoldsVoltagesAndPayload) {
  const Scene scene = load_validated_scene(resolve_scene_path("rectangle"));
  RunRecorder rec;
  RunOptions o;
  o.duration = 0.05;
  o.observer = rec.observer();
  run_scene(scene, "ctc", o);
  ASSERT_EQ(rec.states().size(), 6u);  // t = 0, 0.01, ..., 0.05
  const RecordedState& a = rec.states()[2];
  const RecordedState& b = rec.states()[3];
  const RecordedState mid = rec.at(0.5 * (a.t + b.t));
  EXPECT_NEAR((mid.q - 0.5 * (a.q + b.q)).norm(), 0, 1e-12);
  EXPECT_NEAR((mid.ee - 0.5 * (a.ee + b.ee)).norm(), 0, 1e-12);
  EXPECT_NEAR((mid.ref - 0.5 * (a.ref + b.ref)).norm(), 0, 1e-12);
  EXPECT_EQ(mid.volts, a.volts);
  EXPECT_EQ(rec.at(-1).t, 0);
  EXPECT_EQ(rec.at(99).t, rec.states().back().t);
  EXPECT_EQ(rec.index_at(b.t), 3u);
  EXPECT_EQ(rec.index_at(b.t - 1e-9), 2u);
}

// ---- armsim plot


// A run of `armsim run`, and beside it a stand-in for an NMPC run: the same numbers with NMPC's
// diagnostic columns (cost, delta V, its bound, the adaptive weights) in place of CTC's.
void make_runs(const std::string& dir) {
  const test::CommandResult r = test::run_armsim("run rectangle -c ctc --duration 12 -q -o " + dir + "/ctc");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  fs::create_directories(dir + "/nmpc");
  std::ifstream in(dir + "/ctc/timeseries.csv");
  std::ofstream out(dir + "/nmpc/timeseries.csv");
  std::string line;
  std::getline(in, line);
  const size_t cut = line.find(",diag_");  // the base columns end here
  const long base_columns = std::count(line.begin(), line.begin() + static_cast<long>(cut), ',') + 1;
  out << line.substr(0, cut) << ",diag_cost,diag_delta_v,diag_bound,diag_q_weight,diag_r_weight\n";
  while (std::getline(in, line)) {
    size_t pos = 0;
    for (long c = 0; c < base_columns; ++c) pos = line.find(',', pos) + 1;
    const double t = std::stod(line);
    out << line.substr(0, pos - 1)
        << fmt::format(",{},{},{},{},{}\n", std::exp(-t), -0.2 * std::exp(-t), -0.1 * std::exp(-t), 1 / (1 + t), t / (1 + t));
  }
  std::ofstream(dir + "/nmpc/summary.json") << R"({"controller": "nmpc", "scene": "rectangle", "sample_time_s": 0.2})";
  std::ofstream timing(dir + "/nmpc/timing.csv");
  timing << "t,compute_us\n";
  for (int k = 0; k < 60; ++k) timing << 0.2 * k << "," << 40000 + 500 * (k % 5) << "\n";
}

// The diagnostics figure has a panel for every diag_* column (nmpc logs 14), each named on its axis.
TEST(PlotCommand, EveryDiagnosticColumnIsDrawn) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  const std::string dir = test::temp_dir("plot_diag");
  ASSERT_EQ(test::run_armsim("run rectangle -c nmpc --duration 1 -q --out " + dir + "/nmpc").exit_code, 0);
  const test::CommandResult r = test::run_armsim("plot " + dir + "/nmpc --out " + dir + "/figs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir + "/nmpc/timeseries.csv");
  std::string header;
  std::getline(in, header);
  std::vector<std::string> diag;
  std::stringstream columns(header);
  for (std::string c; std::getline(columns, c, ',');)
    if (c.rfind("diag_", 0) == 0) diag.push_back(c.substr(5));
  ASSERT_GT(diag.size(), 8u);
  // Each panel's axis names the column and its unit, as timeseries.columns.csv gives it.
  std::map<std::string, std::string> units;
  std::ifstream docs(dir + "/nmpc/timeseries.columns.csv");
  for (std::string line; std::getline(docs, line);)
    if (line.rfind("diag_", 0) == 0) {
      const size_t first = line.find(','), second = line.find(',', first + 1);
      units[line.substr(5, first - 5)] = line.substr(first + 1, second - first - 1);
    }
  ASSERT_EQ(units.size(), diag.size());
  const std::string svg = test::read_file(dir + "/figs/diagnostics_nmpc.svg");
  for (const std::string& d : diag) {
    ASSERT_FALSE(units[d].empty()) << d << " has no unit";
    EXPECT_NE(svg.find(">" + d + " (" + units[d] + ")<"), std::string::npos) << d << " has no panel with its unit";
  }
  // As many curves as diag_* columns (gnuplot's SVG groups each curve as gnuplot_plot_N).
  size_t curves = 0;
  for (size_t at = svg.find("<g id=\"gnuplot_plot_"); at != std::string::npos; at = svg.find("<g id=\"gnuplot_plot_", at + 1)) ++curves;
  EXPECT_EQ(curves, diag.size());
}

TEST(PlotCommand, DrawsThePapersFiguresAsPngAndSvg) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  const std::string dir = test::temp_dir("plot");
  make_runs(dir);
  const test::CommandResult r = test::run_armsim("plot " + dir + "/nmpc " + dir + "/ctc --out " + dir + "/figs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("arning"), std::string::npos) << "gnuplot warned:\n" << r.output;
  for (const char* fig : {"fig06_path_3d", "fig07_position_errors", "fig08_ee_velocities", "fig09_joint_velocities_voltages",
                          "fig11_compute_time", "fig12_lyapunov", "fig13_lyapunov_difference", "fig14_corner_xy",
                          "fig21_squared_error_sum", "diagnostics_ctc", "diagnostics_nmpc"}) {
    const std::string png = test::read_file(dir + "/figs/" + fig + ".png");
    ASSERT_GT(png.size(), 1000u) << fig;
    EXPECT_EQ(png.substr(1, 3), "PNG") << fig;
    const std::string svg = test::read_file(dir + "/figs/" + fig + ".svg");
    EXPECT_NE(svg.find("<svg"), std::string::npos) << fig;
    if (std::string(fig).rfind("fig", 0) == 0 && std::string(fig) != "fig12_lyapunov" && std::string(fig) != "fig13_lyapunov_difference") {
      EXPECT_NE(svg.find(">ctc"), std::string::npos) << fig << ": legend lacks ctc";
      EXPECT_NE(svg.find(">nmpc"), std::string::npos) << fig << ": legend lacks nmpc";
    }
  }
  EXPECT_NE(test::read_file(dir + "/figs/fig07_position_errors.svg").find("e_x (mm)"), std::string::npos);
  EXPECT_NE(test::read_file(dir + "/figs/plots.gp").find("pngcairo"), std::string::npos);
}

// The joint figure (fig09) of a 2-joint (planar) and a 6-joint (PUMA 560) run, alone and
// together: one row of velocity and voltage per joint, as many rows as the arm has joints.
TEST(PlotCommand, JointFiguresForTwoAndSixJoints) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  const std::string dir = test::temp_dir("plot_joints");
  ASSERT_EQ(test::run_armsim("run planar_circle -c ctc --duration 2 -q -o " + dir + "/planar").exit_code, 0);
  ASSERT_EQ(test::run_armsim("run puma_rectangle -c ctc --duration 2 -q -o " + dir + "/puma").exit_code, 0);
  const struct {
    std::string runs, figs;
    int joints;
  } cases[] = {{dir + "/planar", "planar_figs", 2}, {dir + "/puma", "puma_figs", 6},
               {dir + "/planar " + dir + "/puma", "both_figs", 6}};
  for (const auto& c : cases) {
    const test::CommandResult r = test::run_armsim("plot " + c.runs + " --out " + dir + "/" + c.figs);
    ASSERT_EQ(r.exit_code, 0) << c.figs << "\n" << r.output;
    EXPECT_EQ(r.output.find("arning"), std::string::npos) << "gnuplot warned:\n" << r.output;
    const std::string svg = test::read_file(dir + "/" + c.figs + "/fig09_joint_velocities_voltages.svg");
    for (int j = 1; j <= 6; ++j) {
      const bool drawn = j <= c.joints;
      EXPECT_EQ(svg.find(fmt::format("dq{}/dt (deg/s)", j)) != std::string::npos, drawn) << c.figs << ": joint " << j;
      EXPECT_EQ(svg.find(fmt::format("v{} (V)", j)) != std::string::npos, drawn) << c.figs << ": joint " << j;
    }
    EXPECT_NE(test::read_file(dir + "/" + c.figs + "/plots.gp").find(fmt::format("layout {},2", c.joints)), std::string::npos)
        << c.figs;
    for (const char* fig : {"fig06_path_3d", "fig07_position_errors", "fig08_ee_velocities", "fig21_squared_error_sum"})
      EXPECT_TRUE(fs::exists(dir + "/" + c.figs + "/" + fig + ".png")) << c.figs << ": " << fig;
  }
  // A run whose header names a joint angle without its velocity or voltage: refused, naming it.
  fs::create_directories(dir + "/cut");
  std::ifstream in(dir + "/planar/timeseries.csv");
  std::ofstream out(dir + "/cut/timeseries.csv");
  std::string line;
  std::getline(in, line);
  const size_t v2 = line.find(",v2,");
  ASSERT_NE(v2, std::string::npos) << line;
  out << line.substr(0, v2) << ",w2," << line.substr(v2 + 4) << "\n" << in.rdbuf();
  out.close();
  fs::copy_file(dir + "/planar/summary.json", dir + "/cut/summary.json");
  const test::CommandResult bad = test::run_armsim("plot " + dir + "/cut --out " + dir + "/cut_figs");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("no column 'v2'"), std::string::npos) << bad.output;
}

TEST(PlotCommand, SmoothPathHasNoCornerFigure) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("gnuplot"), "gnuplot not installed (Debian package gnuplot-nox)");
  const std::string dir = test::temp_dir("plot_circle");
  ASSERT_EQ(test::run_armsim("run circle -c ctc --duration 3 -q -o " + dir + "/ctc").exit_code, 0);
  const test::CommandResult r = test::run_armsim("plot " + dir + "/ctc --out " + dir + "/figs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/figs/fig06_path_3d.png"));
  EXPECT_FALSE(fs::exists(dir + "/figs/fig14_corner_xy.png"));
  EXPECT_FALSE(fs::exists(dir + "/figs/fig12_lyapunov.png"));  // CTC has no Lyapunov function
}

TEST(PlotCommand, BadRunDirectoriesExitWithTwo) {
  const std::string dir = test::temp_dir("plot_bad");
  fs::create_directories(dir + "/empty");
  fs::create_directories(dir + "/nosummary");
  std::ofstream(dir + "/nosummary/timeseries.csv") << "t,dp\n0,0\n";
  fs::create_directories(dir + "/short");
  std::ofstream(dir + "/short/timeseries.csv") << "t,dp\n0,0\n0.01,0\n";
  std::ofstream(dir + "/short/summary.json") << R"({"controller": "x"})";
  const struct {
    std::string run, mentions;
  } cases[] = {{dir + "/missing", "missing: not a run directory"},
               {dir + "/empty", "empty/timeseries.csv"},
               {dir + "/nosummary", "nosummary/summary.json"},
               {dir + "/short", "no column 'ref_x'"}};
  for (const auto& c : cases) {
    const test::CommandResult r = test::run_armsim("plot " + c.run + " --out " + dir + "/figs");
    EXPECT_EQ(r.exit_code, 2) << c.run << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mentions), std::string::npos) << r.output;
  }
}

// ---- armsim view (needs an X server: Xvfb through xvfb-run)

TEST(ViewCommand, OpensRunsScriptedKeysAndCloses) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("xvfb-run"), "xvfb-run not installed (Debian package xvfb)");
  // Every key once (speed, payload, next controller, pause, step, resume, reset, help), then close.
  const Shell r = shell(std::string("xvfb-run -a -s '-screen 0 800x600x24' ") + ARMSIM_BINARY +
                        " view rectangle --width 640 --height 480 --frames 40 "
                        "--keys plus,p,tab,space,right,right,space,backspace,minus,h 2>&1");
  EXPECT_EQ(r.status, 0) << r.out;
}

// The viewer on the arms of 6 and 2 joints (the same keys).
TEST(ViewCommand, OpensArmsOfSixAndTwoJoints) {
  ARMSIM_SKIP_WITHOUT(test::have_tool("xvfb-run"), "xvfb-run not installed (Debian package xvfb)");
  // Under ASan, Mesa's X driver leaves two 56-byte blocks from a library it has already unloaded
  // (LeakSanitizer cannot name it, so no suppression can match): the viewer's own memory is
  // checked by OpensRunsScriptedKeysAndCloses there, these arms in the normal build.
  if (test::kAddressSanitizer) GTEST_SKIP() << "Mesa's unattributable X-driver leak under LeakSanitizer";
  for (const char* scene : {"puma_circle", "planar_circle"}) {
    const Shell r = shell(std::string("xvfb-run -a -s '-screen 0 800x600x24' ") + ARMSIM_BINARY + " view " + scene +
                          " --width 640 --height 480 --frames 30 --keys plus,p,space,right,space,backspace,h 2>&1");
    EXPECT_EQ(r.status, 0) << scene << "\n" << r.out;
  }
}

TEST(ViewCommand, BadOptionsExitWithTwoBeforeOpeningAWindow) {
  const struct {
    std::string args, mentions;
  } cases[] = {{"--keys space,warp", "warp"}, {"--controller nobody", "nobody"}, {"--speed 0", "--speed"}};
  for (const auto& c : cases) {
    const test::CommandResult r = test::run_armsim("view rectangle " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mentions), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace armsim
