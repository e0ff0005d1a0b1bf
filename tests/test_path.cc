// Tests of the reference paths. Expected values come from the geometry written out by hand or
// from the definitions in path.h (Gram-Schmidt axes, right-handed circle basis), never from
// running the implementation.
#include <armsim/task/path.h>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <Eigen/Geometry>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/core/units.h>
#include "support.h"

namespace armsim {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// The paper's rectangle, 1 cm/s, axis-aligned so that its corners can be written by hand.
// u is not unit and v is not orthogonal to u: the factory must normalise u and orthogonalise v,
// which makes the sides run along +y then +z.
struct AxisRectangle {
  Eigen::Vector3d corner{0.4, -0.1, 0.3};
  Eigen::Vector3d u{0.0, 3.0, 0.0};
  Eigen::Vector3d v{0.0, 0.5, 1.0};
  double size_u = 0.2;
  double size_v = 0.1;
  double speed = 0.01;
  // Corner k is reached after k sides; corners[4] closes the lap.
  std::array<Eigen::Vector3d, 5> corners{
      Eigen::Vector3d{0.4, -0.1, 0.3}, Eigen::Vector3d{0.4, 0.1, 0.3},
      Eigen::Vector3d{0.4, 0.1, 0.4}, Eigen::Vector3d{0.4, -0.1, 0.4},
      Eigen::Vector3d{0.4, -0.1, 0.3}};
  std::array<Eigen::Vector3d, 4> side_directions{Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
                                                 -Eigen::Vector3d::UnitY(),
                                                 -Eigen::Vector3d::UnitZ()};
  std::unique_ptr<Path> make() const { return make_rectangle(corner, u, v, size_u, size_v, speed); }
};

// A rectangle in a tilted plane, to catch anything that only works for axis-aligned input.
struct TiltedRectangle {
  Eigen::Vector3d corner{0.3, 0.2, 0.25};
  Eigen::Vector3d u{1.0, 2.0, 0.5};
  Eigen::Vector3d v{0.3, -0.1, 1.0};
  double size_u = 0.15;
  double size_v = 0.08;
  double speed = 0.01;
  Eigen::Vector3d unit_u() const { return u.normalized(); }
  Eigen::Vector3d unit_v() const { return (v - v.dot(unit_u()) * unit_u()).normalized(); }
  std::array<Eigen::Vector3d, 4> side_directions() const {
    return {unit_u(), unit_v(), -unit_u(), -unit_v()};
  }
  std::array<double, 4> side_lengths() const { return {size_u, size_v, size_u, size_v}; }
  std::unique_ptr<Path> make() const { return make_rectangle(corner, u, v, size_u, size_v, speed); }
};

// The paper's 3-D circle, 2 cm/s, in a plane tilted about two axes; the start direction has a
// component along the normal that the factory must project away.
struct TiltedCircle {
  Eigen::Vector3d center{0.35, 0.1, 0.3};
  Eigen::Vector3d normal{1.0, 1.0, 1.0};
  Eigen::Vector3d start_direction{1.0, 0.0, 0.0};
  double radius = 0.05;
  double speed = 0.02;
  Eigen::Vector3d unit_normal() const { return normal.normalized(); }
  Eigen::Vector3d e1() const {
    const Eigen::Vector3d n = unit_normal();
    return (start_direction - start_direction.dot(n) * n).normalized();
  }
  Eigen::Vector3d e2() const { return unit_normal().cross(e1()); }
  double lap_time() const { return 2.0 * kPi * radius / speed; }
  std::unique_ptr<Path> make() const {
    return make_circle(center, normal, start_direction, radius, speed);
  }
};

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));  // Accurate near 0 and pi, unlike acos.
}

// Time at which the rectangle reference is `fraction` of the way along side `side`, in lap `lap`.
double time_on_side(const TiltedRectangle& rect, int side, double fraction, int lap) {
  const std::array<double, 4> lengths = rect.side_lengths();
  double along = fraction * lengths[side];
  for (int i = 0; i < side; ++i) along += lengths[i];
  return (lap * 2.0 * (rect.size_u + rect.size_v) + along) / rect.speed;
}

