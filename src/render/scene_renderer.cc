#include <armsim/render/scene_renderer.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <armsim/render/decor.h>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>

namespace armsim {
namespace {

// Text that fits a view: the overlay's widest line is about 250 pixels at scale 100.
int font_scale(int view_width, int height) {
  const int by_height = height <= 300 ? 50 : height <= 800 ? 100 : height <= 1200 ? 150 : 200;
  const int by_width = view_width < 500 ? 50 : view_width < 900 ? 100 : view_width < 1300 ? 150 : 200;
  return std::min(by_height, by_width);
}

// The error plot along the bottom. mjr_figure needs room for title, ticks and axis label (about
// 120 px): only in views tall enough to keep the arm visible above it (else zero height).
mjrRect plot_rect(const mjrRect& vp) {
  return mjrRect{vp.left, vp.bottom, vp.width, vp.height < 360 ? 0 : std::max(120, vp.height * 3 / 10)};
}
void draw_plot(mjvFigure* figure, const mjrRect& vp, const mjrContext* con) {
  const mjrRect r = plot_rect(vp);
  if (r.height > 0) mjr_figure(r, figure, con);
}

// The inset's square: at the view's right edge, above the plot (when there is one); none (zero
// width) in views too small for it to show anything.
mjrRect inset_rect(const mjrRect& vp, bool with_plot) {
  const int margin = 4, bottom = margin + (with_plot ? plot_rect(vp).height : 0);
  // Clear of the text in the view's top 30 %.
  const int side = std::min(std::min(vp.width, vp.height) * 2 / 5, vp.height * 7 / 10 - bottom);
  if (side < 40) return mjrRect{vp.left, vp.bottom, 0, 0};
  return mjrRect{vp.left + vp.width - side - margin, vp.bottom + bottom, side, side};
}

// A point's place in the plot: log10 of millimetres on a log axis, clamped to the axis.
float plotted(const ErrorAxis& axis, double error_mm) {
  const double v = axis.log ? std::log10(std::max(error_mm, std::pow(10.0, axis.lo))) : error_mm;
  return static_cast<float>(std::clamp(v, static_cast<double>(axis.lo), static_cast<double>(axis.hi)));
}

// A free camera looking along the normal of the plane the points lie closest to (their least
// spread direction), from the side `toward` looks from, at the same roll as a camera of `azimuth`.
void look_along_normal(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& toward, double azimuth,
                       mjvCamera& cam) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d forward = eig.eigenvectors().col(0);  // eigenvalues ascending: the normal first
  if (forward.dot(toward) < 0) forward = -forward;
  cam.type = mjCAMERA_FREE;
  cam.elevation = std::asin(std::clamp(forward.z(), -1.0, 1.0)) * 180 / M_PI;
  const bool vertical = std::hypot(forward.x(), forward.y()) < 1e-6;
  cam.azimuth = vertical ? azimuth : std::atan2(forward.y(), forward.x()) * 180 / M_PI;
}

}  // namespace

ErrorAxis fit_error_axis(const std::vector<const RunRecorder*>& runs, double t_end) {
  const double settled = t_end > 2 ? 1.0 : 0.0;  // past the start-up transient, if the run is longer
  double top = 0;
  std::vector<double> steady;
  for (const RunRecorder* run : runs)
    for (const RecordedState& s : run->states()) {
      if (s.t > t_end + 1e-9) break;
      const double e = s.error_mm();
      top = std::max(top, e);
      if (s.t >= settled && e > 0) steady.push_back(e);
    }
  ErrorAxis axis;
  if (!(top > 0)) return axis;  // no error at all: 0 to 1 mm
  double low = top;
  if (!steady.empty()) {
    auto p1 = steady.begin() + static_cast<long>(steady.size() / 100);
    std::nth_element(steady.begin(), p1, steady.end());
    low = *p1;
  }
  if (top < 100 * low) {
    axis.hi = static_cast<float>(1.1 * top);
    return axis;
  }
  axis.log = true;
  axis.hi = static_cast<float>(std::ceil(std::log10(top)));
  axis.lo = static_cast<float>(std::max(std::floor(std::log10(low)), axis.hi - 6.0));
  return axis;
}

