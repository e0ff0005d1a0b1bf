// Path kind "lissajous": sine motions along two in-plane axes at frequencies a:b (1:2 with phase 0
// is the figure-8), closed, at constant speed along its arc length.
#include <cmath>
#include <numeric>
#include <string>

#include <armsim/task/arc_length.h>
#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;

constexpr int kMaxFrequency = 20;
// Table intervals and distance chords per unit of the higher frequency (per lobe).
constexpr int kTableNodesPerLobe = 128, kDistanceChordsPerLobe = 1024;

}  // namespace

std::unique_ptr<Path> make_lissajous(const Eigen::Vector3d& center, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                     double amplitude_u, double amplitude_v, int frequency_u, int frequency_v,
                                     double phase, double speed) {
  require(center.allFinite(), "make_lissajous: center must be finite");
  const Eigen::Vector3d e1 = unit_or_throw(u, "make_lissajous: u must be finite and non-zero");
  const Eigen::Vector3d e2 = orthogonal_unit_or_throw(v, e1, "make_lissajous: v must be finite, non-zero and not parallel to u");
  require_positive(amplitude_u, "make_lissajous: amplitude_u must be a finite value > 0");
  require_positive(amplitude_v, "make_lissajous: amplitude_v must be a finite value > 0");
  require(frequency_u >= 1 && frequency_u <= kMaxFrequency, "make_lissajous: frequency_u must be an integer in [1, 20]");
  require(frequency_v >= 1 && frequency_v <= kMaxFrequency, "make_lissajous: frequency_v must be an integer in [1, 20]");
  // A common factor would run the same curve several times per 2 pi.
  require(std::gcd(frequency_u, frequency_v) == 1, "make_lissajous: frequency_v must be coprime with frequency_u");
  require(std::isfinite(phase), "make_lissajous: phase must be finite");
  const double a = frequency_u, b = frequency_v;
  const auto curve = [=](double th) -> CurvePoint {
    const double su = std::sin(a * th + phase), cu = std::cos(a * th + phase), sv = std::sin(b * th), cv = std::cos(b * th);
    return {center + amplitude_u * su * e1 + amplitude_v * sv * e2, amplitude_u * a * cu * e1 + amplitude_v * b * cv * e2,
            -amplitude_u * a * a * su * e1 - amplitude_v * b * b * sv * e2};
  };
  const int lobes = std::max(frequency_u, frequency_v);
  return make_arc_length_path("lissajous", curve, uniform_nodes(2.0 * kPi, kTableNodesPerLobe * lobes),
                              uniform_nodes(2.0 * kPi, kDistanceChordsPerLobe * lobes), true, speed,
                              "make_lissajous: phase_deg must not make the curve stop (it retraces itself, e.g. 1:1 "
                              "at phase 0 is a segment)");
}

// [path] keys: center, u, v (3 numbers each), amplitude_u_m, amplitude_v_m (m, in (0, 5]),
// frequency_u (default 1), frequency_v (default 2; integers in [1, 20], coprime), phase_deg
// (deg, in [-360, 360], default 0).
std::unique_ptr<Path> read_lissajous(const TableReader& r, double speed) {
  return make_lissajous(r.vector("center", 3), r.vector("u", 3), r.vector("v", 3),
                        r.number("amplitude_u_m", Range::positive(kMaxPathSizeM)),
                        r.number("amplitude_v_m", Range::positive(kMaxPathSizeM)),
                        static_cast<int>(r.integer("frequency_u", 1, 1, kMaxFrequency)),
                        static_cast<int>(r.integer("frequency_v", 2, 1, kMaxFrequency)),
                        r.number("phase_deg", 0.0, Range::between(-360.0, 360.0)) * kPi / 180.0, speed);
}

}  // namespace armsim