// Bound on the error of a central difference (f(t+h) - f(t-h)) / 2h: truncation h^2/6 |f'''|,
// plus rounding of f (relative eps of its magnitude `value_scale`) and of t +- h (eps * t, which
// moves f by its derivative `rate_scale`), both divided by the step.
double central_difference_error_bound(double h, double third_derivative, double value_scale,
                                      double rate_scale, double t) {
  return h * h / 6.0 * third_derivative + kEps * (value_scale + rate_scale * t) / h;
}

using test::expect_invalid;

TEST(PathRectangle, ReportsKindLengthAndSpeed) {
  const AxisRectangle rect;
  const auto path = rect.make();
  EXPECT_EQ(path->kind(), "rectangle");
  EXPECT_NEAR(path->length(), 0.6, 1e-15);
  EXPECT_EQ(path->speed(), 0.01);
}

TEST(PathCircle, ReportsKindLengthAndSpeed) {
  const TiltedCircle circle;
  const auto path = circle.make();
  EXPECT_EQ(path->kind(), "circle");
  EXPECT_NEAR(path->length(), 2.0 * kPi * 0.05, 1e-15);
  EXPECT_EQ(path->speed(), 0.02);
}

TEST(PathRectangle, SidesRunAlongNormalisedAndOrthogonalisedAxes) {
  const AxisRectangle rect;
  const auto path = rect.make();
  // Midpoints of the four sides, at 10 s, 25 s, 40 s and 55 s into the 60 s lap.
  const std::array<double, 4> mid_times{10.0, 25.0, 40.0, 55.0};
  const std::array<Eigen::Vector3d, 4> midpoints{
      Eigen::Vector3d{0.4, 0.0, 0.3}, Eigen::Vector3d{0.4, 0.1, 0.35},
      Eigen::Vector3d{0.4, 0.0, 0.4}, Eigen::Vector3d{0.4, -0.1, 0.35}};
  for (int side = 0; side < 4; ++side) {
    const PathSample s = path->sample(mid_times[side]);
    EXPECT_LT((s.position - midpoints[side]).norm(), 1e-12) << "side " << side;
    EXPECT_LT((s.velocity - rect.speed * rect.side_directions[side]).norm(), 1e-15)
        << "side " << side;
  }
}

TEST(PathRectangle, SpeedEqualsSetSpeedAndAccelerationIsZeroOnSides) {
  const TiltedRectangle rect;
  const auto path = rect.make();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> side_of(0, 3), lap_of(0, 5);
  std::uniform_real_distribution<double> fraction_of(0.001, 0.999);
  for (int i = 0; i < 1000; ++i) {
    const int side = side_of(rng);
    const double t = time_on_side(rect, side, fraction_of(rng), lap_of(rng));
    const PathSample s = path->sample(t);
    EXPECT_NEAR(s.velocity.norm(), rect.speed, 1e-9) << "t = " << t;
    EXPECT_LT((s.velocity - rect.speed * rect.side_directions()[side]).norm(), 1e-12) << "t = " << t;
    EXPECT_EQ(s.acceleration, Eigen::Vector3d::Zero()) << "t = " << t;
  }
}

TEST(PathCircle, SpeedEqualsSetSpeedAndAccelerationIsCentripetal) {
  const TiltedCircle circle;
  const auto path = circle.make();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> time_of(0.0, 5.0 * circle.lap_time());
  for (int i = 0; i < 1000; ++i) {
    const double t = time_of(rng);
    const PathSample s = path->sample(t);
    EXPECT_NEAR(s.velocity.norm(), circle.speed, 1e-9) << "t = " << t;
    // Tangent: orthogonal to the radius and to the normal.
    const Eigen::Vector3d radial = s.position - circle.center;
    EXPECT_NEAR(s.velocity.dot(radial), 0.0, 1e-15) << "t = " << t;
    EXPECT_NEAR(s.velocity.dot(circle.unit_normal()), 0.0, 1e-15) << "t = " << t;
    // Centripetal: speed^2 / r pointing at the center.
    const Eigen::Vector3d expected =
        -(circle.speed * circle.speed / circle.radius) * radial / circle.radius;
    EXPECT_LT((s.acceleration - expected).norm(), 1e-12) << "t = " << t;
  }
}