Layout parse_layout(const std::string& name) {
  if (name == "side-by-side") return Layout::kSideBySide;
  if (name == "overlay") return Layout::kOverlay;
  throw InputError(fmt::format("--layout: unknown layout '{}' (known: side-by-side, overlay)", name));
}

std::vector<std::string> camera_choices(const mjModel* model) {
  std::vector<std::string> names;
  for (int i = 0; i < model->ncam; ++i) names.emplace_back(mj_id2name(model, mjOBJ_CAMERA, i));
  names.emplace_back("path");
  return names;
}

void validate_frame_options(const FrameOptions& o, const mjModel* model, int views) {
  auto check_side = [](const char* option, int v, int max) {
    if (v < 16 || v > max || v % 2 != 0)
      throw InputError(fmt::format("{} {}: must be even and between 16 and {} pixels (H.264 with yuv420p "
                                   "needs even sizes)", option, v, max));
  };
  check_side("--width", o.width, kMaxFrameWidth);
  check_side("--height", o.height, kMaxFrameHeight);
  if (views < 1) throw InputError("--controllers: give at least one controller");
  if (o.layout == Layout::kOverlay && views > kMaxOverlaid)
    throw InputError(fmt::format("--controllers: the overlay layout draws at most {} controllers (one colour each), "
                                 "not {}", kMaxOverlaid, views));
  if (o.layout == Layout::kSideBySide && o.width / views < 16)
    throw InputError(fmt::format("--width {}: too narrow for {} side-by-side views (at least 16 pixels each)",
                                 o.width, views));
  if (!(o.zoom_mm >= 0 && o.zoom_mm <= kMaxZoomMm))
    throw InputError(fmt::format("--zoom {}: must be between 0 (no inset) and {} mm", o.zoom_mm, kMaxZoomMm));
  const std::vector<std::string> cams = camera_choices(model);
  if (std::find(cams.begin(), cams.end(), o.camera) == cams.end()) {
    throw InputError(fmt::format("--camera: the model has no camera '{}' (known: {})", o.camera, join_names(cams)));
  }
}

struct SceneRenderer::View {
  std::string label;
  const RunRecorder* run = nullptr;
  mjvScene scn, zoom_scn;
  std::unique_ptr<mjvFigure> figure;
  // The trace so far, and the recording index it has reached.
  Trace trace;
  double traced_until = -1;
  size_t next_record = 0;
  RecordedState now;
};

SceneRenderer::SceneRenderer(const Scene& scene, std::vector<ViewSource> views, const FrameOptions& options)
    : width_(options.width), height_(options.height), options_(options) {
  validate_frame_options(options, scene.plant_model.get(), static_cast<int>(views.size()));
  gl_ = std::make_unique<GlContext>(options.gl);
  prepare_model(scene);
  mjv_defaultOption(&vopt_);
  mjvCamera path_camera;
  mjv_defaultCamera(&path_camera);
  frame_path(*scene.path, path_camera);
  const bool named_camera = choose_camera(path_camera);
  make_gl_context(static_cast<int>(views.size()));
  path_geoms_ = path_geoms(*scene.path);
  const double plot_t = make_views(views);
  std::vector<const RunRecorder*> runs;
  for (const auto& v : views_) runs.push_back(v->run);
  fit_axis(runs, plot_t);
  if (!named_camera) keep_hands_in_view(scene, runs, plot_t);
  if (options.zoom_mm > 0) prepare_zoom(scene, path_camera);
  make_figures(plot_t);
  readback_.resize(static_cast<size_t>(3) * width_ * height_);
}

