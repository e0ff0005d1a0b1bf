#include <armsim/training/excitation.h>

#include <cmath>
#include <stdexcept>

namespace armsim {

double gauss2mf(double x, double sig1, double c1, double sig2, double c2) {
  if (sig1 == 0.0 || sig2 == 0.0) throw std::invalid_argument("gauss2mf: sigma must be non-zero");
  const double left = x <= c1 ? std::exp(-(x - c1) * (x - c1) / (2.0 * sig1 * sig1)) : 1.0;
  const double right = x >= c2 ? std::exp(-(x - c2) * (x - c2) / (2.0 * sig2 * sig2)) : 1.0;
  return left * right;
}

Eigen::Vector3d paper_excitation_voltage(double t, double clip) {
  using std::cos;
  using std::exp;
  using std::sin;
  // f(t, [s1 c1 s2 c2]) of eq. (13).
  const auto f = [t](double s1, double c1, double s2, double c2) {
    return gauss2mf(t, s1, c1, s2, c2);
  };
  // The same three-sine "chirp" appears with different offsets in several terms.
  const double wobble = sin(0.5 * t) + 1.5 * sin(t) + sin(3.0 * t);

  const double u1 = 16.0 * exp(-(t - 30.0) * (t - 30.0) / 150.0) * cos(0.6 * t) +
                    10.0 * f(30, 90, 30, 120) * sin(0.09 * t) +
                    3.0 * f(30, 160, 20, 200) * (sin(1.5 * t) + 0.08) -
                    2.5 * f(10, 180, 10, 210) +
                    14.0 * exp(0.03 * t - 9.0) * (sin(0.3 * t) + 1.5 * sin(t) + sin(3.0 * t) + 0.8);

  const double u2 = 15.0 * exp(-(t - 20.0) * (t - 20.0) / 160.0) * (sin(t) + 0.6) +
                    8.5 * f(30, 90, 30, 80) * (sin(0.8 * t) + 0.05) +
                    f(10, 160, 10, 190) +
                    5.0 * f(30, 130, 20, 170) * (wobble + 0.6) +
                    12.0 * exp(0.01 * t - 3.0) * (sin(0.1 * t) + 0.2);

  const double u3 = 6.0 * exp(-(t - 15.0) * (t - 15.0) / 145.0) * (wobble + 0.49) +
                    2.0 * f(10, 60, 20, 120) * (sin(0.5 * t) - 0.35) +
                    3.0 * f(20, 130, 20, 160) * (sin(0.4 * t) + 0.8) +
                    11.0 * exp(0.05 * t - 15.0) * (cos(0.5 * t) + 0.4) +
                    3.5 * f(10, 190, 10, 220) * (sin(t) - 0.3);

  return Eigen::Vector3d(u1, u2, u3).cwiseMax(-clip).cwiseMin(clip);
}

}  // namespace armsim
