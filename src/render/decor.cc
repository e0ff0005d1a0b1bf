#include <armsim/render/decor.h>

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <armsim/arm/model.h>

namespace armsim {
namespace {
// Path and reference in colours no controller has: white and Okabe-Ito's yellow.
constexpr float kPathRgba[4] = {0.92f, 0.92f, 0.92f, 0.9f};
constexpr float kReferenceRgba[4] = {0.941f, 0.894f, 0.259f, 1.0f};  // #F0E442
constexpr double kPathWidth = 2, kTraceWidth = 3;  // pixels
constexpr float kPayloadAlpha = 0.35f;  // see-through: the arm and the path show behind it

// Colours the arm geoms from scn.geoms[from] on in the arm's colour, opaque and unshiny so the
// picture shows the legend's colour (lighting only shades it); drops invisible ones (the payload
// sphere before it has mass). Each arm is a little larger than the last (`inflate`), so arms in
// the same place (the waist always, arms on the path often) show the last one's colour instead of
// surfaces fighting for the same depth.
void tint_arm(mjvScene& scn, int from, const float rgb[3], float inflate) {
  int kept = from;
  for (int i = from; i < scn.ngeom; ++i) {
    mjvGeom g = scn.geoms[i];
    if (g.rgba[3] <= 0) continue;
    for (float& size : g.size) size *= inflate;
    std::copy(rgb, rgb + 3, g.rgba);
    g.rgba[3] = 1;
    g.transparent = 0;
    g.emission = 0.3f;
    g.specular = 0;
    g.texid = -1;
    scn.geoms[kept++] = g;
  }
  scn.ngeom = kept;
}

// How far below the hand the payload sphere is drawn: far enough that, seen from a camera looking
// down at `elevation_cos` (the horizontal part of its unit forward vector), the sphere's outline
// stays a site radius clear of the end-effector; from steeper cameras (below 0.5) it lies behind
// the hand. At most kMaxDropFactor * (payload radius + site radius).
constexpr double kMaxDropFactor = 2.2;
double payload_drop(double payload_radius, double site_radius, double elevation_cos) {
  return 1.1 * (payload_radius + site_radius) / std::max(elevation_cos, 0.5);
}

// The payload sphere among scn.geoms[from..]: see-through and moved below the hand (payload_drop).
void hang_payload(const mjModel* model, mjvScene& scn, int from) {
  const int payload = mj_name2id(model, mjOBJ_GEOM, "payload"), ee = mj_name2id(model, mjOBJ_SITE, "ee");
  if (payload < 0) return;
  const Eigen::Vector3d forward = Eigen::Vector3f(scn.camera[0].forward).cast<double>().normalized();
  const double horizontal = std::hypot(forward.x(), forward.y());
  const double drop = payload_drop(model->geom_size[3 * payload], ee >= 0 ? model->site_size[3 * ee] : 0, horizontal);
  for (int i = from; i < scn.ngeom; ++i) {
    mjvGeom& g = scn.geoms[i];
    if (g.objtype != mjOBJ_GEOM || g.objid != payload || g.rgba[3] <= 0) continue;  // hidden: no mass
    g.pos[2] -= static_cast<float>(drop);
    g.rgba[3] = kPayloadAlpha;
    g.transparent = 1;
  }
}

// The distance from p to the segment from a to b.
double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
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

std::vector<mjvGeom> path_geoms(const Path& path, double spacing, int max_points) {
  const int n = std::clamp(static_cast<int>(path.length() / spacing), 64, std::max(64, max_points));
  const std::vector<Eigen::Vector3d> pts = sample_geometry(path, n);
  std::vector<mjvGeom> out;
  // A closed path's last point joins its first; an open one ends at its last point.
  const int segments = path.closed() ? n : n - 1;
  for (int i = 0; i < segments; ++i) out.push_back(line_geom(pts[i], pts[(i + 1) % n], kPathRgba, kPathWidth));
  return out;
}

mjvGeom marker_geom(const Eigen::Vector3d& position, double radius, const float rgba[4]) {
  const mjtNum size[3] = {radius, radius, radius};
  const mjtNum pos[3] = {position.x(), position.y(), position.z()};
  mjvGeom g = decor_geom(mjGEOM_SPHERE, size, pos, rgba);
  g.category = mjCAT_DECOR;
  g.emission = 0.4f;
  return g;
}

mjvGeom reference_geom(const Eigen::Vector3d& position) { return marker_geom(position, 0.007, kReferenceRgba); }

const float* reference_rgba() { return kReferenceRgba; }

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

Eigen::Vector3d free_camera_forward(const mjvCamera& cam) {
  const double az = cam.azimuth * M_PI / 180, el = cam.elevation * M_PI / 180;
  return Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

void keep_in_view(const mjModel* model, const std::vector<Eigen::Vector3d>& points, double aspect,
                  double right_reserved, mjvCamera& cam) {
  // The free camera's frame as mjv_updateCamera makes it: up is forward turned 90 degrees up.
  const Eigen::Vector3d forward = free_camera_forward(cam);
  const double az = cam.azimuth * M_PI / 180, el = cam.elevation * M_PI / 180;
  const Eigen::Vector3d up(-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el));
  const Eigen::Vector3d right = forward.cross(up);
  const double tan_y = std::tan(0.5 * model->vis.global.fovy * M_PI / 180), tan_x = aspect * tan_y;
  // The window points must fall in, in normalised view coordinates (-1 .. 1 across): x in
  // [-margin, margin - 2 right_reserved], |y| <= margin; its horizontal centre and half-width.
  const double margin = 0.85, centre_x = -right_reserved, half_x = margin - right_reserved;
  const Eigen::Vector3d lookat(cam.lookat[0], cam.lookat[1], cam.lookat[2]);
  // A point r from the lookat is at depth z = distance + r.forward. With the lookat moved right by
  // -centre_x distance tan_x (the window's centre on it), the point is inside while
  // |r.right - centre_x tan_x r.forward| <= half_x tan_x z and |r.up| <= margin tan_y z.
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d r = p - lookat;
    const double depth = r.dot(forward);
    const double needed = std::max(std::abs(r.dot(up)) / (margin * tan_y),
                                   std::abs(r.dot(right) - centre_x * tan_x * depth) / (half_x * tan_x)) - depth;
    cam.distance = std::max(cam.distance, needed);
  }
  const Eigen::Vector3d moved = lookat - right * (centre_x * cam.distance * tan_x);
  for (int k = 0; k < 3; ++k) cam.lookat[k] = moved[k];
}

void lower_floor_below_reach(mjModel* m) {
  // Turning about a vertical axis changes no height: the arm sinks about the anchor of the first
  // joint (in chain order) whose axis is not vertical at the reference pose.
  DataPtr d = make_data(m);
  mj_kinematics(m, d.get());
  int pivot = -1;
  for (int j = 0; j < m->njnt && pivot < 0; ++j)
    if (std::abs(d->xaxis[3 * j + 2]) < 1 - 1e-9) pivot = j;
  if (pivot < 0) return;
  const int pivot_body = m->jnt_bodyid[pivot];
  const int payload = mj_name2id(m, mjOBJ_GEOM, "payload"), ee = mj_name2id(m, mjOBJ_SITE, "ee");
  // The farthest any geom below the pivot reaches from its anchor: every offset down the chain
  // stretched out in one line (a bound the arm meets when its links line up).
  double reach = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    double r = mju_norm3(m->geom_pos + 3 * g) + m->geom_rbound[g];
    if (g == payload)
      r += kMaxDropFactor * (m->geom_size[3 * g] + (ee >= 0 ? m->site_size[3 * ee] : 0));
    int body = m->geom_bodyid[g];
    for (; body > 0 && body != pivot_body; body = m->body_parentid[body]) r += mju_norm3(m->body_pos + 3 * body);
    if (body == pivot_body) reach = std::max(reach, r + mju_norm3(m->jnt_pos + 3 * pivot));
  }
  const double lowest = d->xanchor[3 * pivot + 2] - reach;
  for (int g = 0; g < m->ngeom; ++g)
    if (m->geom_type[g] == mjGEOM_PLANE && m->geom_bodyid[g] == 0)
      m->geom_pos[3 * g + 2] = std::min(m->geom_pos[3 * g + 2], lowest - 0.01);
}

