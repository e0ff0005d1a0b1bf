// `armsim render`: an MP4 of several controllers on one scene, side by side or overlaid. Each
// controller's run is simulated first with a RunRecorder observer (so the simulated numbers are
// exactly those of `armsim run`), then the recordings are replayed frame by frame and piped to
// ffmpeg.
#pragma once

#include <string>
#include <vector>

#include <armsim/scene/scene.h>
#include <armsim/render/scene_renderer.h>
#include <armsim/sim/run_recorder.h>

namespace armsim {

struct VideoOptions {
  std::vector<std::string> controllers;
  std::string out;      // must end in .mp4; written as OUT.partial, renamed when complete and checked
  FrameOptions frame;
  int fps = 25;
  double duration = -1;  // simulated seconds; < 0: the scene's
  bool quiet = false;    // no progress on stderr
  std::string ffmpeg = "ffmpeg", ffprobe = "ffprobe";
};

struct VideoResult {
  std::string path;
  long frames = 0;
  double simulate_seconds = 0, render_seconds = 0;  // wall clock
  std::string gl;                                    // the GL implementation used
};

constexpr int kMaxFps = 120;

// Frames at t_k = k / fps for k = 0 .. N-1, N = floor(duration * fps) (at least 1): the clip lasts
// exactly `duration` seconds when that is a whole number of frames (2 s at 25 fps: 50 frames,
// the last showing t = 1.96 s).
long video_frame_count(double duration, int fps);

// Every check that needs no simulation: controllers (registered ones, if `registered`), fps,
// output name and directory, frame size, camera, ffmpeg. InputError naming the option or file.
void validate_video_options(const Scene& scene, const VideoOptions& options, bool registered = true);

// Validates, simulates, renders, encodes and checks the file with ffprobe (frame count). On any
// failure, a run that ended early or SIGINT / SIGTERM (Interrupted) the partial file is removed
// and nothing is left at options.out (an existing file there is only replaced on success).
VideoResult render_video(const Scene& scene, const VideoOptions& options);
// The same from recordings made before (saved runs read back: RunRecorder::from_series), one per
// name in options.controllers, on the scene they ran; no simulation. The video lasts
// options.duration if given (at most the shortest recording), else the shortest recording.
VideoResult render_recordings(const Scene& scene, const std::vector<RunRecorder>& recorders, const VideoOptions& options);

}  // namespace armsim
