// Geometric reference paths (paper sec. 6: a rectangle at 1 cm/s, a 3-D circle at 2 cm/s, and
// the kinds of issue 10: polyline, spline, helix, lissajous, trajectory). A path is pure geometry
// plus a speed profile: it knows nothing of the arm. Each kind lives in its own file
// (src/task/KIND.cc: class, factory, reader) and is listed in src/task/path_registry.cc;
// read_path builds the one a scene's [path] table names. Curves parameterised by arc length share
// src/task/arc_length.h; the trapezoid speed profile wraps any kind (src/task/trapezoid.cc).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <armsim/config/config.h>

namespace armsim {

// Reference of the end-effector at one instant, in world coordinates (m, m/s, m/s^2).
struct PathSample {
  Eigen::Vector3d position;
  Eigen::Vector3d velocity;
  Eigen::Vector3d acceleration;
};

class Path {
 public:
  virtual ~Path() = default;
  // Reference at time t >= 0 (s). The path is traversed from its start point at constant speed
  // (or by the profile wrapping it, see make_trapezoid). A closed path repeats lap after lap; an
  // open one stops at its end point and stays there at rest. For t < 0 it returns the start point
  // at rest.
  virtual PathSample sample(double t) const = 0;
  // Euclidean distance (m) from point p to the path's geometry (not to the moving reference).
  virtual double distance(const Eigen::Vector3d& p) const = 0;
  // Length of one lap or of the whole open path (m), and the traversal speed (m/s): the cruise
  // speed of a profile; a trajectory's mean speed, so that length() / speed() is its duration.
  virtual double length() const = 0;
  virtual double speed() const = 0;
  virtual std::string kind() const = 0;
  // Closed paths end where they start; open ones (an open polyline or spline, a helix, a
  // trajectory) do not.
  virtual bool closed() const { return true; }
  // The same geometry traversed at constant speed() from the same start: the path itself unless a
  // speed profile wraps it (a trajectory keeps its own timing). sample_geometry samples it.
  virtual const Path& constant_speed() const { return *this; }
};

// Rectangle with its first corner at `corner`, sides along the unit vectors u then v (orthogonalised),
// of lengths `size_u` and `size_v`. Traversal: corner -> +u -> +v -> -u -> -v (back to corner).
std::unique_ptr<Path> make_rectangle(const Eigen::Vector3d& corner, const Eigen::Vector3d& u,
                                     const Eigen::Vector3d& v, double size_u, double size_v,
                                     double speed);

// Circle of `radius` around `center` in the plane with unit normal `normal`, starting at
// center + radius * (start direction projected onto the plane), turning counter-clockwise about
// `normal` (right-hand rule).
std::unique_ptr<Path> make_circle(const Eigen::Vector3d& center, const Eigen::Vector3d& normal,
                                  const Eigen::Vector3d& start_direction, double radius,
                                  double speed);

// Polyline through the rows of `waypoints` (m) at constant speed; closed: back from the last
// waypoint to the first. blend_radius > 0 rounds every corner by a circular arc of that radius
// tangent to both segments (velocity continuous, |acceleration| = speed^2 / radius on the arcs);
// a closed path then starts where its first segment leaves waypoint 0's arc. Throws if fewer than
// 2 (closed: 3) waypoints, two consecutive ones coincide, or a segment is too short for its arcs.
std::unique_ptr<Path> make_polyline(const Eigen::MatrixX3d& waypoints, bool closed, double blend_radius,
                                    double speed);

// Cubic spline through the rows of `waypoints`, parameterised by chord length: natural (zero
// curvature at both ends) when open, periodic when closed (back to the first waypoint): position,
// velocity and acceleration continuous everywhere; traversed at constant speed along its arc
// length (src/task/arc_length.h). Throws if fewer than 2 (closed: 3) waypoints or two consecutive
// ones coincide.
std::unique_ptr<Path> make_spline(const Eigen::MatrixX3d& waypoints, bool closed, double speed);

// Helix about `axis` through `center`: starts at center + radius * (start direction projected
// normal to the axis), turns counter-clockwise about the axis while rising `pitch` (m, may be
// negative or 0) along it per turn, for `turns` turns (open: it stops at the end).
std::unique_ptr<Path> make_helix(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                                 const Eigen::Vector3d& start_direction, double radius, double pitch, double turns,
                                 double speed);

// Lissajous curve center + amplitude_u sin(frequency_u th + phase) u + amplitude_v sin(frequency_v th) v
// (v orthogonalised against u), th over [0, 2 pi), closed, at constant speed along its arc length;
// frequencies 1 and 2 with phase 0 are a figure-8 through the center. Throws if the frequencies are not
// coprime integers in [1, 20] or the curve stops somewhere (e.g. 1:1 with phase 0 is a segment).
std::unique_ptr<Path> make_lissajous(const Eigen::Vector3d& center, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                     double amplitude_u, double amplitude_v, int frequency_u, int frequency_v,
                                     double phase, double speed);

// Trajectory through positions (one row per time, m) at `times` (s: the first 0, strictly
// increasing), interpolated by a natural cubic spline in time (C2: velocity and acceleration its
// derivatives); open: the last position at rest after the last time. Throws on fewer than 2 rows.
std::unique_ptr<Path> make_trajectory(const std::vector<double>& times, const Eigen::MatrixX3d& positions);

// The trapezoid speed profile on a path traversed at constant speed: from rest with
// `acceleration` (m/s^2) up to the path's speed(), then constant; an open path decelerates at the
// same rate to rest at its end (a short one never reaches the speed: peak sqrt(acceleration *
// length)). The arc-length acceleration is bounded by `acceleration`; the time to cruise is
// speed() / acceleration. Same geometry, length, speed, kind and closed() as the path.
std::unique_ptr<Path> make_trapezoid(std::unique_ptr<Path> constant_speed_path, double acceleration);

// `points_per_lap` points of the path's geometry, evenly spaced in arc length over one lap
// (the constant-speed reference at times k * lap_time / points_per_lap, k = 0 .. points_per_lap - 1;
// a closed path's start point is not repeated at the end; an open path's points run from its
// start to its end, k * lap_time / (points_per_lap - 1); a trajectory's are evenly spaced in time).
// For plots and workspace feasibility checks. Throws std::invalid_argument if points_per_lap < 1.
std::vector<Eigen::Vector3d> sample_geometry(const Path& path, int points_per_lap);

// One kind of path a scene's [path] table may name (`kind = "NAME"`).
struct PathKind {
  std::string name, summary;
  // Reads and range-checks the kind's own keys of the [path] table (every key but `kind`,
  // `speed_mps`, `profile` and `accel_mps2`, which read_path reads) and builds the path at
  // constant `speed` (m/s, already in (0, 1]); read_path applies the profile. A geometry error of the factory may be thrown as std::invalid_argument
  // "make_KIND: NAME must ...": read_path reports it on field NAME when the table has that key.
  std::function<std::unique_ptr<Path>(const TableReader& r, double speed)> read;
  // The kind's data set the timing (trajectory): speed_mps, profile and accel_mps2 do not apply
  // and read passes speed 0.
  bool own_timing = false;
};

// Every kind armsim knows, in the order they are listed (src/task/path_registry.cc).
const std::vector<PathKind>& path_kinds();

// The path of a [path] table: reads `kind`, `speed_mps` (in (0, 1] m/s), `profile` ("constant",
// the default, or "trapezoid" with `accel_mps2` in (0, 10] m/s^2), then the kind's own keys, and
// refuses any other key. Throws InputError naming the file and the field, e.g.
// "unknown path kind 'x' (known: rectangle, circle)".
std::unique_ptr<Path> read_path(const TableReader& r);

}  // namespace armsim