Trace::Trace(double spacing) : initial_spacing_(spacing), spacing_(spacing) { set_rgba(controller_colour(0).rgba); }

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
  mjv_updateScene(model, data, &vopt, nullptr, &cam, mjCAT_STATIC, &scn);  // fixed geoms, lights, camera
  for (size_t i = 0; i < arms.size(); ++i) {
    if (i > 0) pose_arm(model, data, arms[i]);
    const int from = scn.ngeom;
    mjv_addGeoms(model, data, &vopt, nullptr, mjCAT_DYNAMIC, &scn);
    if (arms[i].tint) tint_arm(scn, from, arms[i].tint, 1.0f + 0.03f * static_cast<float>(i));
    hang_payload(model, scn, from);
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

void Trace::append_to(mjvScene& scn, const Eigen::Vector3d& hand, const Eigen::Vector3d* centre,
                      double radius) const {
  // geoms_[k] joins points_[k] to points_[k + 1].
  for (size_t k = 0; k < geoms_.size(); ++k)
    if (!centre || segment_distance(*centre, points_[k], points_[k + 1]) < radius) add_geom(scn, geoms_[k]);
  if (!points_.empty()) add_geom(scn, line_geom(points_.back(), hand, rgba_.data(), kTraceWidth));
}

}  // namespace armsim
