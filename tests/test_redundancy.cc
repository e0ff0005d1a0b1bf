// Redundant arms (issue 26 part 5): the posture weights come from the arm (its inertia at rest and
// its joint ranges, against MuJoCo's own mass matrix), the paper arm keeps no posture term, and on
// the PUMA and on a 6-joint test arm whose last joint does not move the hand the joints the task
// does not fix stay within a few degrees of the rest posture, under nmpc and under pid (IK).
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/model.h>
#include <armsim/config/config.h>
#include <armsim/controllers/nmpc/nmpc.h>

#include "support.h"

namespace armsim {
namespace {

constexpr double kDegree = M_PI / 180;

TEST(Redundancy, PostureWeightsAreTheArmsInertiaOverItsRanges) {
  const ModelPtr m = load_arm_model(test::source_path("tests/data/arm6.xml"));
  const Eigen::VectorXd rest = (Eigen::VectorXd(6) << 0, 60, -80, 0, 0, 0).finished() * kDegree;
  const Eigen::VectorXd w = posture_weights(m.get(), rest);
  // MuJoCo's own mass matrix at rest (mj_forward, then mj_fullM), and the ranges as the file states them.
  const DataPtr d = make_data(m.get());
  for (int i = 0; i < 6; ++i) d->qpos[i] = rest[i];
  mj_forward(m.get(), d.get());
  std::vector<double> M(36);
  mj_fullM(m.get(), M.data(), d->qM);
  double mean = 0;
  for (int i = 0; i < 6; ++i) mean += M[7 * i] / 6;
  const double half_ranges[] = {2.967, 0.5 * (3.1416 + 0.5236), 2.7925, 2.967, 2.967, 6.1087};
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(w[i], M[7 * i] / mean / (half_ranges[i] * half_ranges[i]), 1e-12 * w[i]) << "joint " << i + 1;
  EXPECT_THROW(posture_weights(m.get(), Eigen::VectorXd::Zero(5)), std::invalid_argument);
}

TEST(Redundancy, PaperArmHasNoPostureTerm) {
  const TableReader none(nullptr, "t.toml", "controllers.nmpc");
  EXPECT_EQ(read_nmpc_settings(none, 3).posture_weight, 0.0);
  EXPECT_EQ(read_nmpc_settings(none, 6).posture_weight, kRedundantPostureScale);
}

// Largest |q_i - rest_i| (deg) per joint over a run's timeseries.csv.
std::vector<double> largest_posture_error_deg(const std::string& csv_file, const std::vector<double>& rest_deg) {
  std::istringstream in(test::read_file(csv_file));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  std::vector<int> column;
  for (size_t i = 0; i < rest_deg.size(); ++i)
    column.push_back(static_cast<int>(std::find(header.begin(), header.end(), fmt::format("q{}", i + 1)) - header.begin()));
  std::vector<double> worst(rest_deg.size(), 0.0);
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    for (std::stringstream c(line); std::getline(c, line, ',');) cells.push_back(line);
    for (size_t i = 0; i < rest_deg.size(); ++i)
      worst[i] = std::max(worst[i], std::abs(std::stod(cells.at(column[i])) / kDegree - rest_deg[i]));
    ++rows;
  }
  EXPECT_GT(rows, 1000) << csv_file;
  return worst;
}

void expect_near_rest(const std::string& scene, const std::string& controller, const std::vector<double>& rest_deg,
                      const std::vector<int>& free_joints, double limit_deg, const std::string& dir) {
  const std::string out = dir + "/" + controller;
  const test::CommandResult r = test::run_armsim(fmt::format("run {} -c {} -q --out {}", scene, controller, out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<double> worst = largest_posture_error_deg(out + "/timeseries.csv", rest_deg);
  for (const int j : free_joints)
    EXPECT_LT(worst[j - 1], limit_deg) << scene << " / " << controller << ": joint " << j << " strays "
                                       << worst[j - 1] << " deg from rest";
}

// The 6-joint test arm: wrist_3 turns about the hand's own axis (it cannot move the hand); the
// other wrist joints need less than a degree of motion on this path (armsim check).
TEST(Redundancy, SixJointArmKeepsItsWristAtRest) {
  const std::string dir = test::temp_dir("arm6");
  for (const char* f : {"arm6.xml", "arm6_circle.toml"})
    std::filesystem::copy_file(test::source_path(std::string("tests/data/") + f), dir + "/" + f);
  const std::string scene = dir + "/arm6_circle.toml";
  const test::CommandResult train = test::run_armsim(fmt::format("train {} --out {}/arm6.neural.json -q", scene, dir));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const std::vector<double> rest = {0, 60, -80, 0, 0, 0};
  expect_near_rest(scene, "nmpc", rest, {4, 5, 6}, 3.0, dir);
  expect_near_rest(scene, "pid", rest, {4, 5, 6}, 3.0, dir);
}

// The PUMA on its circle: the three wrist joints stay near the scene's rest posture.
TEST(Redundancy, PumaKeepsItsWristNearRest) {
  const std::string dir = test::temp_dir("puma");
  const std::vector<double> rest = {0, 30, -165, 0, 45, 0};
  expect_near_rest("puma_circle", "nmpc", rest, {4, 5, 6}, 5.0, dir);
  expect_near_rest("puma_circle", "pid", rest, {4, 5, 6}, 5.0, dir);
}

}  // namespace
}  // namespace armsim
