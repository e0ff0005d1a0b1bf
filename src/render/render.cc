#include <armsim/render/render.h>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/staging.h>
#include <armsim/report/outputs.h>
#include <armsim/sim/run_recorder.h>
#include <armsim/sim/simulation.h>
#include <armsim/render/video_encoder.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/progress.h>
#include <armsim/core/text.h>

namespace armsim {
namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

long video_frame_count(double duration, int fps) {
  return std::max(1L, static_cast<long>(std::floor(duration * fps + 1e-9)));
}

void validate_video_options(const Scene& scene, const VideoOptions& o, bool registered) {
  if (o.controllers.empty()) throw InputError("--controllers: give at least one controller name");
  if (registered)
    for (const std::string& c : o.controllers) find_controller(c);
  if (o.fps < 1 || o.fps > kMaxFps) throw InputError(fmt::format("--fps {}: must be between 1 and {}", o.fps, kMaxFps));
  if (!(o.duration < 0)) check_duration(o.duration, "--duration");  // NaN too
  check_output_file(o.out, "--out");
  if (!ends_with(o.out, ".mp4")) throw InputError(fmt::format("--out {}: the video file name must end in .mp4", o.out));
  validate_frame_options(o.frame, scene.plant_model.get(), static_cast<int>(o.controllers.size()));
  if (find_executable(o.ffmpeg).empty())
    throw InputError(fmt::format("'{}' not found on PATH: video encoding needs the ffmpeg command (Debian package ffmpeg)",
                                 o.ffmpeg));
  if (find_executable(o.ffprobe).empty())
    throw InputError(fmt::format("'{}' not found on PATH: the finished video is checked with ffprobe (Debian package ffmpeg)",
                                 o.ffprobe));
}

namespace {

// Fails now, not after minutes of simulation, if the staged video cannot be written.
void check_writable(const Staged& video, const VideoOptions& o) {
  if (!std::ofstream(video.path(), std::ios::binary | std::ios::trunc))
    throw InputError(fmt::format("--out {}: cannot write {}", o.out, video.path()));
}

// Draws, encodes and checks the frames of the recordings, then renames the video into place.
void encode_recordings(const Scene& scene, const std::vector<RunRecorder>& recorders, const VideoOptions& o,
                       double duration, Staged& video, VideoResult& result) {
  const long frames = video_frame_count(duration, o.fps);
  std::vector<ViewSource> views;
  for (size_t i = 0; i < o.controllers.size(); ++i) views.push_back({o.controllers[i], &recorders[i]});
  FrameOptions frame = o.frame;
  if (frame.plot_duration <= 0) frame.plot_duration = duration;

  const auto t_render = std::chrono::steady_clock::now();
  SceneRenderer renderer(scene, views, frame);
  result.gl = renderer.gl_description();
  if (!o.quiet) fmt::print(stderr, "  rendering {} frames of {}x{} at {} fps with {}\n", frames, frame.width,
                           frame.height, o.fps, result.gl);
  std::vector<unsigned char> rgb(static_cast<size_t>(3) * frame.width * frame.height);
  VideoEncoder encoder(video.path(), frame.width, frame.height, o.fps, o.ffmpeg);
  ProgressLine progress;
  for (long k = 0; k < frames; ++k) {
    throw_if_interrupted();
    renderer.draw(static_cast<double>(k) / o.fps);
    renderer.read_rgb(rgb.data());
    encoder.write(rgb.data());
    if (!o.quiet && (k % 10 == 9 || k + 1 == frames))
      progress.update(fmt::format("  frame {:>6}/{} ({:.1f} frames/s)", k + 1, frames, (k + 1) / seconds_since(t_render)));
  }
  encoder.finish();
  if (!o.quiet) progress.finish();
  result.render_seconds = seconds_since(t_render);

  // The file must hold every frame sent: a full disk can leave a truncated file behind an exit 0.
  const long probed = probe_video_frames(video.path(), o.ffprobe);
  if (probed != frames)
    throw std::runtime_error(fmt::format("{}: ffprobe counts {} frames, {} were encoded", video.path(), probed, frames));
  throw_if_interrupted();
  video.commit();
  result.path = o.out;
  result.frames = frames;
}

}  // namespace

VideoResult render_video(const Scene& scene, const VideoOptions& o) {
  validate_video_options(scene, o);
  // Every controller reads its table and weights before anything is written.
  std::vector<std::unique_ptr<SceneStepper>> steppers;
  for (const std::string& c : o.controllers) steppers.push_back(std::make_unique<SceneStepper>(scene, c));
  Staged video(o.out, Staged::Kind::kFile);
  check_writable(video, o);

  VideoResult result;
  const auto t_sim = std::chrono::steady_clock::now();
  std::vector<RunRecorder> recorders(o.controllers.size());
  for (size_t i = 0; i < o.controllers.size(); ++i) {
    RunOptions ro;
    ro.duration = o.duration;
    ro.observer = recorders[i].observer();
    ro.progress = progress_printer("simulating " + scene.name + " / " + o.controllers[i], o.quiet);
    const RunResult r = run_scene(*steppers[i], scene, ro);
    steppers[i].reset();
    if (r.stop_signal) throw Interrupted(r.stop_signal);
    if (!r.complete) throw std::runtime_error(fmt::format("{}: {}; no video written", o.controllers[i], r.incomplete_reason));
  }
  result.simulate_seconds = seconds_since(t_sim);
  encode_recordings(scene, recorders, o, o.duration >= 0 ? o.duration : scene.duration, video, result);
  return result;
}

VideoResult render_recordings(const Scene& scene, const std::vector<RunRecorder>& recorders, const VideoOptions& o) {
  validate_video_options(scene, o, /*registered=*/false);
  if (recorders.size() != o.controllers.size())
    throw std::invalid_argument("render_recordings: one recording per view name");
  double recorded = INFINITY;
  for (const RunRecorder& r : recorders) recorded = std::min(recorded, r.end_time());
  if (o.duration > recorded + 1e-9)
    throw InputError(fmt::format("--duration {}: the runs hold {} s", o.duration, recorded));
  Staged video(o.out, Staged::Kind::kFile);
  check_writable(video, o);
  VideoResult result;
  encode_recordings(scene, recorders, o, o.duration >= 0 ? o.duration : recorded, video, result);
  return result;
}

}  // namespace armsim