// The plant's model, copied for drawing only: the recordings were simulated on the plant's.
void SceneRenderer::prepare_model(const Scene& scene) {
  model_ = copy_model(scene.plant_model.get());
  // Size the offscreen buffer to the frame: no limit from the model file, no wasted pixels.
  model_->vis.global.offwidth = width_;
  model_->vis.global.offheight = height_;
  // Software GL (llvmpipe on two cores) renders 4x multisampling, shadows and floor reflections
  // at about a sixth of the plain speed: the plain look is the default.
  if (!options_.high_quality) model_->vis.quality.offsamples = 0;
  lower_floor_below_reach(model_.get());
  data_ = make_data(model_.get());
}

// The model's camera of that name, else the path camera; true for a named camera.
bool SceneRenderer::choose_camera(const mjvCamera& path_camera) {
  mjv_defaultCamera(&camera_);
  const int cam_id = mj_name2id(model_.get(), mjOBJ_CAMERA, options_.camera.c_str());
  if (cam_id >= 0) {
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = cam_id;
    return true;
  }
  camera_ = path_camera;  // "path"; the hand is kept in view once the recordings are known
  return false;
}

void SceneRenderer::make_gl_context(int views) {
  mjr_defaultContext(&con_);
  mjr_makeContext(model_.get(), &con_, font_scale(overlaid() ? width_ : width_ / views, height_));
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  if (con_.currentBuffer != mjFB_OFFSCREEN || con_.offWidth < width_ || con_.offHeight < height_) {
    mjr_freeContext(&con_);
    throw std::runtime_error(fmt::format("OpenGL: no {}x{} offscreen buffer ({})", width_, height_, gl_->description()));
  }
}

// A scene per viewport: every view's side by side, the first view's alone for the overlay (room
// for every arm and trace). add_geom drops decorations that do not fit, never the model's geoms.
// Returns the plotted time span: the longest recording's, or the options'.
double SceneRenderer::make_views(const std::vector<ViewSource>& views) {
  const int n = static_cast<int>(views.size());
  const int arms = overlaid() ? n : 1;
  const int maxgeom = arm_scene_size(model_.get(), arms, static_cast<int>(path_geoms_.size()));
  double longest = 0;
  for (int i = 0; i < n; ++i) {
    const ViewSource& src = views[i];
    if (!src.run || src.run->empty()) throw std::invalid_argument("SceneRenderer: a view has no recording");
    auto v = std::make_unique<View>();
    v->label = src.label;
    v->run = src.run;
    mjv_defaultScene(&v->scn);
    mjv_defaultScene(&v->zoom_scn);
    if (!overlaid() || i == 0) {
      mjv_makeScene(model_.get(), &v->scn, maxgeom);
      if (options_.zoom_mm > 0) mjv_makeScene(model_.get(), &v->zoom_scn, maxgeom);
    }
    if (!options_.high_quality) v->scn.flags[mjRND_SHADOW] = v->scn.flags[mjRND_REFLECTION] = 0;
    v->zoom_scn.flags[mjRND_SHADOW] = v->zoom_scn.flags[mjRND_REFLECTION] = 0;
    if (overlaid()) v->trace.set_rgba(controller_colour(i).rgba);
    longest = std::max(longest, src.run->end_time());
    views_.push_back(std::move(v));
  }
  return options_.plot_duration > 0 ? options_.plot_duration : longest;
}

// Fitted once to every recording (as far as the video goes), so frames and views compare.
void SceneRenderer::fit_axis(const std::vector<const RunRecorder*>& runs, double plot_t) {
  axis_ = fit_error_axis(runs, plot_t);
  if (!axis_.log) return;
  // A tick every `step` decades, as many as the plot has room for (about 20 pixels each, past
  // its title and axis label): the axis starts a whole number of steps below its top.
  const int room = std::max(2, (plot_rect(viewport(0)).height - 60) / 20);
  const int decades = static_cast<int>(axis_.hi - axis_.lo);
  const int step = (decades + room - 2) / (room - 1);
  axis_.lo = axis_.hi - static_cast<float>(step * ((decades + step - 1) / step));
  log_ticks_ = (decades + step - 1) / step + 1;
}