TEST(PathRectangle, FiniteDifferenceOfPositionMatchesVelocityAwayFromCorners) {
  const TiltedRectangle rect;
  const auto path = rect.make();
  const double h = 1e-3;  // s; the 0.5 % margin below keeps t +- h on one side (>= 0.04 s away).
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> side_of(0, 3), lap_of(0, 2);
  std::uniform_real_distribution<double> fraction_of(0.005, 0.995);
  for (int i = 0; i < 500; ++i) {
    const double t = time_on_side(rect, side_of(rng), fraction_of(rng), lap_of(rng));
    const Eigen::Vector3d difference =
        (path->sample(t + h).position - path->sample(t - h).position) / (2.0 * h);
    // Straight sides: no truncation error, only rounding of positions (~0.5 m) and of t.
    const double tolerance =
        10.0 * central_difference_error_bound(h, 0.0, rect.corner.norm() + 0.2, rect.speed, t);
    EXPECT_LT((difference - path->sample(t).velocity).norm(), tolerance) << "t = " << t;
  }
}

TEST(PathCircle, FiniteDifferencesMatchVelocityAndAcceleration) {
  const TiltedCircle circle;
  const auto path = circle.make();
  const double h = 1e-3;  // s, i.e. 0.4 mrad of arc: truncation and rounding both ~1e-10.
  const double omega = circle.speed / circle.radius;
  const double position_scale = circle.center.norm() + circle.radius;
  std::mt19937 rng(5);
  // Includes lap boundaries: the circle is smooth across them.
  std::uniform_real_distribution<double> time_of(h, 3.0 * circle.lap_time());
  for (int i = 0; i < 500; ++i) {
    const double t = time_of(rng);
    const PathSample before = path->sample(t - h), now = path->sample(t), after = path->sample(t + h);
    // |d^k p / dt^k| = r omega^k on a circle at constant speed.
    const double velocity_tolerance = 10.0 * central_difference_error_bound(
        h, circle.radius * std::pow(omega, 3), position_scale, circle.speed, t);
    const double acceleration_tolerance = 10.0 * central_difference_error_bound(
        h, circle.radius * std::pow(omega, 4), circle.speed, circle.radius * omega * omega, t);
    EXPECT_LT(((after.position - before.position) / (2.0 * h) - now.velocity).norm(),
              velocity_tolerance) << "t = " << t;
    EXPECT_LT(((after.velocity - before.velocity) / (2.0 * h) - now.acceleration).norm(),
              acceleration_tolerance) << "t = " << t;
  }
}

TEST(PathRectangle, CornersAreTrueCorners) {
  const AxisRectangle rect;
  const auto path = rect.make();
  const std::array<double, 5> corner_times{0.0, 20.0, 30.0, 50.0, 60.0};  // s, at 1 cm/s
  const double just = 1e-6;  // s: 10 nm of travel, far below any rounding of a corner.
  for (int k = 0; k < 5; ++k) {
    const double t = corner_times[k];
    EXPECT_LT((path->sample(t).position - rect.corners[k]).norm(), 1e-12) << "corner " << k;
    // The corner at t = 0 has no "before" (t < 0 is the start at rest); the lap then repeats.
    const int side_before = (k + 3) % 4, side_after = k % 4;
    const PathSample after = path->sample(t + just);
    EXPECT_LT((after.velocity - rect.speed * rect.side_directions[side_after]).norm(), 1e-15)
        << "corner " << k;
    if (k == 0) continue;
    const PathSample before = path->sample(t - just);
    EXPECT_LT((before.velocity - rect.speed * rect.side_directions[side_before]).norm(), 1e-15)
        << "corner " << k;
    EXPECT_NEAR(angle_between(before.velocity, after.velocity), kPi / 2.0, 1e-9) << "corner " << k;
    // No rounding: 10 nm either side the reference is still on the straight sides.
    EXPECT_LT(path->distance(before.position), 1e-12);
    EXPECT_NEAR((before.position - rect.corners[k]).norm(), rect.speed * just, 1e-12);
    EXPECT_NEAR((after.position - rect.corners[k]).norm(), rect.speed * just, 1e-12);
  }
}

