#include <armsim/render/decor.h>

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include <armsim/arm/model.h>

namespace armsim {
namespace {
constexpr float kPathRgba[4] = {0.25f, 0.95f, 0.45f, 0.9f};
constexpr NamedColour kColours[kControllerColours] = {
    {"blue", {0.15f, 0.65f, 1.0f, 1.0f}},  {"orange", {1.0f, 0.5f, 0.05f, 1.0f}},
    {"magenta", {0.95f, 0.2f, 0.85f, 1.0f}}, {"yellow", {1.0f, 0.92f, 0.15f, 1.0f}},
    {"white", {0.97f, 0.97f, 0.97f, 1.0f}},
};
constexpr float kReferenceRgba[4] = {0.2f, 1.0f, 0.35f, 1.0f};
constexpr double kPathWidth = 2, kTraceWidth = 3;  // pixels
constexpr float kGhostAlpha = 0.4f;  // the overlaid arms: see-through

// Colours the arm geoms from scn.geoms[from] on as a see-through arm; drops invisible ones (the
// payload sphere before it has mass). Each overlaid arm is a little larger than the last
// (`inflate`), so arms in the same place (the waist always, arms on the path often) show as
// tinted shells instead of flickering surfaces fighting for the same depth.
void tint_arm(mjvScene& scn, int from, const float rgb[3], float inflate) {
  int kept = from;
  for (int i = from; i < scn.ngeom; ++i) {
    mjvGeom g = scn.geoms[i];
    if (g.rgba[3] <= 0) continue;
    for (float& size : g.size) size *= inflate;
    std::copy(rgb, rgb + 3, g.rgba);
    g.rgba[3] = kGhostAlpha;
    g.emission = 0.25f;
    g.texid = -1;
    scn.geoms[kept++] = g;
  }
  scn.ngeom = kept;
}

// The scratch data at an arm's pose: its joint angles, then positions only.
void pose_arm(mjModel* model, mjData* data, const ArmPose& arm) {
  if (!arm.q || arm.q->size() != model->nq)
    throw std::invalid_argument(fmt::format("draw_arms: {} joint angles for a model of {} joints",
                                            arm.q ? arm.q->size() : 0, model->nq));
  set_payload_mass(model, arm.payload_kg);  // shows the payload sphere when it has mass
  for (int k = 0; k < model->nq; ++k) data->qpos[k] = (*arm.q)[k];
  mj_kinematics(model, data);
  mj_comPos(model, data);
  mj_camlight(model, data);
}
}  // namespace

const NamedColour& controller_colour(int i) { return kColours[std::clamp(i, 0, kControllerColours - 1)]; }

// mjv_initGeom (MuJoCo 2.2.2) leaves camdist, modelrbound and transparent unset, and
// mjr_render reads `transparent`: start from a zeroed geom and set it from the colour.
static mjvGeom decor_geom(int type, const mjtNum size[3], const mjtNum pos[3], const float rgba[4]) {
  mjvGeom g{};
  mjv_initGeom(&g, type, size, pos, nullptr, rgba);
  g.transparent = rgba[3] < 1.0f;
  return g;
}

mjvGeom line_geom(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const float rgba[4], double width) {
  mjvGeom g = decor_geom(mjGEOM_LINE, nullptr, nullptr, rgba);
  mjv_makeConnector(&g, mjGEOM_LINE, width, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
  g.category = mjCAT_DECOR;
  g.emission = 0.6f;
  return g;
}

std::vector<mjvGeom> path_geoms(const Path& path) {
  const int n = std::clamp(static_cast<int>(path.length() / 0.002), 64, 600);
  const std::vector<Eigen::Vector3d> pts = sample_geometry(path, n);
  std::vector<mjvGeom> out;
  // A closed path's last point joins its first; an open one ends at its last point.
  const int segments = path.closed() ? n : n - 1;
  for (int i = 0; i < segments; ++i) out.push_back(line_geom(pts[i], pts[(i + 1) % n], kPathRgba, kPathWidth));
  return out;
}

mjvGeom reference_geom(const Eigen::Vector3d& position) {
  const mjtNum size[3] = {0.007, 0.007, 0.007};
  const mjtNum pos[3] = {position.x(), position.y(), position.z()};
  mjvGeom g = decor_geom(mjGEOM_SPHERE, size, pos, kReferenceRgba);
  g.category = mjCAT_DECOR;
  g.emission = 0.4f;
  return g;
}

void add_geom(mjvScene& scn, const mjvGeom& g) {
  if (scn.ngeom < scn.maxgeom) scn.geoms[scn.ngeom++] = g;
}

void frame_path(const Path& path, mjvCamera& cam) {
  const std::vector<Eigen::Vector3d> pts = sample_geometry(path, 64);
  Eigen::Vector3d lo = pts[0], hi = pts[0], mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p), mean += p;
  mean /= static_cast<double>(pts.size());
  cam.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) cam.lookat[k] = mean[k];
  cam.distance = std::max(0.35, 4.2 * (hi - lo).norm());
  cam.azimuth = 155;
  cam.elevation = -25;
}

