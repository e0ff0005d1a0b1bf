// The commands that show runs: render (side-by-side or overlaid MP4), plot (the paper's figures), view.
#include <fmt/format.h>

#include <memory>
#include <optional>
#include <sstream>

#include "commands.h"
#include <armsim/core/errors.h>
#include <armsim/experiment/replay.h>
#include <armsim/report/plots.h>
#include <armsim/render/render.h>
#include <armsim/scene/scene.h>
#include <armsim/core/staging.h>
#include <armsim/render/viewer.h>

namespace armsim {
namespace {

std::vector<std::string> split_names(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

struct RenderCli {
  std::vector<std::string> sources;  // one scene, or run directories
  std::string controllers = "ctc", out, camera = "path", gl = "osmesa", layout = "side-by-side";
  CLI::Option *controllers_option = nullptr, *set_option = nullptr;
  int width = 1280, height = 720, fps = 25;
  double zoom_mm = 10;
  std::optional<double> duration;
  std::vector<std::string> overrides;
  bool overlay = true, high_quality = false, quiet = false;
};

VideoOptions video_options(const RenderCli& c) {
  VideoOptions o;
  o.out = c.out;
  o.fps = c.fps;
  o.duration = checked_duration(c.duration);
  o.quiet = c.quiet;
  o.frame.width = c.width;
  o.frame.height = c.height;
  o.frame.camera = c.camera;
  o.frame.layout = parse_layout(c.layout);
  o.frame.overlay = c.overlay;
  o.frame.high_quality = c.high_quality;
  o.frame.zoom_mm = c.zoom_mm;
  o.frame.gl = parse_gl_backend(c.gl);
  return o;
}

// Saved runs replayed (experiment/replay.h): they name their controllers and their scene.
int command_render_runs(const RenderCli& c) {
  if (c.controllers_option->count() || c.set_option->count())
    throw InputError("--controllers, --set: render of run directories replays them as they ran (their "
                     "controllers, their scene); give a scene instead to simulate afresh");
  const VideoResult v = render_saved_runs(c.sources, video_options(c));
  fmt::print("{}: {} frames, {}x{} at {} fps from {} saved runs ({:.1f} s rendering and encoding)\n", v.path, v.frames,
             c.width, c.height, c.fps, c.sources.size(), v.render_seconds);
  return 0;
}

int command_render(const RenderCli& c) {
  if (c.sources.size() > 1 || is_run_directory(c.sources.front())) return command_render_runs(c);
  const Scene scene = load_checked_scene(c.sources.front(), true, c.overrides);
  VideoOptions o = video_options(c);
  o.controllers = split_names(c.controllers);
  const VideoResult r = render_video(scene, o);
  fmt::print("{}: {} frames, {}x{} at {} fps ({:.1f} s simulating, {:.1f} s rendering and encoding)\n", r.path,
             r.frames, c.width, c.height, c.fps, r.simulate_seconds, r.render_seconds);
  return 0;
}

struct PlotCli {
  std::vector<std::string> runs;
  std::string out;
};

int command_plot(const PlotCli& c) {
  for (const std::string& r : c.runs) check_path_option(r, "run directory");
  check_output_directory(c.out, "--out");
  const PlotResult r = plot_runs(c.runs, c.out);
  fmt::print("{} figures (PNG, SVG and PDF) in {}; script {}\n", r.figures.size() / 3, c.out, r.script);
  return 0;
}

struct ViewCli {
  std::string scene, controller = "ctc", keys;
  std::vector<std::string> overrides;
  ViewerOptions options;
};

int command_view(ViewCli& c) {
  const Scene scene = load_checked_scene(c.scene, true, c.overrides);
  c.options.controller = c.controller;
  c.options.keys = split_names(c.keys);
  run_viewer(scene, c.options);
  return 0;
}

}  // namespace

void add_render_commands(CLI::App& app, CommandActions& actions) {
  auto rc = std::make_shared<RenderCli>();
  CLI::App* render = app.add_subcommand(
      "render", "Render controllers on one scene, side by side or overlaid, into an H.264 MP4 (off-screen, needs ffmpeg):\n"
      "simulated afresh (SCENE --controllers a,b) or replayed from saved runs (RUN_DIR... as `run` and `compare`\n"
      "wrote them: no simulation, the same frames)");
  render->add_option("sources", rc->sources, "A scene file or name, or run directories (each with summary.json)")
      ->required()
      ->type_name("SCENE|RUN_DIR...");
  rc->controllers_option = render->add_option("--controllers", rc->controllers,
                     "Comma-separated controller names: one view each, or one colour each with --layout overlay "
                     "(with a scene; run directories name their own)")
      ->capture_default_str();
  render->add_option("--out,-o", rc->out, "Output video (.mp4); parent directories are created")->required();
  render->add_option("--width", rc->width, "Frame width in pixels (even)")->capture_default_str();
  render->add_option("--height", rc->height, "Frame height in pixels (even)")->capture_default_str();
  render->add_option("--fps", rc->fps, "Frames per second of video")->capture_default_str();
  render->add_option("--camera", rc->camera, "'path' (framing the path and the hand) or a camera of the model (front, oblique)")->capture_default_str();
  add_duration_option(render, rc->duration);
  rc->set_option = add_set_option(render, rc->overrides);
  std::string colours;
  for (int i = 0; i < kMaxOverlaid; ++i) colours += fmt::format("{}{}", i > 0 ? ", " : "", controller_colour(i).name);
  render->add_option("--layout", rc->layout,
                     fmt::format("side-by-side: one view per controller, the same camera. overlay: one view; each "
                                 "controller's arm and trace (at most {}) in its colour: {} (Okabe-Ito with Tol's wine and indigo, colour-blind "
                                 "safe), named in the legend", kMaxOverlaid, colours))
      ->capture_default_str();
  render->add_option("--zoom", rc->zoom_mm,
                     "Width (mm) of the inset around the reference showing path, traces and hands at millimetre "
                     "scale; 0: no inset")
      ->capture_default_str()
      ->type_name("MM");
  render->add_flag("--overlay,!--no-overlay", rc->overlay,
                   "Text (names, time, errors, ...) and live error plot over the picture (default on); "
                   "unrelated to --layout overlay");
  render->add_flag("--hq", rc->high_quality, "Shadows, reflections and anti-aliasing (about 6x slower in software GL)");
  render->add_option("--gl", rc->gl, "Off-screen OpenGL: osmesa (software) or egl")->capture_default_str();
  render->add_flag("--quiet,-q", rc->quiet, "No progress on stderr");
  add_plugin_option(render);
  actions[render] = [rc] { return command_render(*rc); };

  auto pc = std::make_shared<PlotCli>();
  CLI::App* plot = app.add_subcommand(
      "plot", "Draw the paper's figures (PNG, SVG and PDF, with gnuplot) from run directories of `armsim run` or `compare`");
  plot->add_option("runs", pc->runs, "Run directories (timeseries.csv, timing.csv, summary.json)")->required();
  plot->add_option("--out,-o", pc->out, "Output directory for the figures and plots.gp")->required();
  actions[plot] = [pc] { return command_plot(*pc); };

  auto vc = std::make_shared<ViewCli>();
  CLI::App* view = app.add_subcommand(
      "view", "Watch a controller live in a window (GLFW). Keys: space pause, right step, backspace reset, "
              "+/- speed, tab next controller, p payload on/off, h help, esc close; mouse rotates, moves, zooms");
  view->add_option("scene", vc->scene, "Scene file or name")->required();
  view->add_option("--controller,-c", vc->controller, "Controller to start with (tab cycles through all)")->capture_default_str();
  add_set_option(view, vc->overrides);
  view->add_option("--width", vc->options.width, "Window width")->capture_default_str();
  view->add_option("--height", vc->options.height, "Window height")->capture_default_str();
  view->add_option("--speed", vc->options.speed, "Simulated seconds per second")->capture_default_str();
  view->add_option("--frames", vc->options.max_frames, "Close after this many frames (0: when the window is closed)");
  view->add_option("--keys", vc->keys, "Comma-separated keys replayed one per frame at the start, e.g. tab,p,space");
  add_plugin_option(view);
  actions[view] = [vc] { return command_view(*vc); };
}

}  // namespace armsim