// The path camera: the path and every recorded hand position near it (an arm that collapses far
// away is not followed) inside the view, clear of the zoom inset's column at the right.
void SceneRenderer::keep_hands_in_view(const Scene& scene, const std::vector<const RunRecorder*>& runs, double plot_t) {
  std::vector<Eigen::Vector3d> keep = sample_geometry(*scene.path, 64);
  const Eigen::Vector3d centre(camera_.lookat[0], camera_.lookat[1], camera_.lookat[2]);
  double radius = 0;
  for (const Eigen::Vector3d& p : keep) radius = std::max(radius, (p - centre).norm());
  const double followed = std::max(0.25, 3 * radius);
  for (const RunRecorder* run : runs)
    for (const RecordedState& s : run->states())
      if (s.t <= plot_t + 1e-9 && (s.ee - centre).norm() <= followed) keep.push_back(s.ee);
  const mjrRect vp = viewport(0), inset = options_.zoom_mm > 0 ? inset_rect(vp, options_.overlay) : mjrRect{0, 0, 0, 0};
  const double reserved = inset.width > 0 ? static_cast<double>(vp.left + vp.width - inset.left) / vp.width : 0;
  keep_in_view(model_.get(), keep, static_cast<double>(vp.width) / vp.height, reserved, camera_);
}

// The zoom inset: the path in fine segments and a camera along the path plane's normal.
void SceneRenderer::prepare_zoom(const Scene& scene, const mjvCamera& path_camera) {
  // Segments 0.2 mm long: a corner is cut by at most 0.1 mm, a hundredth of the inset.
  fine_path_geoms_ = path_geoms(*scene.path, 0.0002, 20000);
  mjv_defaultCamera(&zoom_camera_);
  look_along_normal(sample_geometry(*scene.path, 256), free_camera_forward(path_camera), path_camera.azimuth,
                    zoom_camera_);
  // The inset's height is zoom_mm across at the lookat.
  zoom_camera_.distance = 0.5e-3 * options_.zoom_mm / std::tan(0.5 * model_->vis.global.fovy * M_PI / 180);
}

// The error plot of each viewport, on the shared axis.
void SceneRenderer::make_figures(double plot_t) {
  const int n = static_cast<int>(views_.size());
  for (int i = 0; i < (overlaid() ? 1 : n); ++i) {
    views_[i]->figure = std::make_unique<mjvFigure>();
    mjvFigure& f = *views_[i]->figure;
    mjv_defaultFigure(&f);
    f.flg_extend = 0;  // the shared axis, fixed
    f.flg_ticklabel[0] = 1;
    f.flg_ticklabel[1] = 1;
    f.gridsize[0] = 5;
    // A log axis: ticks at whole decades, labelled 1e-2, 1e-1, ... (the plotted value is log10 mm).
    f.gridsize[1] = axis_.log ? log_ticks_ : 3;
    f.range[0][0] = 0;
    f.range[0][1] = static_cast<float>(plot_t);
    f.range[1][0] = axis_.lo;
    f.range[1][1] = axis_.hi;
    f.figurergba[3] = 0.5f;
    f.panergba[3] = 0.5f;
    // Side by side one line; overlaid one per controller in its colour, with a legend.
    const int lines = overlaid() ? n : 1;
    for (int line = 0; line < lines; ++line) {
      const float* rgb = controller_colour(overlaid() ? line : 0).rgba;
      std::copy(rgb, rgb + 3, f.linergb[line]);
      std::snprintf(f.linename[line], sizeof(f.linename[line]), "%s", views_[i + line]->label.c_str());
    }
    f.flg_legend = lines > 1;
    std::snprintf(f.title, sizeof(f.title), axis_.log ? "position error (mm, log scale)" : "position error (mm)");
    std::snprintf(f.xlabel, sizeof(f.xlabel), "t (s)");
    std::snprintf(f.xformat, sizeof(f.xformat), "%%.3g");
    std::snprintf(f.yformat, sizeof(f.yformat), axis_.log ? "1e%%.0f" : "%%.3g");
    std::snprintf(f.minwidth, sizeof(f.minwidth), "00.00");
  }
}