Trace::Trace(double spacing) : initial_spacing_(spacing), spacing_(spacing) { set_rgba(kColours[0].rgba); }

void Trace::set_rgba(const float rgba[4]) {
  std::copy(rgba, rgba + 4, rgba_.begin());
  rebuild();
}

void Trace::rebuild() {
  geoms_.clear();
  for (size_t i = 1; i < points_.size(); ++i) geoms_.push_back(line_geom(points_[i - 1], points_[i], rgba_.data(), kTraceWidth));
}

void Trace::add(const Eigen::Vector3d& p) {
  if (!points_.empty() && (p - points_.back()).norm() < spacing_) return;
  if (!points_.empty()) geoms_.push_back(line_geom(points_.back(), p, rgba_.data(), kTraceWidth));
  points_.push_back(p);
  if (static_cast<int>(points_.size()) <= kMaxPoints) return;
  std::vector<Eigen::Vector3d> kept;
  for (size_t i = 0; i < points_.size(); i += 2) kept.push_back(points_[i]);
  if (kept.back() != points_.back()) kept.push_back(points_.back());
  points_ = std::move(kept);
  spacing_ *= 2;
  rebuild();
}

void Trace::clear() {
  points_.clear();
  geoms_.clear();
  spacing_ = initial_spacing_;
}

void draw_arms(mjModel* model, mjData* data, const mjvOption& vopt, mjvCamera& cam, const std::vector<ArmPose>& arms,
               const std::vector<mjvGeom>& path, const Eigen::Vector3d& reference, mjvScene& scn) {
  if (arms.empty()) throw std::invalid_argument("draw_arms: no arm");
  pose_arm(model, data, arms[0]);
  mjv_updateScene(model, data, &vopt, nullptr, &cam, mjCAT_ALL, &scn);
  for (size_t i = 1; i < arms.size(); ++i) {
    pose_arm(model, data, arms[i]);
    const int from = scn.ngeom;
    mjv_addGeoms(model, data, &vopt, nullptr, mjCAT_DYNAMIC, &scn);
    tint_arm(scn, from, arms[i].tint ? arms[i].tint : kColours[0].rgba, 1.0f + 0.03f * static_cast<float>(i));
  }
  for (const mjvGeom& g : path) add_geom(scn, g);
  for (const ArmPose& arm : arms)
    if (arm.trace) arm.trace->append_to(scn, arm.hand);
  add_geom(scn, reference_geom(reference));
}

int arm_scene_size(const mjModel* model, int arms, int path_geoms) {
  return (model->ngeom + model->nsite) * arms + path_geoms + arms * (Trace::kMaxPoints + 1) + 64;
}

std::string format_voltages(const Eigen::VectorXd& volts, int& lines, int per_line) {
  std::string out;
  lines = 1;
  for (Eigen::Index j = 0; j < volts.size(); ++j) {
    if (j > 0 && j % per_line == 0) out += "\n", ++lines;
    else if (j > 0) out += " ";
    out += fmt::format("{:+.2f}", volts[j]);
  }
  return out + " V";
}

void Trace::append_to(mjvScene& scn, const Eigen::Vector3d& hand) const {
  for (const mjvGeom& g : geoms_) add_geom(scn, g);
  if (!points_.empty()) add_geom(scn, line_geom(points_.back(), hand, rgba_.data(), kTraceWidth));
}

}  // namespace armsim