TEST(PathCircle, TurnsCounterClockwiseAboutNormal) {
  // Circle in the horizontal plane z = 0.5, normal +z, starting along +x: counter-clockwise
  // seen from above means +x -> +y -> -x -> -y. The start direction's z part must be dropped.
  const double radius = 0.1, speed = 0.02;
  const auto path = make_circle({0.0, 0.0, 0.5}, {0.0, 0.0, 2.0}, {1.0, 0.0, 3.0}, radius, speed);
  const double quarter = 0.5 * kPi * radius / speed;
  const std::array<Eigen::Vector3d, 4> expected{
      Eigen::Vector3d{0.1, 0.0, 0.5}, Eigen::Vector3d{0.0, 0.1, 0.5},
      Eigen::Vector3d{-0.1, 0.0, 0.5}, Eigen::Vector3d{0.0, -0.1, 0.5}};
  for (int k = 0; k < 4; ++k)
    EXPECT_LT((path->sample(k * quarter).position - expected[k]).norm(), 1e-12) << "quarter " << k;
  EXPECT_LT((path->sample(0.0).velocity - Eigen::Vector3d{0.0, speed, 0.0}).norm(), 1e-15);
}

TEST(PathRectangle, SamplesLieOnGeometry) {
  const TiltedRectangle rect;
  const auto path = rect.make();
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> time_of(0.0, 4.0 * path->length() / path->speed());
  for (int i = 0; i < 1000; ++i) {
    const double t = time_of(rng);
    EXPECT_LT(path->distance(path->sample(t).position), 1e-12) << "t = " << t;
  }
}

TEST(PathCircle, SamplesLieOnGeometry) {
  const TiltedCircle circle;
  const auto path = circle.make();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> time_of(0.0, 4.0 * circle.lap_time());
  for (int i = 0; i < 1000; ++i) {
    const double t = time_of(rng);
    const Eigen::Vector3d p = path->sample(t).position;
    EXPECT_LT(path->distance(p), 1e-12) << "t = " << t;
    // Independent of distance(): in the plane and at the radius.
    EXPECT_NEAR((p - circle.center).dot(circle.unit_normal()), 0.0, 1e-15) << "t = " << t;
    EXPECT_NEAR((p - circle.center).norm(), circle.radius, 1e-15) << "t = " << t;
  }
}

TEST(PathRectangle, DistanceOfOffsetPoints) {
  const TiltedRectangle rect;
  const auto path = rect.make();
  const Eigen::Vector3d u = rect.unit_u(), v = rect.unit_v(), w = u.cross(v);
  const Eigen::Vector3d first_side_middle = rect.corner + 0.5 * rect.size_u * u;
  // Out of the plane, and in the plane outwards (the first side is the -v edge).
  EXPECT_NEAR(path->distance(first_side_middle + 0.03 * w), 0.03, 1e-12);
  EXPECT_NEAR(path->distance(first_side_middle - 0.03 * v), 0.03, 1e-12);
  // Inwards: 0.03 from the first side, 0.05 from the opposite one, 0.075 from the short sides.
  EXPECT_NEAR(path->distance(first_side_middle + 0.03 * v), 0.03, 1e-12);
  // Rectangle center: nearest are the long sides, size_v / 2 away.
  EXPECT_NEAR(path->distance(rect.corner + 0.5 * rect.size_u * u + 0.5 * rect.size_v * v),
              0.5 * rect.size_v, 1e-12);
  // Beyond the first corner, diagonally and off the plane: the nearest point is the corner
  // itself, so the distance is |(3, 4, 12)| cm = 13 cm.
  EXPECT_NEAR(path->distance(rect.corner - 0.03 * u - 0.04 * v + 0.12 * w), 0.13, 1e-12);
  // Beyond the far corner along +u (past the end of the third side): nearest is that corner.
  const Eigen::Vector3d far_corner = rect.corner + rect.size_u * u + rect.size_v * v;
  EXPECT_NEAR(path->distance(far_corner + 0.02 * u + 0.01 * w), std::hypot(0.02, 0.01), 1e-12);
}

TEST(PathCircle, DistanceOfOffsetPoints) {
  const TiltedCircle circle;
  const auto path = circle.make();
  const Eigen::Vector3d n = circle.unit_normal();
  const double angle = 1.1;
  const Eigen::Vector3d radial = std::cos(angle) * circle.e1() + std::sin(angle) * circle.e2();
  const Eigen::Vector3d on_circle = circle.center + circle.radius * radial;
  EXPECT_NEAR(path->distance(on_circle + 0.02 * n), 0.02, 1e-12);       // out of plane
  EXPECT_NEAR(path->distance(on_circle + 0.02 * radial), 0.02, 1e-12);  // outwards
  EXPECT_NEAR(path->distance(on_circle - 0.02 * radial), 0.02, 1e-12);  // inwards
  EXPECT_NEAR(path->distance(on_circle + 0.03 * radial - 0.04 * n), 0.05, 1e-12);
  // On the axis every point of the circle is equally far.
  EXPECT_NEAR(path->distance(circle.center), circle.radius, 1e-12);
  EXPECT_NEAR(path->distance(circle.center + 0.12 * n), std::hypot(0.12, circle.radius), 1e-12);
}