SceneRenderer::~SceneRenderer() {
  for (auto& v : views_) {
    mjv_freeScene(&v->scn);
    mjv_freeScene(&v->zoom_scn);
  }
  mjr_freeContext(&con_);
}

mjrRect SceneRenderer::viewport(size_t i) const {
  const int n = static_cast<int>(viewports()), k = static_cast<int>(i);
  const int left = k * width_ / n, right = (k + 1) * width_ / n;
  return mjrRect{left, 0, right - left, height_};
}

const SceneRenderer::View& SceneRenderer::owner_of(size_t view) const {
  return *views_.at(overlaid() ? 0 : view);
}

ErrorAxis SceneRenderer::error_axis(size_t view) const {
  const mjvFigure& f = *owner_of(view).figure;
  return ErrorAxis{f.range[1][0], f.range[1][1], axis_.log};
}

mjrRect SceneRenderer::zoom_rect(size_t view) const {
  owner_of(view);  // range check
  const mjrRect none{0, 0, 0, 0};
  return options_.zoom_mm > 0 ? inset_rect(viewport(overlaid() ? 0 : view), options_.overlay) : none;
}

std::optional<Eigen::Vector2d> SceneRenderer::pixel_of(const Eigen::Vector3d& world, size_t view) const {
  const mjvScene& scn = owner_of(view).scn;
  const mjvGLCamera cam = mjv_averageCamera(&scn.camera[0], &scn.camera[1]);
  Eigen::Vector3f forward(cam.forward), up(cam.up);
  const Eigen::Vector3f r = world.cast<float>() - Eigen::Vector3f(cam.pos), right = forward.cross(up);
  const float depth = r.dot(forward);
  if (depth <= 0) return std::nullopt;
  // mjr_render's frustum: bottom..top at the near plane, left..right matching the viewport's aspect.
  const mjrRect vp = viewport(overlaid() ? 0 : view);
  const float half_height = 0.5f * (cam.frustum_top - cam.frustum_bottom);
  const float half_width = half_height * static_cast<float>(vp.width) / static_cast<float>(vp.height);
  const float x = r.dot(right) * cam.frustum_near / depth, y = r.dot(up) * cam.frustum_near / depth;
  const float nx = (x - cam.frustum_center) / half_width;  // -1 .. 1 across the viewport
  const float ny = (y - 0.5f * (cam.frustum_top + cam.frustum_bottom)) / half_height;
  const double column = vp.left + 0.5 * (nx + 1) * vp.width;
  const double row_from_bottom = vp.bottom + 0.5 * (ny + 1) * vp.height;
  return Eigen::Vector2d(column, height_ - row_from_bottom);
}

std::string SceneRenderer::gl_description() const { return gl_->description(); }

// The recorded state at t, the trace up to t and the error plot's line of this view.
void SceneRenderer::advance(size_t index, double t) {
  View& v = *views_[index];
  const std::vector<RecordedState>& states = v.run->states();
  v.now = v.run->at(t);

  // The trace: extend it incrementally (frames usually move forward); start over if not.
  if (t < v.traced_until) {
    v.trace.clear();
    v.next_record = 0;
  }
  for (; v.next_record < states.size() && states[v.next_record].t <= t; ++v.next_record) v.trace.add(states[v.next_record].ee);
  v.traced_until = t;

  // The live error plot: at most mjMAXLINEPNT points, evenly thinned, on the shared axis. Side
  // by side each view has its own figure; the overlay's is the first view's, with line i for view i.
  mjvFigure& f = overlaid() ? *views_[0]->figure : *v.figure;
  const int k = overlaid() ? static_cast<int>(index) : 0;
  const size_t upto = v.next_record;
  const size_t stride = std::max<size_t>(1, (upto + mjMAXLINEPNT - 2) / (mjMAXLINEPNT - 1));
  int npt = 0;
  for (size_t i = 0; i < upto && npt < mjMAXLINEPNT - 1; i += stride) {
    f.linedata[k][2 * npt] = static_cast<float>(states[i].t);
    f.linedata[k][2 * npt + 1] = plotted(axis_, states[i].error_mm());
    ++npt;
  }
  f.linedata[k][2 * npt] = static_cast<float>(t);
  f.linedata[k][2 * npt + 1] = plotted(axis_, v.now.error_mm());
  f.linepnt[k] = npt + 1;
}

