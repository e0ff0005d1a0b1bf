#include <armsim/training/excitation.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armsim {
namespace {

TEST(Gauss2mf, LeftTailPlateauRightTail) {
  // [sig1 c1 sig2 c2] = [2 5 1 7]: plateau of 1 on [5, 7].
  // x = 3: left = exp(-(3-5)^2 / (2*2^2)) = exp(-0.5) = 0.6065306597, right = 1.
  EXPECT_NEAR(gauss2mf(3, 2, 5, 1, 7), 0.6065306597126334, 1e-15);
  EXPECT_DOUBLE_EQ(gauss2mf(6, 2, 5, 1, 7), 1.0);  // inside the plateau
  EXPECT_DOUBLE_EQ(gauss2mf(5, 2, 5, 1, 7), 1.0);  // at c1: exp(0) = 1
  EXPECT_DOUBLE_EQ(gauss2mf(7, 2, 5, 1, 7), 1.0);  // at c2
  // x = 8: left = 1, right = exp(-(8-7)^2 / (2*1^2)) = exp(-0.5).
  EXPECT_NEAR(gauss2mf(8, 2, 5, 1, 7), 0.6065306597126334, 1e-15);
  // Negative sigma: only its square matters.
  EXPECT_DOUBLE_EQ(gauss2mf(3, -2, 5, 1, 7), gauss2mf(3, 2, 5, 1, 7));
}

TEST(Gauss2mf, OverlappingSidesPeakBelowOne) {
  // [1 6 2 3]: c1 > c2, so on [3, 6] both sides act.
  // x = 4: left = exp(-(4-6)^2/2) = exp(-2) = 0.1353352832, right = exp(-(4-3)^2/8) = exp(-0.125)
  //        = 0.8824969026; product = 0.1194329683.
  EXPECT_NEAR(gauss2mf(4, 1, 6, 2, 3), 0.11943296826671963, 1e-15);
  // x = 2 < c2: right = 1, left = exp(-(2-6)^2/2) = exp(-8) = 3.354626279e-4.
  EXPECT_NEAR(gauss2mf(2, 1, 6, 2, 3), 3.3546262790251185e-4, 1e-18);
  // x = 7 > c1: left = 1, right = exp(-(7-3)^2/8) = exp(-2).
  EXPECT_NEAR(gauss2mf(7, 1, 6, 2, 3), 0.1353352832366127, 1e-15);
  // The paper's f(t, [30 90 30 80]) at its midpoint t = 85: exp(-25/1800)^2 = exp(-1/36) = 0.9726.
  EXPECT_NEAR(gauss2mf(85, 30, 90, 30, 80), 0.9726044771163485, 1e-15);
}

TEST(Gauss2mf, ZeroSigmaThrows) {
  EXPECT_THROW(gauss2mf(1, 0, 5, 1, 7), std::invalid_argument);
  EXPECT_THROW(gauss2mf(1, 1, 5, 0, 7), std::invalid_argument);
}

// Eq. (13) written out once more, independently of the library (own gauss2mf, no shared terms).
Eigen::Vector3d reference_eq13(double t) {
  const auto f = [t](double s1, double c1, double s2, double c2) {
    const double l = t <= c1 ? std::exp(-std::pow(t - c1, 2) / (2 * s1 * s1)) : 1.0;
    const double r = t >= c2 ? std::exp(-std::pow(t - c2, 2) / (2 * s2 * s2)) : 1.0;
    return l * r;
  };
  using std::cos, std::exp, std::sin;
  const double u1 = 16 * exp(-std::pow(t - 30, 2) / 150) * cos(0.6 * t) +
                    10 * f(30, 90, 30, 120) * sin(0.09 * t) +
                    3 * f(30, 160, 20, 200) * (sin(1.5 * t) + 0.08) - 2.5 * f(10, 180, 10, 210) +
                    14 * exp(0.03 * t - 9) * (sin(0.3 * t) + 1.5 * sin(t) + sin(3 * t) + 0.8);
  const double u2 = 15 * exp(-std::pow(t - 20, 2) / 160) * (sin(t) + 0.6) +
                    8.5 * f(30, 90, 30, 80) * (sin(0.8 * t) + 0.05) + f(10, 160, 10, 190) +
                    5 * f(30, 130, 20, 170) * (sin(0.5 * t) + 1.5 * sin(t) + sin(3 * t) + 0.6) +
                    12 * exp(0.01 * t - 3) * (sin(0.1 * t) + 0.2);
  const double u3 = 6 * exp(-std::pow(t - 15, 2) / 145) * (sin(0.5 * t) + 1.5 * sin(t) + sin(3 * t) + 0.49) +
                    2 * f(10, 60, 20, 120) * (sin(0.5 * t) - 0.35) +
                    3 * f(20, 130, 20, 160) * (sin(0.4 * t) + 0.8) +
                    11 * exp(0.05 * t - 15) * (cos(0.5 * t) + 0.4) +
                    3.5 * f(10, 190, 10, 220) * (sin(t) - 0.3);
  return {u1, u2, u3};
}

TEST(PaperExcitation, MatchesEquation13) {
  // Values computed with a separate Python transcription of eq. (13) (math module, double).
  struct Row { double t, u1, u2, u3; };
  const Row rows[] = {
      {0.0, 0.0410423844331078, 0.863226220268405, 0.62293879417886},
      {12.5, 1.04054557326397, 6.26154346039922, 0.916850412743859},
      {30.0, 11.1463487145984, -3.81178739228678, 0.70872502105252},
      {85.0, 9.80394351260078, -7.50792418766663, -2.37483430011206},
      {100.0, 3.79584382384312, -11.2945173680508, 0.280806355264617},
      {175.0, -4.98469528772896, -8.37583539395689, 2.3039997279469},
      {205.0, -4.96623060146354, 5.62710774808464, -3.28513921281028},
      {220.0, -0.0961543384182584, 1.25066551049542, -0.833452072084305},
  };
  for (const Row& r : rows) {
    const Eigen::Vector3d u = paper_excitation_voltage(r.t);
    EXPECT_NEAR(u(0), r.u1, 1e-12) << "t = " << r.t;
    EXPECT_NEAR(u(1), r.u2, 1e-12) << "t = " << r.t;
    EXPECT_NEAR(u(2), r.u3, 1e-12) << "t = " << r.t;
  }
  // Unclipped, u2(145.2) = 13.80 V: the 12 V limit applies.
  EXPECT_DOUBLE_EQ(paper_excitation_voltage(145.2)(1), 12.0);
  EXPECT_NEAR(paper_excitation_voltage(145.2, 20.0)(1), 13.8003141332028, 1e-12);
}

TEST(PaperExcitation, ClippedAndEqualToReferenceOver0To220s) {
  bool clipped_somewhere = false;
  for (int k = 0; k <= 22000; ++k) {
    const double t = 0.01 * k;
    const Eigen::Vector3d u = paper_excitation_voltage(t);
    const Eigen::Vector3d ref = reference_eq13(t);
    for (int j = 0; j < 3; ++j) {
      ASSERT_LE(std::abs(u(j)), 12.0) << "t = " << t << " joint " << j;
      ASSERT_NEAR(u(j), std::clamp(ref(j), -12.0, 12.0), 1e-12) << "t = " << t;
      clipped_somewhere |= std::abs(ref(j)) > 12.0;
    }
  }
  EXPECT_TRUE(clipped_somewhere);
  // The clip limit is a parameter.
  for (int k = 0; k <= 2200; ++k)
    EXPECT_LE(paper_excitation_voltage(0.1 * k, 5.0).cwiseAbs().maxCoeff(), 5.0);
}

}  // namespace
}  // namespace armsim
