// What the videos and the live viewer draw on top of the model: the desired path, the
// end-effector's trace, the reference point, and the camera that frames them. MuJoCo decor
// geoms (mjvGeom, category mjCAT_DECOR) appended to a scene after mjv_updateScene.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include <armsim/report/palette.h>
#include <armsim/task/path.h>

namespace armsim {

// Controllers' colours (overlay videos): report/palette.h, the figures' too; the first is also the
// trace's usual blue.

// One line segment from a to b, `width` pixels wide.
mjvGeom line_geom(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const float rgba[4], double width);
// One lap of the path as line segments about `spacing` long (64 to `max_points` sampled points): a
// closed path's last point joins its first (as many segments as points), an open path's does not
// (one fewer).
std::vector<mjvGeom> path_geoms(const Path& path, double spacing = 0.002, int max_points = 600);
// A small sphere at the moving reference.
mjvGeom reference_geom(const Eigen::Vector3d& position);
// A sphere of `radius` (m) marking a point (the zoom inset's reference and hands).
mjvGeom marker_geom(const Eigen::Vector3d& position, double radius, const float rgba[4]);
// The colour of the reference point.
const float* reference_rgba();
// Appends if there is room (a full scene drops decorations, never the model).
void add_geom(mjvScene& scn, const mjvGeom& g);
// A free camera looking at the path's centre from the outside front-right, slightly from above,
// where the forearm hides little of it, far enough to see it all with the hand.
void frame_path(const Path& path, mjvCamera& cam);
// The unit vector a free camera looks along (from its azimuth and elevation, as MuJoCo's).
Eigen::Vector3d free_camera_forward(const mjvCamera& cam);
// Moves a free camera back (never closer) until every point is inside its view, 85 % of the
// half-width and half-height from the centre, and clear of the view's right `right_reserved`
// (a fraction of its width, for an inset: the camera pans right so the points sit left of it). A
// view of aspect width / height with the model's vertical field of view.
void keep_in_view(const mjModel* model, const std::vector<Eigen::Vector3d>& points, double aspect,
                  double right_reserved, mjvCamera& cam);
// The drawn floor (every plane of the world body) lowered below the lowest point any geom of the
// arm, or the payload where draw_arms shows it, can reach, so a sinking arm never passes through
// it. For a model that is only drawn: the simulated model must keep its own.
void lower_floor_below_reach(mjModel* drawing_model);

// The end-effector's trace: a polyline of points at least `spacing` apart, thinned (every other
// point dropped, spacing doubled) when it grows beyond `max_points`, so long runs keep a bounded
// number of geoms. Blue (controller_colour(0)) unless set_rgba says otherwise.
class Trace {
 public:
  static constexpr int kMaxPoints = 1500;
  explicit Trace(double spacing = 0.0005);
  void set_rgba(const float rgba[4]);
  const float* rgba() const { return rgba_.data(); }
  void add(const Eigen::Vector3d& p);
  void clear();
  bool empty() const { return points_.empty(); }
  const Eigen::Vector3d& last() const { return points_.back(); }
  // The trace's segments, then one to `hand` (so the line reaches the end-effector); only those
  // passing within `radius` of `centre` if given (a zoomed view draws no more than it shows).
  void append_to(mjvScene& scn, const Eigen::Vector3d& hand, const Eigen::Vector3d* centre = nullptr,
                 double radius = 0) const;

 private:
  void rebuild();
  double initial_spacing_, spacing_;
  std::array<float, 4> rgba_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<mjvGeom> geoms_;
};

// One arm to draw: its joint angles (one per joint of the model, any number), payload mass (the
// payload sphere shows when it has mass), its trace so far and where the hand is now (the trace's
// last segment ends there), and the colour the whole arm is drawn in.
struct ArmPose {
  const Eigen::VectorXd* q = nullptr;
  double payload_kg = 0;
  const Trace* trace = nullptr;  // nullptr: no trace
  Eigen::Vector3d hand = Eigen::Vector3d::Zero();
  const float* tint = nullptr;   // rgba (only rgb used): every moving geom and site of the arm in
                                 // it, opaque; nullptr: the model's own colours (one arm alone)
};

// The arm drawing of the videos and the live viewer, in one scene: the model's fixed geoms (with
// the camera from `cam`), then every arm's moving geoms and sites, in its tint if it has one, each
// a little larger than the last (arms in the same place show the last one's colour, not surfaces
// fighting for the same depth); then the desired path, every arm's trace and the reference point.
// The payload sphere is see-through and hangs below the hand, far enough that it never hides the
// end-effector from this camera. `data` is scratch: posed with each arm's angles (kinematics only)
// in turn. The payload mass of `model` is left at the last arm's. Throws std::invalid_argument if
// an arm has no angles or not one per joint (model->nq).
void draw_arms(mjModel* model, mjData* data, const mjvOption& vopt, mjvCamera& cam, const std::vector<ArmPose>& arms,
               const std::vector<mjvGeom>& path, const Eigen::Vector3d& reference, mjvScene& scn);

// The geoms a scene needs for `arms` arms of this model, the path and a full trace per arm.
int arm_scene_size(const mjModel* model, int arms, int path_geoms);

// The armature voltages for the text overlay, `per_line` joints a line ("+1.00 -0.50 +0.00 V"),
// the unit after the last; `lines` is set to the number of lines (at least 1).
std::string format_voltages(const Eigen::VectorXd& volts, int& lines, int per_line = 3);

}  // namespace armsim
