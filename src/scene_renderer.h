// Side-by-side frames of recorded runs: one viewport per controller, the same camera in each.
// Each view shows the arm replayed from its recording (qpos into a scratch mjData, then
// kinematics only), the desired path, the end-effector's trace so far, the reference point, and
// optionally a text overlay and a live plot of the position error.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "model.h"
#include "render_context.h"
#include "run_recorder.h"
#include "scene.h"

namespace armsim {

struct ViewSource {
  std::string label;         // e.g. the controller name
  const RunRecorder* run;    // must outlive the renderer
};

struct FrameOptions {
  int width = 1280, height = 720;  // the whole frame (pixels); views split it horizontally
  std::string camera = "path";     // a camera of the model, or "path" (a free camera framing the path)
  bool overlay = true;             // text (name, time, error, voltages) and the live error plot
  bool high_quality = false;       // shadows, floor reflections, 4x multisampling (slow in software)
  double plot_duration = 0;        // x range of the error plot (s); <= 0: the longest recording
  GlBackend gl = GlBackend::kOsmesa;
};

// Largest frame accepted. The offscreen buffer is sized to the frame, so the model's own
// offwidth x offheight (1920 x 1080 for arm3.xml) is not a limit.
constexpr int kMaxFrameWidth = 3840, kMaxFrameHeight = 2160;

// Checks size and camera before any work is done; InputError naming the option otherwise.
void validate_frame_options(const FrameOptions& options, const mjModel* model, int views);
// The camera names accepted by FrameOptions::camera for this model.
std::vector<std::string> camera_choices(const mjModel* model);

class SceneRenderer {
 public:
  // Creates the GL context (one backend per process: see render_context.h).
  SceneRenderer(const Scene& scene, std::vector<ViewSource> views, const FrameOptions& options);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  std::string gl_description() const;

  // Draws every view at time t (s) into the offscreen buffer.
  void draw(double t);
  // Reads the frame back as RGB24, top row first (width * height * 3 bytes).
  void read_rgb(unsigned char* rgb);
  // Re-renders the scenes of the last draw() with mjr_render only: no scene update, decoration
  // or overlay. The benchmark's floor for what a frame costs.
  void render_only();

 private:
  struct View;
  void update_view(View& v, double t);
  void draw_overlay(const View& v, const mjrRect& viewport, double t);

  int width_, height_;
  FrameOptions options_;
  std::unique_ptr<GlContext> gl_;
  ModelPtr model_;  // the plant's model, for drawing only (payload visibility is set per view)
  DataPtr data_;    // scratch: qpos from a recording, then kinematics
  mjvOption vopt_;
  mjvCamera camera_;
  mjrContext con_;
  std::vector<mjvGeom> path_geoms_;  // the desired path: the same in every view and frame
  std::vector<std::unique_ptr<View>> views_;
  std::vector<unsigned char> readback_;
};

}  // namespace armsim
