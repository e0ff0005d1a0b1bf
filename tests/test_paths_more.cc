// Tests of the path kinds of issue 10 (polyline, spline, helix, lissajous, trajectory) and of the
// trapezoid speed profile. Expected values are closed forms written out here (the helix and the
// arcs analytically, the lissajous through this file's own quadrature of its arc length), never
// the implementation's own numbers.
#include <armsim/task/path.h>

#include <gtest/gtest.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <armsim/core/errors.h>
#include <armsim/core/units.h>
#include <armsim/scene/feasibility.h>
#include <armsim/sim/simulation.h>

#include "support.h"

namespace armsim {
namespace {

namespace fs = std::filesystem;

Eigen::MatrixX3d rows(std::initializer_list<Eigen::Vector3d> points) {
  Eigen::MatrixX3d m(points.size(), 3);
  int i = 0;
  for (const Eigen::Vector3d& p : points) m.row(i++) = p.transpose();
  return m;
}

using test::expect_invalid;

// Largest errors of central differences of sample() over `times` (h = 1e-4 s): velocity against
// the difference of positions, acceleration against that of velocities, and how far |velocity|
// strays from `speed` (< 0 to skip).
struct DifferenceErrors {
  double velocity = 0, acceleration = 0, speed = 0;
};

DifferenceErrors difference_errors(const Path& path, const std::vector<double>& times, double speed) {
  const double h = 1e-4;
  DifferenceErrors e;
  for (double t : times) {
    const PathSample before = path.sample(t - h), now = path.sample(t), after = path.sample(t + h);
    e.velocity = std::max(e.velocity, ((after.position - before.position) / (2 * h) - now.velocity).norm());
    e.acceleration = std::max(e.acceleration, ((after.velocity - before.velocity) / (2 * h) - now.acceleration).norm());
    if (speed >= 0) e.speed = std::max(e.speed, std::abs(now.velocity.norm() - speed));
  }
  return e;
}

std::vector<double> random_times(double from, double to, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> time_of(from, to);
  std::vector<double> times(count);
  for (double& t : times) t = time_of(rng);
  return times;
}

// For RecordProperty: the measured errors in the test's XML/JSON output.
std::string sci(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}

double lap_time(const Path& path) { return path.length() / path.speed(); }

// ---- helix -----------------------------------------------------------------------------------

struct Helix {
  Eigen::Vector3d center{0.4, 0.05, 0.1}, axis{0.0, 0.3, 1.0}, start{1.0, 0.0, 0.0};
  double radius = 0.05, pitch = 0.03, turns = 2.5, speed = 0.02;
  Eigen::Vector3d n() const { return axis.normalized(); }
  Eigen::Vector3d e1() const { return (start - start.dot(n()) * n()).normalized(); }
  Eigen::Vector3d e2() const { return n().cross(e1()); }
  double rise() const { return pitch / (2 * kPi); }
  double rate() const { return std::hypot(radius, rise()); }  // |dr/du|, constant
  std::unique_ptr<Path> make() const { return make_helix(center, axis, start, radius, pitch, turns, speed); }
  // The closed form at arc length s = speed t: u = s / rate.
  PathSample at(double t) const {
    const double u = speed * t / rate(), w = speed / rate();
    const Eigen::Vector3d radial = std::cos(u) * e1() + std::sin(u) * e2();
    const Eigen::Vector3d tangent = -std::sin(u) * e1() + std::cos(u) * e2();
    return {center + radius * radial + rise() * u * n(), w * (radius * tangent + rise() * n()), -w * w * radius * radial};
  }
};

TEST(PathHelix, MatchesTheClosedFormAndStopsAtItsEnd) {
  const Helix helix;
  const auto path = helix.make();
  EXPECT_EQ(path->kind(), "helix");
  EXPECT_FALSE(path->closed());
  EXPECT_NEAR(path->length(), 2 * kPi * helix.turns * helix.rate(), 1e-13);
  double position = 0, velocity = 0, acceleration = 0;
  for (double t : random_times(0.0, lap_time(*path), 2000, 1)) {
    const PathSample s = path->sample(t), expected = helix.at(t);
    position = std::max(position, (s.position - expected.position).norm());
    velocity = std::max(velocity, (s.velocity - expected.velocity).norm());
    acceleration = std::max(acceleration, (s.acceleration - expected.acceleration).norm());
  }
  RecordProperty("max_position_error_m", sci(position));
  EXPECT_LT(position, 1e-12);
  EXPECT_LT(velocity, 1e-13);
  EXPECT_LT(acceleration, 1e-13);
  // The end: the closed form's last point, then at rest there.
  const PathSample end = path->sample(lap_time(*path) + 1.0), expected = helix.at(lap_time(*path));
  EXPECT_LT((end.position - expected.position).norm(), 1e-12);
  EXPECT_EQ(end.velocity, Eigen::Vector3d::Zero());
  EXPECT_EQ(end.acceleration, Eigen::Vector3d::Zero());
}

TEST(PathHelix, DistanceOfPointsOnAndOffTheHelix) {
  const Helix helix;
  const auto path = helix.make();
  for (double t : random_times(0.0, lap_time(*path), 300, 2)) {
    const PathSample s = helix.at(t);
    EXPECT_LT(path->distance(s.position), 1e-12) << "t = " << t;
    // Radially out or in by 1 cm: normal to the tangent, and the next turn is 3 cm up.
    const Eigen::Vector3d radial = -s.acceleration.normalized();
    EXPECT_NEAR(path->distance(s.position - 0.01 * radial), 0.01, 1e-12) << "t = " << t;
    EXPECT_NEAR(path->distance(s.position + 0.01 * radial), 0.01, 1e-12) << "t = " << t;
  }
  // Beyond the start, back along the tangent: the start point is nearest.
  const PathSample start = helix.at(0.0);
  EXPECT_NEAR(path->distance(start.position - 0.004 * start.velocity.normalized()), 0.004, 1e-12);
}

// ---- lissajous -------------------------------------------------------------------------------

struct Figure8 {
  Eigen::Vector3d center{0.42, 0.0, 0.12}, u{0.0, 1.0, 0.0}, v{0.3, 0.0, 1.0};
  double a_u = 0.06, a_v = 0.03, speed = 0.02;
  int f_u = 1, f_v = 2;
  double phase = 0.0;
  Eigen::Vector3d e1() const { return u.normalized(); }
  Eigen::Vector3d e2() const { return (v - v.dot(e1()) * e1()).normalized(); }
  std::unique_ptr<Path> make() const { return make_lissajous(center, u, v, a_u, a_v, f_u, f_v, phase, speed); }
  Eigen::Vector3d r(double th) const {
    return center + a_u * std::sin(f_u * th + phase) * e1() + a_v * std::sin(f_v * th) * e2();
  }
  Eigen::Vector3d dr(double th) const {
    return a_u * f_u * std::cos(f_u * th + phase) * e1() + a_v * f_v * std::cos(f_v * th) * e2();
  }
  Eigen::Vector3d ddr(double th) const {
    return -a_u * f_u * f_u * std::sin(f_u * th + phase) * e1() - a_v * f_v * f_v * std::sin(f_v * th) * e2();
  }
  // Arc length from 0 to th by composite Simpson on 20000 steps (error ~1e-16 m here).
  double arc_length(double th) const {
    const int steps = 20000;
    const double h = th / steps;
    double sum = dr(0).norm() + dr(th).norm();
    for (int k = 1; k < steps; ++k) sum += (k % 2 ? 4 : 2) * dr(k * h).norm();
    return sum * h / 3;
  }
};

TEST(PathLissajous, FigureEightAtConstantSpeedMatchesItsArcLength) {
  const Figure8 f;
  const auto path = f.make();
  EXPECT_EQ(path->kind(), "lissajous");
  EXPECT_TRUE(path->closed());
  EXPECT_NEAR(path->length(), f.arc_length(2 * kPi), 1e-11);
  // At the time the reference has run the arc length to th, it is at r(th), with velocity
  // speed * r'/|r'| and acceleration speed^2 * (the part of r'' normal to r') / |r'|^2.
  double position = 0, velocity = 0, acceleration = 0;
  for (double th : random_times(0.0, 2 * kPi, 200, 3)) {
    const PathSample s = path->sample(f.arc_length(th) / f.speed);
    const Eigen::Vector3d tangent = f.dr(th).normalized();
    const Eigen::Vector3d normal_part = f.ddr(th) - f.ddr(th).dot(tangent) * tangent;
    position = std::max(position, (s.position - f.r(th)).norm());
    velocity = std::max(velocity, (s.velocity - f.speed * tangent).norm());
    acceleration = std::max(acceleration, (s.acceleration - f.speed * f.speed * normal_part / f.dr(th).squaredNorm()).norm());
  }
  RecordProperty("max_position_error_m", sci(position));
  EXPECT_LT(position, 1e-11);
  EXPECT_LT(velocity, 1e-11);
  EXPECT_LT(acceleration, 1e-10);
  // The figure-8 crosses itself at the center, where it starts, and again after half a lap.
  EXPECT_LT((path->sample(0.0).position - f.center).norm(), 1e-15);
  EXPECT_LT((path->sample(0.5 * lap_time(*path)).position - f.center).norm(), 1e-11);
}

TEST(PathLissajous, SpeedIsConstantAndDifferencesMatchAcrossLaps) {
  const Figure8 f;
  const auto path = f.make();
  const DifferenceErrors e = difference_errors(*path, random_times(1e-3, 3 * lap_time(*path), 1000, 4), f.speed);
  RecordProperty("fd_velocity_error_mps", sci(e.velocity));
  RecordProperty("fd_acceleration_error_mps2", sci(e.acceleration));
  EXPECT_LT(e.speed, 1e-15);
  EXPECT_LT(e.velocity, 1e-9);   // measured 9e-11
  EXPECT_LT(e.acceleration, 2e-9);  // measured 5e-10: h^2 / 6 |p''''| where the lobes' curvature turns fastest
  for (double t : random_times(0.0, 2 * lap_time(*path), 100, 5)) {
    const PathSample a = path->sample(t), b = path->sample(t + lap_time(*path));
    EXPECT_LT((a.position - b.position).norm(), 1e-12) << "t = " << t;
    EXPECT_LT((a.velocity - b.velocity).norm(), 1e-12) << "t = " << t;
  }
}

TEST(PathLissajous, DistanceOfPointsOnAndOffTheCurve) {
  const Figure8 f;
  const auto path = f.make();
  const Eigen::Vector3d out_of_plane = f.e1().cross(f.e2());
  for (double th : random_times(0.0, 2 * kPi, 300, 6)) {
    EXPECT_LT(path->distance(f.r(th)), 1e-12) << "th = " << th;
    // Out of the plane: the same nearest point.
    EXPECT_NEAR(path->distance(f.r(th) + 0.01 * out_of_plane), 0.01, 1e-12) << "th = " << th;
  }
  // In the plane, 1 mm along the normal at points away from the crossing (|th - k pi| > 0.3).
  for (double th : {0.6, 1.2, 1.5708, 2.0, 2.6, 3.6, 4.4, 5.0, 5.6}) {
    const Eigen::Vector3d tangent = f.dr(th).normalized();
    const Eigen::Vector3d normal = out_of_plane.cross(tangent);
    EXPECT_NEAR(path->distance(f.r(th) + 0.001 * normal), 0.001, 1e-12) << "th = " << th;
    EXPECT_NEAR(path->distance(f.r(th) - 0.001 * normal), 0.001, 1e-12) << "th = " << th;
  }
}

TEST(PathLissajous, RejectsInvalidArguments) {
  const Figure8 f;
  expect_invalid([&] { make_lissajous(f.center, f.u, f.v, f.a_u, f.a_v, 2, 4, 0.0, 0.02); }, "coprime");
  expect_invalid([&] { make_lissajous(f.center, f.u, f.v, f.a_u, f.a_v, 0, 1, 0.0, 0.02); }, "frequency_u");
  expect_invalid([&] { make_lissajous(f.center, f.u, f.v, f.a_u, f.a_v, 1, 1, 0.0, 0.02); }, "stop");
  expect_invalid([&] { make_lissajous(f.center, f.u, 2.0 * f.u, f.a_u, f.a_v, 1, 2, 0.0, 0.02); }, "parallel");
  expect_invalid([&] { make_lissajous(f.center, f.u, f.v, 0.0, f.a_v, 1, 2, 0.0, 0.02); }, "amplitude_u");
}

// ---- polyline --------------------------------------------------------------------------------

// An L in the plane x = 0.4: 10 cm along +y, then 20 cm along +z, then 10 cm back along -y.
Eigen::MatrixX3d l_waypoints() {
  return rows({{0.4, 0.0, 0.1}, {0.4, 0.1, 0.1}, {0.4, 0.1, 0.3}, {0.4, 0.0, 0.3}});
}

TEST(PathPolyline, SharpCornersLengthsAndVelocities) {
  const auto open = make_polyline(l_waypoints(), false, 0.0, 0.01);
  EXPECT_EQ(open->kind(), "polyline");
  EXPECT_FALSE(open->closed());
  EXPECT_NEAR(open->length(), 0.4, 1e-15);
  EXPECT_LT((open->sample(5.0).position - Eigen::Vector3d(0.4, 0.05, 0.1)).norm(), 1e-15);
  EXPECT_LT((open->sample(20.0).position - Eigen::Vector3d(0.4, 0.1, 0.2)).norm(), 1e-15);
  EXPECT_LT((open->sample(20.0).velocity - Eigen::Vector3d(0.0, 0.0, 0.01)).norm(), 1e-15);
  // Stops at the last waypoint.
  EXPECT_LT((open->sample(41.0).position - Eigen::Vector3d(0.4, 0.0, 0.3)).norm(), 1e-15);
  EXPECT_EQ(open->sample(40.5).velocity, Eigen::Vector3d::Zero());
  const auto closed = make_polyline(l_waypoints(), true, 0.0, 0.01);
  EXPECT_TRUE(closed->closed());
  EXPECT_NEAR(closed->length(), 0.6, 1e-15);
  EXPECT_LT((closed->sample(50.0).position - Eigen::Vector3d(0.4, 0.0, 0.2)).norm(), 1e-15);  // closing side
  EXPECT_LT((closed->sample(60.0 + 5.0).position - Eigen::Vector3d(0.4, 0.05, 0.1)).norm(), 1e-14);
}

TEST(PathPolyline, BlendedCornersAreTangentArcs) {
  const double radius = 0.02, speed = 0.01;
  const auto path = make_polyline(l_waypoints(), false, radius, speed);
  // Two right angles: each arc replaces 2 r of straight path by pi r / 2.
  EXPECT_NEAR(path->length(), 0.4 - 4 * radius + kPi * radius, 1e-15);
  // The first arc: from (0.1 - r) along +y, about the center (0.4, 0.1 - r, 0.1 + r).
  const Eigen::Vector3d center(0.4, 0.1 - radius, 0.1 + radius);
  const double arc_start = (0.1 - radius) / speed, arc_time = 0.5 * kPi * radius / speed;
  for (double f : {0.01, 0.25, 0.5, 0.9}) {  // (at f = 0 rounding may still put it on the segment)
    const PathSample s = path->sample(arc_start + f * arc_time);
    EXPECT_NEAR((s.position - center).norm(), radius, 1e-15) << f;
    EXPECT_NEAR(s.velocity.norm(), speed, 1e-15) << f;
    EXPECT_LT((s.acceleration + speed * speed / radius * (s.position - center) / radius).norm(), 1e-15) << f;
  }
  // Velocity continuous at the arc's ends (no corner left).
  for (double t : {arc_start, arc_start + arc_time}) {
    EXPECT_LT((path->sample(t - 1e-9).velocity - path->sample(t + 1e-9).velocity).norm(), 1e-10) << t;
  }
  // The corner waypoint itself is r (sqrt 2 - 1) from the arc.
  EXPECT_NEAR(path->distance({0.4, 0.1, 0.1}), radius * (std::sqrt(2.0) - 1), 1e-15);
  const DifferenceErrors e = difference_errors(*path, random_times(0.01, lap_time(*path) - 0.01, 500, 7), speed);
  EXPECT_LT(e.speed, 1e-15);
  // Up to h |acceleration jump| / 2 = 2.5e-7 m/s where t +- h straddles an arc's end.
  EXPECT_LT(e.velocity, 1e-6);
}

TEST(PathPolyline, DistanceOfPointsOnAndOffThePath) {
  const auto path = make_polyline(l_waypoints(), true, 0.02, 0.01);
  for (double t : random_times(0.0, lap_time(*path), 500, 8)) EXPECT_LT(path->distance(path->sample(t).position), 1e-15);
  EXPECT_NEAR(path->distance({0.43, 0.05, 0.1}), 0.03, 1e-15);   // off the plane, over the first side
  EXPECT_NEAR(path->distance({0.4, 0.05, 0.08}), 0.02, 1e-15);   // below the first side, in the plane
  EXPECT_NEAR(path->distance({0.4, 0.05, 0.2}), 0.05, 1e-15);    // the middle: 5 cm to the nearest sides
}

TEST(PathPolyline, RejectsInvalidArguments) {
  expect_invalid([] { make_polyline(rows({{0.4, 0, 0.1}}), false, 0.0, 0.01); }, "at least 2");
  expect_invalid([] { make_polyline(rows({{0.4, 0, 0.1}, {0.5, 0, 0.1}}), true, 0.0, 0.01); }, "at least 3");
  expect_invalid([] { make_polyline(rows({{0.4, 0, 0.1}, {0.4, 0, 0.1}, {0.5, 0, 0.1}}), false, 0.0, 0.01); }, "coincide");
  // The 10 cm segments hold arcs of at most 10 cm tangent length in all: 2 r at the right angles.
  expect_invalid([] { make_polyline(l_waypoints(), true, 0.051, 0.01); }, "blend_radius_m must let the corner arcs fit");
  EXPECT_NO_THROW(make_polyline(l_waypoints(), true, 0.05, 0.01));
  expect_invalid([] { make_polyline(rows({{0.4, 0, 0.1}, {0.5, 0, 0.1}, {0.45, 0, 0.1}}), false, 0.01, 0.01); },
                 "turns back");
}

// ---- spline ----------------------------------------------------------------------------------

Eigen::MatrixX3d spline_waypoints() {
  return rows({{0.40, 0.00, 0.10}, {0.45, 0.04, 0.12}, {0.42, 0.09, 0.15}, {0.36, 0.07, 0.11}, {0.33, 0.02, 0.09}});
}

TEST(PathSpline, PassesThroughItsWaypointsAtConstantSpeed) {
  for (bool closed : {false, true}) {
    const auto path = make_spline(spline_waypoints(), closed, 0.02);
    EXPECT_EQ(path->closed(), closed);
    for (int i = 0; i < spline_waypoints().rows(); ++i)
      EXPECT_LT(path->distance(spline_waypoints().row(i).transpose()), 1e-12) << "waypoint " << i << " closed " << closed;
    EXPECT_LT((path->sample(0.0).position - spline_waypoints().row(0).transpose()).norm(), 1e-15);
    // Continuous velocity and acceleration: central differences over 1e-4 s match everywhere,
    // across the knots too (a jump in acceleration would show as ~|jump| / 2 in the velocity's).
    const double end = closed ? 2 * lap_time(*path) : lap_time(*path) - 1e-3;
    const DifferenceErrors e = difference_errors(*path, random_times(1e-3, end, 2000, 9), 0.02);
    RecordProperty(closed ? "closed_fd_acceleration_error" : "open_fd_acceleration_error", sci(e.acceleration));
    EXPECT_LT(e.speed, 1e-15) << closed;
    EXPECT_LT(e.velocity, 1e-8) << closed;
    EXPECT_LT(e.acceleration, 1e-6) << closed;
    // On the curve, and 2 mm off along the binormal (normal to the tangent, away from the bend).
    for (double t : random_times(0.2 * lap_time(*path), 0.8 * lap_time(*path), 200, 19)) {
      const PathSample s = path->sample(t);
      EXPECT_LT(path->distance(s.position), 1e-12) << t;
      if (s.acceleration.norm() < 1e-6) continue;
      const Eigen::Vector3d binormal = s.velocity.cross(s.acceleration).normalized();
      EXPECT_NEAR(path->distance(s.position + 0.002 * binormal), 0.002, 1e-12) << t << " closed " << closed;
    }
  }
}

TEST(PathSpline, NaturalEndsHaveNoCurvatureAndACollinearSplineIsItsLine) {
  const auto path = make_spline(spline_waypoints(), false, 0.02);
  EXPECT_LT(path->sample(0.0).acceleration.norm(), 1e-12);
  EXPECT_LT(path->sample(lap_time(*path) - 1e-12).acceleration.norm(), 1e-9);
  // Unevenly spaced waypoints on one line: the spline is that line at constant speed.
  const auto line = make_spline(rows({{0.4, 0.0, 0.1}, {0.4, 0.01, 0.1}, {0.4, 0.05, 0.1}, {0.4, 0.06, 0.1}}), false, 0.01);
  EXPECT_NEAR(line->length(), 0.06, 1e-15);
  for (double t : {0.5, 2.0, 4.5}) {
    EXPECT_LT((line->sample(t).position - Eigen::Vector3d(0.4, 0.01 * t, 0.1)).norm(), 1e-15) << t;
    EXPECT_LT(line->sample(t).acceleration.norm(), 1e-15) << t;
  }
}

TEST(PathSpline, PeriodicSplineThroughCirclePointsIsNearlyTheCircle) {
  // 16 points of a circle of 5 cm: a periodic cubic spline stays within about 5/384 h^4 |r''''|
  // = 5/384 h^4 / R^3 of it (h the chord).
  const double h = 2 * 0.05 * std::sin(kPi / 16), bound = 5.0 / 384 * std::pow(h, 4) / std::pow(0.05, 3);
  Eigen::MatrixX3d points(16, 3);
  for (int k = 0; k < 16; ++k) points.row(k) << 0.4 + 0.05 * std::cos(2 * kPi * k / 16), 0.05 * std::sin(2 * kPi * k / 16), 0.1;
  const auto path = make_spline(points, true, 0.02);
  EXPECT_NEAR(path->length(), 2 * kPi * 0.05, 2 * kPi * bound);
  for (double t : random_times(0.0, lap_time(*path), 200, 10))
    EXPECT_NEAR((path->sample(t).position - Eigen::Vector3d(0.4, 0.0, 0.1)).norm(), 0.05, bound) << t;
}

TEST(PathSpline, RejectsInvalidArguments) {
  expect_invalid([] { make_spline(rows({{0.4, 0, 0.1}}), false, 0.01); }, "at least 2");
  expect_invalid([] { make_spline(rows({{0.4, 0, 0.1}, {0.5, 0, 0.1}}), true, 0.01); }, "at least 3");
  expect_invalid([] { make_spline(rows({{0.4, 0, 0.1}, {0.5, 0, 0.1}, {0.5, 0, 0.1}}), false, 0.01); }, "coincide");
  expect_invalid([] { make_spline(rows({{0.4, 0, 0.1}, {0.5, 0, 0.1}, {0.4, 0, 0.1}}), true, 0.01); }, "coincide");
}

// ---- trajectory ------------------------------------------------------------------------------

// x = 0.4 + 0.02 sin(t), y = 0.01 t, z = 0.1 + 0.01 cos(2 t), sampled every 0.05 s over 10 s.
Eigen::Vector3d wave(double t) { return {0.4 + 0.02 * std::sin(t), 0.01 * t, 0.1 + 0.01 * std::cos(2 * t)}; }
Eigen::Vector3d wave_velocity(double t) { return {0.02 * std::cos(t), 0.01, -0.02 * std::sin(2 * t)}; }
Eigen::Vector3d wave_acceleration(double t) { return {-0.02 * std::sin(t), 0.0, -0.04 * std::cos(2 * t)}; }

std::unique_ptr<Path> wave_trajectory(std::vector<double>* times_out = nullptr) {
  std::vector<double> times;
  Eigen::MatrixX3d positions(201, 3);
  for (int i = 0; i <= 200; ++i) {
    times.push_back(0.05 * i);
    positions.row(i) = wave(times.back()).transpose();
  }
  if (times_out) *times_out = times;
  return make_trajectory(times, positions);
}

TEST(PathTrajectory, InterpolatesItsRowsWithContinuousDerivatives) {
  std::vector<double> times;
  const auto path = wave_trajectory(&times);
  EXPECT_EQ(path->kind(), "trajectory");
  EXPECT_FALSE(path->closed());
  EXPECT_NEAR(path->length() / path->speed(), 10.0, 1e-12);  // mean speed: the duration
  for (double t : times) EXPECT_LT((path->sample(t).position - wave(t)).norm(), 1e-15) << t;
  // Away from the natural ends (zero acceleration there, 2 s margin), the spline's derivatives
  // are the function's within the interpolation error (h = 0.05 s: ~h^3 and ~h^2).
  double velocity = 0, acceleration = 0;
  for (double t : random_times(2.0, 8.0, 500, 11)) {
    velocity = std::max(velocity, (path->sample(t).velocity - wave_velocity(t)).norm());
    acceleration = std::max(acceleration, (path->sample(t).acceleration - wave_acceleration(t)).norm());
  }
  RecordProperty("velocity_error_mps", sci(velocity));
  RecordProperty("acceleration_error_mps2", sci(acceleration));
  // Bounds h^3 / 24 |f''''| and h^2 / 12 |f''''|, |f''''| <= 0.17 m/s^4, doubled.
  EXPECT_LT(velocity, 2 * std::pow(0.05, 3) / 24 * 0.17);
  EXPECT_LT(acceleration, 2 * std::pow(0.05, 2) / 12 * 0.17);
  const DifferenceErrors e = difference_errors(*path, random_times(1e-3, 10.0 - 1e-3, 1000, 12), -1);
  // h^2 / 6 |p'''|: near a natural end the spline's p''' reaches |f''(end)| / step = 0.8 m/s^3.
  EXPECT_LT(e.velocity, 2 * 1e-8 / 6 * 0.8);
  EXPECT_LT(e.acceleration, 1e-6);
  // Before 0 and after the last row: at rest at the first and the last position.
  EXPECT_LT((path->sample(-1.0).position - wave(0.0)).norm(), 1e-15);
  EXPECT_LT((path->sample(12.0).position - wave(10.0)).norm(), 1e-15);
  EXPECT_EQ(path->sample(12.0).velocity, Eigen::Vector3d::Zero());
  for (double t : random_times(0.0, 10.0, 200, 13)) EXPECT_LT(path->distance(path->sample(t).position), 1e-12) << t;
  // 5 mm off along the spline's curvature-free direction out of its osculating plane.
  const PathSample s = path->sample(5.0);
  const Eigen::Vector3d binormal = s.velocity.cross(s.acceleration).normalized();
  EXPECT_NEAR(path->distance(s.position + 0.005 * binormal), 0.005, 1e-9);
}

TEST(PathTrajectory, RejectsInvalidArguments) {
  const Eigen::MatrixX3d two = rows({{0.4, 0, 0.1}, {0.5, 0, 0.1}});
  expect_invalid([&] { make_trajectory({0.0}, rows({{0.4, 0, 0.1}})); }, "at least 2");
  expect_invalid([&] { make_trajectory({0.5, 1.0}, two); }, "start at 0");
  expect_invalid([&] { make_trajectory({0.0, 0.0}, two); }, "increase strictly");
  expect_invalid([&] { make_trajectory({0.0, 1.0}, rows({{0.4, 0, 0.1}, {0.4, 0, 0.1}})); }, "same point");
}

// ---- trapezoid speed profile -----------------------------------------------------------------

// Largest tangential acceleration (d|v|/dt along the motion) and the time |v| first reaches `speed`.
struct ProfileScan {
  double max_tangential = 0, cruise_time = -1;
};

ProfileScan scan_profile(const Path& path, double until, double speed) {
  ProfileScan scan;
  for (double t = 0; t < until; t += 1e-3) {
    const PathSample s = path.sample(t);
    if (s.velocity.norm() > 0) scan.max_tangential = std::max(scan.max_tangential, std::abs(s.acceleration.dot(s.velocity.normalized())));
    if (scan.cruise_time < 0 && s.velocity.norm() >= speed * (1 - 1e-12)) scan.cruise_time = t;
  }
  return scan;
}

TEST(PathTrapezoid, StartsFromRestWithTheGivenAccelerationOnAClosedPath) {
  const double speed = 0.02, accel = 0.01;  // 2 s to cruise over 2 cm
  const Figure8 f;
  const auto constant = f.make();
  const auto path = make_trapezoid(f.make(), accel);
  EXPECT_EQ(path->kind(), "lissajous");
  EXPECT_EQ(path->length(), constant->length());
  EXPECT_EQ(path->speed(), speed);
  EXPECT_EQ(path->sample(0.0).velocity, Eigen::Vector3d::Zero());
  const ProfileScan scan = scan_profile(*path, 10.0, speed);
  EXPECT_NEAR(scan.max_tangential, accel, 1e-12);
  EXPECT_NEAR(scan.cruise_time, speed / accel, 1e-3);  // the scan's step
  for (double t : random_times(0.0, speed / accel, 100, 14)) EXPECT_NEAR(path->sample(t).velocity.norm(), accel * t, 1e-15);
  // After the ramp: the constant-speed path late by half the ramp time, lap after lap.
  for (double t : random_times(speed / accel, 3 * lap_time(*path), 200, 15)) {
    const PathSample a = path->sample(t), b = constant->sample(t - 0.5 * speed / accel);
    EXPECT_LT((a.position - b.position).norm(), 1e-12) << t;
    EXPECT_LT((a.velocity - b.velocity).norm(), 1e-12) << t;
    EXPECT_LT((a.acceleration - b.acceleration).norm(), 1e-12) << t;
  }
  // Smooth velocity through the ramp's end; on the geometry all along.
  const DifferenceErrors e = difference_errors(*path, random_times(1e-3, 30.0, 500, 16), -1);
  EXPECT_LT(e.velocity, 1e-9);
  for (double t : random_times(0.0, 30.0, 200, 17)) EXPECT_LT(path->distance(path->sample(t).position), 1e-12) << t;
}

TEST(PathTrapezoid, AnOpenPathDeceleratesToRestAtItsEnd) {
  const double speed = 0.01, accel = 0.005;  // 2 s ramps over 1 cm each, on 40 cm
  const auto path = make_trapezoid(make_polyline(l_waypoints(), false, 0.02, speed), accel);
  const double length = path->length(), end_time = length / speed + speed / accel;
  const ProfileScan scan = scan_profile(*path, end_time + 1, speed);
  EXPECT_NEAR(scan.cruise_time, speed / accel, 1e-3);
  // The tangential acceleration is +-accel on the ramps, 0 when cruising (arcs add only normal acceleration).
  EXPECT_NEAR(scan.max_tangential, accel, 1e-12);
  EXPECT_NEAR(path->sample(end_time - 0.5).velocity.norm(), accel * 0.5, 1e-15);
  const PathSample end = path->sample(end_time), later = path->sample(end_time + 5.0);
  EXPECT_LT((end.position - Eigen::Vector3d(0.4, 0.0, 0.3)).norm(), 1e-12);
  EXPECT_LT(end.velocity.norm(), 1e-12);
  EXPECT_EQ(later.velocity, Eigen::Vector3d::Zero());
  EXPECT_LT((later.position - Eigen::Vector3d(0.4, 0.0, 0.3)).norm(), 1e-15);
  // A path too short to reach the speed: a triangle peaking at sqrt(accel * length) halfway.
  const auto short_path = make_trapezoid(make_polyline(rows({{0.4, 0, 0.1}, {0.4, 0.004, 0.1}}), false, 0.0, speed), accel);
  const double peak_time = std::sqrt(0.004 / accel);
  EXPECT_NEAR(short_path->sample(peak_time).velocity.norm(), std::sqrt(accel * 0.004), 1e-15);
  EXPECT_LT((short_path->sample(2 * peak_time).position - Eigen::Vector3d(0.4, 0.004, 0.1)).norm(), 1e-15);
  EXPECT_LT((short_path->sample(peak_time).position - Eigen::Vector3d(0.4, 0.002, 0.1)).norm(), 1e-15);
}

TEST(PathTrapezoid, SampleGeometryIsTheConstantSpeedPaths) {
  const Figure8 f;
  const auto path = make_trapezoid(f.make(), 0.01);
  const std::vector<Eigen::Vector3d> a = sample_geometry(*path, 50), b = sample_geometry(*f.make(), 50);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << i;
  // An open path's points run from its start to its end.
  const auto open = make_polyline(l_waypoints(), false, 0.0, 0.01);
  const std::vector<Eigen::Vector3d> points = sample_geometry(*open, 5);
  EXPECT_LT((points.front() - Eigen::Vector3d(0.4, 0.0, 0.1)).norm(), 1e-15);
  EXPECT_LT((points[2] - Eigen::Vector3d(0.4, 0.1, 0.2)).norm(), 1e-15);
  EXPECT_LT((points.back() - Eigen::Vector3d(0.4, 0.0, 0.3)).norm(), 1e-15);
}

// ---- read_path for the new kinds and keys ------------------------------------------------------

std::string read_failure(const std::string& text, const std::string& file = "t.toml") {
  try {
    const toml::table table = toml::parse(text);
    read_path(TableReader(&table, file, "path"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const std::string kFigure8 =
    "kind = \"lissajous\"\nspeed_mps = 0.02\ncenter = [0.42, 0.0, 0.12]\nu = [0, 1, 0]\nv = [0, 0, 1]\n"
    "amplitude_u_m = 0.06\namplitude_v_m = 0.03\n";

TEST(ReadPathProfiles, TrapezoidNeedsItsAccelerationAndNothingElseDoes) {
  EXPECT_EQ(read_failure(kFigure8 + "profile = \"trapezoid\"\naccel_mps2 = 0.01\n"), "");
  EXPECT_NE(read_failure(kFigure8 + "profile = \"trapezoid\"\n").find("field 'path.accel_mps2': missing"), std::string::npos);
  EXPECT_NE(read_failure(kFigure8 + "profile = \"trapezoid\"\naccel_mps2 = 11\n").find("field 'path.accel_mps2'"),
            std::string::npos);
  EXPECT_NE(read_failure(kFigure8 + "accel_mps2 = 0.01\n").find("field 'path.accel_mps2': applies only"), std::string::npos);
  EXPECT_NE(read_failure(kFigure8 + "profile = \"s-curve\"\n").find("field 'path.profile': must be"), std::string::npos);
  EXPECT_NE(read_failure(kFigure8 + "frequency_v = 4\nfrequency_u = 2\n").find("coprime"), std::string::npos);
  EXPECT_NE(read_failure(kFigure8 + "frequency_v = 1.5\n").find("field 'path.frequency_v'"), std::string::npos);
}

TEST(ReadPathProfiles, PolylineAndSplineKeys) {
  const std::string polyline = "kind = \"polyline\"\nspeed_mps = 0.01\nwaypoints = [[0.4, 0, 0.1], [0.4, 0.1, 0.1], [0.4, 0.1, 0.2]]\n";
  EXPECT_EQ(read_failure(polyline), "");
  EXPECT_NE(read_failure(polyline + "blend_radius_m = 0.2\n").find("field 'path.blend_radius_m': blend_radius_m must let"),
            std::string::npos);
  EXPECT_NE(read_failure(polyline + "closed = 1\n").find("field 'path.closed'"), std::string::npos);
  EXPECT_NE(read_failure("kind = \"spline\"\nspeed_mps = 0.01\nwaypoints = [[0.4, 0, 0.1]]\n")
                .find("field 'path.waypoints': must be an array of 2 to 10000 arrays of 3 numbers (got 1)"),
            std::string::npos);
  EXPECT_NE(read_failure("kind = \"spline\"\nspeed_mps = 0.01\nwaypoints = [[0.4, 0, 0.1], [0.4, 0.1]]\n")
                .find("field 'path.waypoints': element 1 must be an array of 3 numbers"),
            std::string::npos);
  EXPECT_NE(read_failure("kind = \"spline\"\nspeed_mps = 0.01\nwaypoints = [[0.4, 0, 0.1], [0.4, 0, 0.1]]\n")
                .find("field 'path.waypoints': waypoints must not repeat"),
            std::string::npos);
}

// A scene folder with a trajectory CSV beside the scene file; removed at the end.
class TrajectoryFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("armsim_paths_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "data");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string scene() const { return (dir_ / "scene.toml").string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(dir_ / name) << text; }
  fs::path dir_;
};

TEST_F(TrajectoryFiles, FileIsRelativeToTheSceneAndChecked) {
  write("data/ok.csv", "t, x, y, z\n0, 0.4, 0, 0.1\n0.5, 0.41, 0.01, 0.1\n\n1.5, 0.42, 0.0, 0.12\n");
  const toml::table table = toml::parse("kind = \"trajectory\"\nfile = \"data/ok.csv\"\n");
  const auto path = read_path(TableReader(&table, scene(), "path"));
  EXPECT_EQ(path->kind(), "trajectory");
  EXPECT_NEAR(path->length() / path->speed(), 1.5, 1e-12);
  EXPECT_LT((path->sample(0.5).position - Eigen::Vector3d(0.41, 0.01, 0.1)).norm(), 1e-15);
  const auto failure = [&](const std::string& csv) {
    write("data/bad.csv", csv);
    return read_failure("kind = \"trajectory\"\nfile = \"data/bad.csv\"\n", scene());
  };
  const std::string shown = (dir_ / "data/bad.csv").string();
  std::string why = failure("t,x,y,z\n0,0.4,0,0.1\n1,0.4,0,0.1\n1,0.5,0,0.1\n");
  EXPECT_NE(why.find(scene() + ": field 'path.file': " + shown + ":4: the times must increase strictly"), std::string::npos)
      << why;
  why = failure("time,x,y,z\n0,0.4,0,0.1\n");
  EXPECT_NE(why.find(shown + ":1: the header must be t,x,y,z"), std::string::npos) << why;
  why = failure("t,x,y,z\n0,0.4,0,0.1\n1,0.4,abc,0.1\n");
  EXPECT_NE(why.find(shown + ":3: column 3: 'abc' is not a finite number"), std::string::npos) << why;
  why = failure("t,x,y,z\n0,0.4,0,0.1\n1,0.4,0,0.1,7\n");
  EXPECT_NE(why.find(shown + ":3: more than 4 columns"), std::string::npos) << why;
  why = failure("t,x,y,z\n0,0.4,0,0.1\n");
  EXPECT_NE(why.find(shown + ":2: at least 2 rows"), std::string::npos) << why;
  why = failure("t,x,y,z\n0.1,0.4,0,0.1\n1,0.4,0,0.1\n");
  EXPECT_NE(why.find(shown + ":2: the times must start at 0"), std::string::npos) << why;
  why = read_failure("kind = \"trajectory\"\nfile = \"data/none.csv\"\n", scene());
  EXPECT_NE(why.find("field 'path.file': " + (dir_ / "data/none.csv").string() + ": no such file"), std::string::npos) << why;
  why = read_failure("kind = \"trajectory\"\nfile = \"data/ok.csv\"\nspeed_mps = 0.01\n", scene());
  EXPECT_NE(why.find("field 'path.speed_mps': does not apply to kind 'trajectory'"), std::string::npos) << why;
  why = read_failure("kind = \"trajectory\"\nfile = \"data/ok.csv\"\nprofile = \"trapezoid\"\n", scene());
  EXPECT_NE(why.find("field 'path.profile': does not apply"), std::string::npos) << why;
}

// ---- the shipped figure-8 scene ----------------------------------------------------------------

TEST(ShippedFigure8, LoadsFeasibleAndStartsFromRest) {
  const Scene scene = load_validated_scene(test::source_path("models/scenes/figure8.toml"));
  EXPECT_TRUE(scene.warnings.empty());
  EXPECT_EQ(scene.path->kind(), "lissajous");
  EXPECT_EQ(scene.path->sample(0.0).velocity, Eigen::Vector3d::Zero());
  EXPECT_NEAR(scene.path->sample(2.0).velocity.norm(), 0.02, 1e-15);  // 2 cm/s after 2 s at 1 cm/s^2
  // One lap and the ramp fit in the run, with margin for the arm to reach the path first.
  EXPECT_GT(scene.duration, lap_time(*scene.path) + 2.0);
  const FeasibilityReport report = path_feasibility(scene, 0.0);
  EXPECT_LT(report.max_abs_voltage.maxCoeff(), 0.5 * scene.voltage_limit);
}

}  // namespace
}  // namespace armsim