// t + lap is rounded to ~eps * (t + lap) <= 3e-14 s for the times used, i.e. < 1e-15 m at 2 cm/s,
// so 1e-12 leaves room for the rounding of the positions themselves.
void expect_repeats_after_lap(const Path& path, double t) {
  const PathSample first = path.sample(t), next = path.sample(t + path.length() / path.speed());
  EXPECT_LT((first.position - next.position).norm(), 1e-12) << "t = " << t;
  EXPECT_LT((first.velocity - next.velocity).norm(), 1e-12) << "t = " << t;
  EXPECT_LT((first.acceleration - next.acceleration).norm(), 1e-12) << "t = " << t;
}

TEST(PathRectangle, RepeatsAfterOneLap) {
  const TiltedRectangle rect;
  const auto path = rect.make();
  std::mt19937 rng(19);
  std::uniform_int_distribution<int> side_of(0, 3), lap_of(0, 3);
  std::uniform_real_distribution<double> fraction_of(0.001, 0.999);  // velocity jumps at corners
  for (int i = 0; i < 200; ++i)
    expect_repeats_after_lap(*path, time_on_side(rect, side_of(rng), fraction_of(rng), lap_of(rng)));
}

TEST(PathCircle, RepeatsAfterOneLap) {
  const TiltedCircle circle;
  const auto path = circle.make();
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> time_of(0.0, 4.0 * circle.lap_time());
  for (int i = 0; i < 200; ++i) expect_repeats_after_lap(*path, time_of(rng));
}

TEST(Path, NegativeTimeGivesStartAtRest) {
  const AxisRectangle rect;
  const TiltedCircle circle;
  const Eigen::Vector3d circle_start = circle.center + circle.radius * circle.e1();
  for (double t : {-1e-9, -1.0, -1e6}) {
    const PathSample r = rect.make()->sample(t), c = circle.make()->sample(t);
    EXPECT_LT((r.position - rect.corner).norm(), 1e-15) << "t = " << t;
    EXPECT_LT((c.position - circle_start).norm(), 1e-15) << "t = " << t;
    for (const PathSample& s : {r, c}) {
      EXPECT_EQ(s.velocity, Eigen::Vector3d::Zero()) << "t = " << t;
      EXPECT_EQ(s.acceleration, Eigen::Vector3d::Zero()) << "t = " << t;
    }
  }
}

TEST(PathRectangle, RejectsInvalidArguments) {
  const Eigen::Vector3d c{0.4, 0.0, 0.3}, u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_invalid([&] { make_rectangle(c, Eigen::Vector3d::Zero(), v, 0.2, 0.1, 0.01); }, "u must");
  expect_invalid([&] { make_rectangle(c, u, Eigen::Vector3d::Zero(), 0.2, 0.1, 0.01); }, "v must");
  expect_invalid([&] { make_rectangle(c, u, -2.5 * u, 0.2, 0.1, 0.01); }, "parallel");
  expect_invalid([&] { make_rectangle(c, u, u + 1e-12 * v, 0.2, 0.1, 0.01); }, "parallel");
  expect_invalid([&] { make_rectangle(c, u, v, 0.0, 0.1, 0.01); }, "size_u");
  expect_invalid([&] { make_rectangle(c, u, v, 0.2, -0.1, 0.01); }, "size_v");
  expect_invalid([&] { make_rectangle(c, u, v, 0.2, 0.1, 0.0); }, "speed");
  expect_invalid([&] { make_rectangle(c, u, v, 0.2, 0.1, nan); }, "speed");
  expect_invalid([&] { make_rectangle({nan, 0.0, 0.0}, u, v, 0.2, 0.1, 0.01); }, "corner");
}