// Views [first, last) in one scene (draw_arms): overlaid, every arm in its controller's colour;
// alone, the model's own colours; the path, every view's trace, and the reference (the same for all).
void SceneRenderer::build_scene(mjvScene& scn, size_t first, size_t last) {
  std::vector<ArmPose> arms;
  for (size_t i = first; i < last; ++i) {
    const View& v = *views_[i];
    const float* tint = overlaid() ? controller_colour(static_cast<int>(i)).rgba : nullptr;
    arms.push_back({&v.now.q, v.now.payload_kg, &v.trace, v.now.ee, tint});
  }
  draw_arms(model_.get(), data_.get(), vopt_, camera_, arms, path_geoms_, views_[first]->now.ref, scn);
}

// The inset of views [first, last) in viewport `vp`: the path, their traces and small markers at
// the reference and each hand, at millimetre scale around the reference, without the arm (which
// would fill it). Lit by the main scene's lights (build_scene first).
void SceneRenderer::draw_zoom(View& owner, size_t first, size_t last, const mjrRect& vp) {
  const mjrRect r = inset_rect(vp, options_.overlay);
  if (r.width == 0) return;
  mjvScene& z = owner.zoom_scn;
  const Eigen::Vector3d centre = views_[first]->now.ref;
  const double across = 1e-3 * options_.zoom_mm;
  z.ngeom = 0;
  for (const mjvGeom& g : fine_path_geoms_)  // the segments near the centre (g.pos: one end)
    if ((Eigen::Vector3d(g.pos[0], g.pos[1], g.pos[2]) - centre).norm() < across) add_geom(z, g);
  add_geom(z, marker_geom(centre, 0.03 * across, reference_rgba()));
  for (size_t i = first; i < last; ++i) {
    const View& v = *views_[i];
    v.trace.append_to(z, v.now.ee, &centre, across);
    add_geom(z, marker_geom(v.now.ee, 0.02 * across, v.trace.rgba()));
  }
  z.nlight = owner.scn.nlight;
  std::copy(owner.scn.lights, owner.scn.lights + owner.scn.nlight, z.lights);
  for (int k = 0; k < 3; ++k) zoom_camera_.lookat[k] = centre[k];
  mjv_updateCamera(model_.get(), data_.get(), &zoom_camera_, &z);
  // The model's near plane (a fraction of its extent) would cut the inset's millimetres off.
  for (mjvGLCamera& c : z.camera) {
    const float scale = static_cast<float>(0.1 * zoom_camera_.distance) / c.frustum_near;
    c.frustum_near *= scale, c.frustum_top *= scale, c.frustum_bottom *= scale, c.frustum_center *= scale;
  }
  mjr_rectangle(mjrRect{r.left - 1, r.bottom - 1, r.width + 2, r.height + 2}, 0.8f, 0.8f, 0.8f, 1);  // frame
  mjr_render(r, &z, &con_);
  if (options_.overlay) {
    const std::string label = fmt::format(r.width < 200 ? "{:g} mm" : "zoom: {:g} mm across", options_.zoom_mm);
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, r, label.c_str(), nullptr, &con_);
  }
}

