// Frames of recorded runs, the same camera for all. Side by side: one viewport per controller,
// each showing the arm replayed from its recording (qpos into a scratch mjData, then kinematics
// only), the desired path, the end-effector's trace so far, the reference point, a zoom inset
// around the reference at millimetre scale, and optionally a text overlay and a live plot of the
// position error. Overlay: one viewport of the whole frame, every controller's arm drawn in its
// colour (controller_colour in decor.h), one trace per controller in its colour, path and
// reference once, a legend with each controller's error, and one error plot line per controller.
// The error plot's axis is one for all views and the whole video (ErrorAxis); the "path" camera
// keeps the path and the recorded hand positions near it in view.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <armsim/render/decor.h>
#include <armsim/arm/model.h>
#include <armsim/render/render_context.h>
#include <armsim/sim/run_recorder.h>
#include <armsim/scene/scene.h>

namespace armsim {

struct ViewSource {
  std::string label;         // e.g. the controller name
  const RunRecorder* run;    // must outlive the renderer
};

enum class Layout { kSideBySide, kOverlay };
// "side-by-side" or "overlay"; InputError naming --layout otherwise.
Layout parse_layout(const std::string& name);

struct FrameOptions {
  int width = 1280, height = 720;  // the whole frame (pixels); side-by-side views split it horizontally
  std::string camera = "path";     // a camera of the model, or "path" (a free camera framing the path)
  Layout layout = Layout::kSideBySide;
  bool overlay = true;             // text (name, time, error, ...) and the live error plot (not the layout)
  bool high_quality = false;       // shadows, floor reflections, 4x multisampling (slow in software)
  double plot_duration = 0;        // x range of the error plot (s); <= 0: the longest recording.
                                   // Also the part of the recordings the axis and camera are fitted to
  double zoom_mm = 10;             // width of the inset around the reference (mm); <= 0: no inset
  GlBackend gl = GlBackend::kOsmesa;
};

// Largest frame accepted. The offscreen buffer is sized to the frame, so the model's own
// offwidth x offheight (1920 x 1080 for arm3.xml) is not a limit.
constexpr int kMaxFrameWidth = 3840, kMaxFrameHeight = 2160;

// Widest zoom inset (mm): wider, the main view shows as much.
constexpr double kMaxZoomMm = 1000;

// Most controllers one overlay view can tell apart: one colour each.
constexpr int kMaxOverlaid = kControllerColours;

// Checks size, zoom, camera and the number of views before any work is done; InputError naming
// the option otherwise.
void validate_frame_options(const FrameOptions& options, const mjModel* model, int views);
// The camera names accepted by FrameOptions::camera for this model.
std::vector<std::string> camera_choices(const mjModel* model);

// The error plot's y axis, one for every view and frame: millimetres from 0, or log10 of
// millimetres (ticks at whole decades) when the errors span two decades or more.
struct ErrorAxis {
  float lo = 0, hi = 1;
  bool log = false;
};
// The axis of these recordings up to t_end (s): its top covers the largest error, start-up
// transient included; a log axis starts at the decade below the 1st percentile of the errors after
// the first second (of the whole run if it is 2 s or shorter), at most 6 decades below its top.
ErrorAxis fit_error_axis(const std::vector<const RunRecorder*>& runs, double t_end);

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

  // Draws the frame at time t (s) into the offscreen buffer.
  void draw(double t);
  // Reads the frame back as RGB24, top row first (width * height * 3 bytes).
  void read_rgb(unsigned char* rgb);
  // Re-renders the scene(s) of the last draw() with mjr_render only: no scene update, decoration
  // or overlay. The benchmark's floor for what a frame costs.
  void render_only();

  // What the frames show, for tests. The error plot's axis in view i (read from its figure); the
  // zoom inset's rectangle in view i (OpenGL pixels, from the bottom left; zero width without one);
  // the pixel a world point is drawn at in view i by the last draw() (column from the left, row
  // from the top, as read_rgb's rows; nullopt behind the camera).
  ErrorAxis error_axis(size_t view) const;
  mjrRect zoom_rect(size_t view) const;
  std::optional<Eigen::Vector2d> pixel_of(const Eigen::Vector3d& world, size_t view) const;

 private:
  struct View;
  // The constructor's steps, in order.
  void prepare_model(const Scene& scene);
  bool choose_camera(const mjvCamera& path_camera);
  void make_gl_context(int views);
  double make_views(const std::vector<ViewSource>& views);
  void fit_axis(const std::vector<const RunRecorder*>& runs, double plot_t);
  void keep_hands_in_view(const Scene& scene, const std::vector<const RunRecorder*>& runs, double plot_t);
  void prepare_zoom(const Scene& scene, const mjvCamera& path_camera);
  void make_figures(double plot_t);
  void advance(size_t index, double t);
  void build_scene(mjvScene& scn, size_t first, size_t last);
  void draw_zoom(View& owner, size_t first, size_t last, const mjrRect& viewport);
  void draw_overlay(const View& v, const mjrRect& viewport, double t);
  void draw_legend(const mjrRect& viewport, double t);
  bool overlaid() const { return options_.layout == Layout::kOverlay; }
  size_t viewports() const { return overlaid() ? 1 : views_.size(); }
  mjrRect viewport(size_t i) const;           // of viewport i (views_[i]'s; the overlay's is 0's)
  const View& owner_of(size_t view) const;    // the view whose scene and figure show `view`

  int width_, height_;
  FrameOptions options_;
  std::unique_ptr<GlContext> gl_;
  ModelPtr model_;  // the plant's model, for drawing only (payload visibility is set per view)
  DataPtr data_;    // scratch: qpos from a recording, then kinematics
  mjvOption vopt_;
  mjvCamera camera_;
  mjrContext con_;
  std::vector<mjvGeom> path_geoms_;  // the desired path: the same in every view and frame
  ErrorAxis axis_;
  int log_ticks_ = 0;  // on a log axis
  // The zoom inset: the path in segments short enough for millimetres, and a camera looking along
  // the path's plane's normal (lookat moved to the reference each frame).
  std::vector<mjvGeom> fine_path_geoms_;
  mjvCamera zoom_camera_;
  std::vector<std::unique_ptr<View>> views_;
  std::vector<unsigned char> readback_;
};

}  // namespace armsim