TEST(PathCircle, RejectsInvalidArguments) {
  const Eigen::Vector3d c{0.4, 0.0, 0.3}, n = Eigen::Vector3d::UnitZ(), e = Eigen::Vector3d::UnitX();
  const double inf = std::numeric_limits<double>::infinity();
  expect_invalid([&] { make_circle(c, Eigen::Vector3d::Zero(), e, 0.05, 0.02); }, "normal must");
  expect_invalid([&] { make_circle(c, n, -3.0 * n, 0.05, 0.02); }, "parallel");
  expect_invalid([&] { make_circle(c, n, Eigen::Vector3d::Zero(), 0.05, 0.02); }, "start_direction");
  expect_invalid([&] { make_circle(c, n, e, 0.0, 0.02); }, "radius");
  expect_invalid([&] { make_circle(c, n, e, inf, 0.02); }, "radius");
  expect_invalid([&] { make_circle(c, n, e, 0.05, -0.02); }, "speed");
}

TEST(SampleGeometry, RectanglePointsAreEvenlySpacedFromTheCorner) {
  const AxisRectangle rect;
  const auto path = rect.make();
  // 0.6 m in 12 steps of 5 cm: corners fall on points 0, 4, 6 and 10.
  const std::vector<Eigen::Vector3d> points = sample_geometry(*path, 12);
  ASSERT_EQ(points.size(), 12u);
  const std::array<int, 4> corner_points{0, 4, 6, 10};
  for (int k = 0; k < 4; ++k)
    EXPECT_LT((points[corner_points[k]] - rect.corners[k]).norm(), 1e-12) << "corner " << k;
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR((points[(i + 1) % points.size()] - points[i]).norm(), 0.05, 1e-12) << "point " << i;
    EXPECT_LT(path->distance(points[i]), 1e-12) << "point " << i;
  }
}

TEST(SampleGeometry, CirclePointsAreEvenlySpacedChords) {
  const TiltedCircle circle;
  const auto path = circle.make();
  const int count = 7;
  const std::vector<Eigen::Vector3d> points = sample_geometry(*path, count);
  ASSERT_EQ(points.size(), static_cast<size_t>(count));
  EXPECT_LT((points[0] - (circle.center + circle.radius * circle.e1())).norm(), 1e-15);
  const double chord = 2.0 * circle.radius * std::sin(kPi / count);
  for (int i = 0; i < count; ++i) {
    EXPECT_NEAR((points[(i + 1) % count] - points[i]).norm(), chord, 1e-12) << "point " << i;
    EXPECT_LT(path->distance(points[i]), 1e-12) << "point " << i;
  }
}

TEST(SampleGeometry, RejectsNonPositiveCount) {
  const auto path = TiltedCircle().make();
  expect_invalid([&] { sample_geometry(*path, 0); }, "points_per_lap");
  expect_invalid([&] { sample_geometry(*path, -3); }, "points_per_lap");
}

// ---- The registry of kinds and read_path ---------------------------------------------------

// A minimal [path] table of each registered kind and the same path from its factory. A kind added
// to the registry without an entry here fails ReadPath.BuildsEveryKindLikeItsFactory.
struct KindExample {
  std::string table;
  std::function<std::unique_ptr<Path>()> make;
};