void SceneRenderer::draw_overlay(const View& v, const mjrRect& vp, double t) {
  int volt_lines = 1;
  const std::string volts = format_voltages(v.now.volts, volt_lines);
  const std::string values = fmt::format("{:.2f} s\n{:.3f} mm\n{}{}", t, v.now.error_mm(), volts,
                                         v.now.payload_kg > 0 ? fmt::format("\n{:.1f} kg", v.now.payload_kg) : "");
  if (vp.width < 500) {
    // Narrow: name and numbers in one column, or they run into each other.
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, vp, (v.label + "\n" + values).c_str(), nullptr, &con_);
  } else {
    mjr_overlay(mjFONT_BIG, mjGRID_TOPLEFT, vp, v.label.c_str(), nullptr, &con_);
    const std::string titles = "time\nerror\nvoltages" + std::string(volt_lines - 1, '\n') +
                               (v.now.payload_kg > 0 ? "\npayload" : "");
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPRIGHT, vp, titles.c_str(), values.c_str(), &con_);
  }
  draw_plot(v.figure.get(), vp, &con_);
}

// The overlay's text: each controller's name with its colour (the text itself is one colour) and
// error, then time and payload (a scene event: the same for all).
void SceneRenderer::draw_legend(const mjrRect& vp, double t) {
  std::string names, errors;
  for (size_t i = 0; i < views_.size(); ++i) {
    names += fmt::format("{}{} ({})", i ? "\n" : "", views_[i]->label, controller_colour(static_cast<int>(i)).name);
    errors += fmt::format("{}{:.3f} mm", i ? "\n" : "", views_[i]->now.error_mm());
  }
  const double kg = views_[0]->now.payload_kg;
  const std::string values = fmt::format("{:.2f} s\n{}", t, kg > 0 ? fmt::format("{:.1f} kg", kg) : "none");
  if (vp.width < 800) {  // narrow: one block, or the two run into each other
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, vp, (names + "\ntime\npayload").c_str(),
                (errors + "\n" + values).c_str(), &con_);
  } else {
    mjr_overlay(mjFONT_BIG, mjGRID_TOPLEFT, vp, names.c_str(), errors.c_str(), &con_);
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPRIGHT, vp, "time\npayload", values.c_str(), &con_);
  }
  draw_plot(views_[0]->figure.get(), vp, &con_);
}

void SceneRenderer::draw(double t) {
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  const int n = static_cast<int>(views_.size());
  for (int i = 0; i < n; ++i) advance(i, t);
  if (overlaid()) {
    const mjrRect vp = viewport(0);
    build_scene(views_[0]->scn, 0, n);
    mjr_render(vp, &views_[0]->scn, &con_);
    if (options_.zoom_mm > 0) draw_zoom(*views_[0], 0, n, vp);
    if (options_.overlay) draw_legend(vp, t);
    return;
  }
  for (int i = 0; i < n; ++i) {
    View& v = *views_[i];
    const mjrRect vp = viewport(i);
    build_scene(v.scn, i, i + 1);
    mjr_render(vp, &v.scn, &con_);
    if (options_.zoom_mm > 0) draw_zoom(v, i, i + 1, vp);
    if (options_.overlay) draw_overlay(v, vp, t);
    if (i > 0) mjr_rectangle(mjrRect{vp.left - 1, 0, 2, height_}, 0.05f, 0.05f, 0.05f, 1);  // divider
  }
}

void SceneRenderer::render_only() {
  for (size_t i = 0; i < viewports(); ++i) mjr_render(viewport(i), &views_[i]->scn, &con_);
}

void SceneRenderer::read_rgb(unsigned char* rgb) {
  mjr_readPixels(readback_.data(), nullptr, mjrRect{0, 0, width_, height_}, &con_);
  const size_t row = static_cast<size_t>(3) * width_;
  for (int y = 0; y < height_; ++y)  // OpenGL's rows run bottom-up; video rows top-down
    std::memcpy(rgb + row * y, readback_.data() + row * (height_ - 1 - y), row);
}

}  // namespace armsim
