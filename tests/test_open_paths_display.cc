// Display of the new path kinds: the path drawn in videos does not close an open path, and the
// figures' corner windows use the reference's cruise speed, not its speed at the first row (0
// when a trapezoid profile starts from rest).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <armsim/render/decor.h>
#include <armsim/report/plots.h>
#include <armsim/sim/simulation.h>
#include <armsim/task/path.h>

namespace armsim {
namespace {

// The number of points path_geoms samples (decor.cc): one per 2 mm, 64 to 600.
int sampled_points(const Path& path) { return std::clamp(static_cast<int>(path.length() / 0.002), 64, 600); }

// The longest drawn segment (mjv_makeConnector scales a line's length into size[2]).
double longest_segment(const std::vector<mjvGeom>& geoms) {
  double longest = 0;
  for (const mjvGeom& g : geoms) longest = std::max(longest, static_cast<double>(g.size[2]));
  return longest;
}

TEST(OpenPathDisplay, OpenHelixIsNotClosedBackToItsStart) {
  // 2 turns of radius 4 cm rising 3 cm each: the end is 6 cm above the start.
  const std::unique_ptr<Path> helix = make_helix(Eigen::Vector3d(0.4, 0, 0.1), Eigen::Vector3d::UnitZ(),
                                                 Eigen::Vector3d::UnitX(), 0.04, 0.03, 2, 0.02);
  ASSERT_FALSE(helix->closed());
  const std::vector<mjvGeom> geoms = path_geoms(*helix);
  EXPECT_EQ(static_cast<int>(geoms.size()), sampled_points(*helix) - 1);
  // About 2 mm each: no 6 cm segment from the end back down to the start.
  EXPECT_LT(longest_segment(geoms), 0.005);
}

TEST(OpenPathDisplay, TrapezoidOpenPolylineIsNotClosed) {
  Eigen::MatrixX3d w(3, 3);
  w << 0.4, 0, 0.1, 0.45, 0, 0.1, 0.45, 0.05, 0.1;
  const std::unique_ptr<Path> line = make_trapezoid(make_polyline(w, false, 0, 0.01), 0.05);
  ASSERT_FALSE(line->closed());
  const std::vector<mjvGeom> geoms = path_geoms(*line);
  EXPECT_EQ(static_cast<int>(geoms.size()), sampled_points(*line) - 1);
  EXPECT_LT(longest_segment(geoms), 0.005);  // no 7 cm chord from the end back to the start
}

TEST(OpenPathDisplay, ClosedCircleStillJoinsItsEnds) {
  const std::unique_ptr<Path> circle = make_circle(Eigen::Vector3d(0.4, 0, 0.1), Eigen::Vector3d::UnitZ(),
                                                   Eigen::Vector3d::UnitX(), 0.05, 0.02);
  ASSERT_TRUE(circle->closed());
  const std::vector<mjvGeom> geoms = path_geoms(*circle);
  EXPECT_EQ(static_cast<int>(geoms.size()), sampled_points(*circle));
  EXPECT_LT(longest_segment(geoms), 0.01);
}

// The reference columns of a time series sampled from `path` every `dt` for `rows` rows.
TimeSeries reference_series(const Path& path, double dt, int rows) {
  TimeSeries s;
  s.columns = {"t", "ref_x", "ref_y", "ref_z", "ref_vx", "ref_vy", "ref_vz"};
  for (int k = 0; k < rows; ++k) {
    const PathSample p = path.sample(k * dt);
    s.values.insert(s.values.end(), {k * dt, p.position.x(), p.position.y(), p.position.z(), p.velocity.x(),
                                     p.velocity.y(), p.velocity.z()});
  }
  return s;
}

std::unique_ptr<Path> rectangle(double speed) {
  return make_rectangle(Eigen::Vector3d(0.42, -0.05, 0.1), Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(),
                        0.1, 0.06, speed);
}

TEST(OpenPathDisplay, PlotReferenceSpeedIsTheCruiseSpeedOfATrapezoidStart) {
  const std::unique_ptr<Path> path = make_trapezoid(rectangle(0.01), 0.02);  // 0.5 s to cruise
  const TimeSeries s = reference_series(*path, 0.01, 2000);
  EXPECT_EQ(Eigen::Vector3d(s.at(0, 4), s.at(0, 5), s.at(0, 6)).norm(), 0.0);  // at rest at row 0
  EXPECT_NEAR(reference_speed(s), 0.01, 1e-12);
}

TEST(OpenPathDisplay, PlotReferenceSpeedOfAConstantSpeedPathIsRowZeros) {
  // What the paper's figures used: the speed at row 0, the same number bit for bit.
  const std::unique_ptr<Path> path = rectangle(0.01);
  const TimeSeries s = reference_series(*path, 0.01, 2000);
  EXPECT_EQ(reference_speed(s), Eigen::Vector3d(s.at(0, 4), s.at(0, 5), s.at(0, 6)).norm());
  EXPECT_EQ(reference_speed(TimeSeries{}), 0.0);
}

}  // namespace
}  // namespace armsim