// The trajectory example's CSV, written once into the temporary folder (an absolute path: a scene
// resolves it against its own folder, and an absolute one stays as it is).
struct TemporaryFile {
  std::filesystem::path path;
  ~TemporaryFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

std::string example_trajectory_csv() {
  static const TemporaryFile file = [] {
    const std::filesystem::path f = std::filesystem::temp_directory_path() /
                                    ("armsim_test_path_" + std::to_string(::getpid()) + "_trajectory.csv");
    std::ofstream(f) << "t,x,y,z\n0,0.4,0.0,0.1\n1.0,0.41,0.02,0.1\n2.5,0.43,0.03,0.11\n";
    return TemporaryFile{f};
  }();
  return file.path.string();
}

std::map<std::string, KindExample> kind_examples() {
  const AxisRectangle rect;
  const TiltedCircle circle;
  return {
      {"rectangle",
       {"kind = \"rectangle\"\nspeed_mps = 0.01\ncorner = [0.4, -0.1, 0.3]\nu = [0.0, 3.0, 0.0]\n"
        "v = [0.0, 0.5, 1.0]\nsize_u_m = 0.2\nsize_v_m = 0.1\n",
        [rect] { return rect.make(); }}},
      {"circle",
       {"kind = \"circle\"\nspeed_mps = 0.02\ncenter = [0.35, 0.1, 0.3]\nnormal = [1, 1, 1]\n"
        "start_direction = [1.0, 0.0, 0.0]\nradius_m = 0.05\n",
        [circle] { return circle.make(); }}},
      {"polyline",
       {"kind = \"polyline\"\nspeed_mps = 0.01\nwaypoints = [[0.4, 0.0, 0.1], [0.4, 0.1, 0.1], [0.4, 0.1, 0.2]]\n"
        "blend_radius_m = 0.02\n",
        [] {
          Eigen::MatrixX3d w(3, 3);
          w << 0.4, 0.0, 0.1, 0.4, 0.1, 0.1, 0.4, 0.1, 0.2;
          return make_polyline(w, false, 0.02, 0.01);
        }}},
      {"spline",
       {"kind = \"spline\"\nspeed_mps = 0.02\nclosed = true\n"
        "waypoints = [[0.4, 0.0, 0.1], [0.45, 0.05, 0.12], [0.4, 0.1, 0.1], [0.35, 0.05, 0.08]]\n",
        [] {
          Eigen::MatrixX3d w(4, 3);
          w << 0.4, 0.0, 0.1, 0.45, 0.05, 0.12, 0.4, 0.1, 0.1, 0.35, 0.05, 0.08;
          return make_spline(w, true, 0.02);
        }}},
      {"helix",
       {"kind = \"helix\"\nspeed_mps = 0.02\ncenter = [0.4, 0.0, 0.1]\naxis = [0, 0, 1]\n"
        "start_direction = [1, 0, 0]\nradius_m = 0.05\npitch_m = 0.02\nturns = 2.5\n",
        [] { return make_helix({0.4, 0.0, 0.1}, {0, 0, 1}, {1, 0, 0}, 0.05, 0.02, 2.5, 0.02); }}},
      {"lissajous",
       {"kind = \"lissajous\"\nspeed_mps = 0.02\ncenter = [0.4, 0.0, 0.1]\nu = [0, 1, 0]\nv = [0, 0, 1]\n"
        "amplitude_u_m = 0.06\namplitude_v_m = 0.03\nprofile = \"trapezoid\"\naccel_mps2 = 0.01\n",
        [] {
          return make_trapezoid(make_lissajous({0.4, 0.0, 0.1}, {0, 1, 0}, {0, 0, 1}, 0.06, 0.03, 1, 2, 0.0, 0.02),
                                0.01);
        }}},
      {"trajectory",
       {"kind = \"trajectory\"\nfile = \"" + example_trajectory_csv() + "\"\n",
        [] {
          Eigen::MatrixX3d p(3, 3);
          p << 0.4, 0.0, 0.1, 0.41, 0.02, 0.1, 0.43, 0.03, 0.11;
          return make_trajectory({0.0, 1.0, 2.5}, p);
        }}},
  };
}

// read_path on a table parsed from `text`, as the scene's [path] table of "t.toml".
std::unique_ptr<Path> read_path_text(const std::string& text) {
  const toml::table table = toml::parse(text);
  return read_path(TableReader(&table, "t.toml", "path"));
}

// The InputError message of read_path on `text` ("" if it succeeds or throws something else).
std::string read_path_failure(const std::string& text) {
  try {
    read_path_text(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> registered_names() {
  std::vector<std::string> names;
  for (const PathKind& k : path_kinds()) names.push_back(k.name);
  return names;
}

TEST(PathRegistry, EveryKindHasAUniqueNameASummaryAndAReader) {
  ASSERT_FALSE(path_kinds().empty());
  std::set<std::string> seen;
  for (const PathKind& k : path_kinds()) {
    EXPECT_FALSE(k.name.empty());
    EXPECT_TRUE(seen.insert(k.name).second) << "kind '" << k.name << "' is registered twice";
    EXPECT_FALSE(k.summary.empty()) << "kind '" << k.name << "' has no summary";
    EXPECT_TRUE(static_cast<bool>(k.read)) << "kind '" << k.name << "' has no reader";
  }
}

TEST(ReadPath, BuildsEveryKindLikeItsFactory) {
  const std::map<std::string, KindExample> examples = kind_examples();
  for (const PathKind& k : path_kinds()) {
    const auto example = examples.find(k.name);
    ASSERT_NE(example, examples.end()) << "no example table for kind '" << k.name << "' in this test";
    const std::unique_ptr<Path> read = read_path_text(example->second.table);
    const std::unique_ptr<Path> made = example->second.make();
    EXPECT_EQ(read->kind(), k.name);
    EXPECT_EQ(read->length(), made->length()) << k.name;
    EXPECT_EQ(read->speed(), made->speed()) << k.name;
    // Bit for bit: the same factory on the same numbers. Times before the start, on the first lap
    // and many laps on.
    for (double t : {-1.0, 0.0, 3.7, 12.5, 20.0, 41.25, 59.999, 1234.5}) {
      const PathSample a = read->sample(t), b = made->sample(t);
      EXPECT_EQ(a.position, b.position) << k.name << " at t = " << t;
      EXPECT_EQ(a.velocity, b.velocity) << k.name << " at t = " << t;
      EXPECT_EQ(a.acceleration, b.acceleration) << k.name << " at t = " << t;
    }
    const Eigen::Vector3d p{0.3, 0.05, 0.2};
    EXPECT_EQ(read->distance(p), made->distance(p)) << k.name;
  }
}

TEST(ReadPath, UnknownKindListsTheRegisteredNames) {
  const std::string why = read_path_failure("kind = \"triangle\"\nspeed_mps = 0.01\n");
  EXPECT_NE(why.find("t.toml: field 'path.kind'"), std::string::npos) << why;
  EXPECT_NE(why.find("unknown path kind 'triangle' (known: " + join_names(registered_names()) + ")"), std::string::npos)
      << why;
  // Today's message, which scenes' users and tests/bad_inputs see.
  EXPECT_NE(why.find("(known: rectangle, circle, polyline, spline, helix, lissajous, trajectory)"), std::string::npos)
      << why;
}

TEST(ReadPath, UnknownKeyIsRefusedNamingIt) {
  // A circle's key in a rectangle, and a misspelt one in a circle.
  const std::string rectangle = kind_examples().at("rectangle").table;
  const std::string why = read_path_failure(rectangle + "radius_m = 0.05\n");
  EXPECT_NE(why.find("field 'path.radius_m'"), std::string::npos) << why;
  EXPECT_NE(why.find("unknown key"), std::string::npos) << why;
  const std::string circle = kind_examples().at("circle").table;
  const std::string typo = read_path_failure(circle + "raduis_m = 0.05\n");
  EXPECT_NE(typo.find("field 'path.raduis_m'"), std::string::npos) << typo;
}

TEST(ReadPath, ReadsTheSpeedAndTheKindsKeys) {
  // speed_mps in (0, 1] for every kind; then the kind's own keys, each required.
  std::string fast = kind_examples().at("rectangle").table;
  fast.replace(fast.find("speed_mps = 0.01"), 16, "speed_mps = 1.5");
  EXPECT_NE(read_path_failure(fast).find("field 'path.speed_mps'"), std::string::npos);
  std::string no_radius = kind_examples().at("circle").table;
  no_radius.erase(no_radius.find("radius_m = 0.05\n"), 16);
  const std::string why = read_path_failure(no_radius);
  EXPECT_NE(why.find("field 'path.radius_m': missing"), std::string::npos) << why;
}

TEST(ReadPath, AFactorysGeometryErrorNamesTheField) {
  // v parallel to u: the factory's std::invalid_argument becomes an InputError on field v.
  std::string text = kind_examples().at("rectangle").table;
  text.replace(text.find("v = [0.0, 0.5, 1.0]"), 19, "v = [0.0, 2.0, 0.0]");
  const std::string why = read_path_failure(text);
  EXPECT_NE(why.find("field 'path.v': v must be finite, non-zero and not parallel to u"), std::string::npos) << why;
  // A size beyond the range is named before the factory sees it.
  std::string huge = kind_examples().at("circle").table;
  huge.replace(huge.find("radius_m = 0.05"), 15, "radius_m = 1e300");
  EXPECT_NE(read_path_failure(huge).find("field 'path.radius_m'"), std::string::npos);
}

TEST(JoinNames, SeparatesWithCommas) {
  EXPECT_EQ(join_names({}), "");
  EXPECT_EQ(join_names({"a"}), "a");
  EXPECT_EQ(join_names({"rectangle", "circle", "x"}), "rectangle, circle, x");
}

}  // namespace
}  // namespace armsim
