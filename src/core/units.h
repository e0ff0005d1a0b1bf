// Units and sample counts shared by every layer: one degree, and sample periods as whole numbers
// of physics steps.
#pragma once

#include <cmath>
#include <string>

namespace armsim {

constexpr double kPi = M_PI;
constexpr double kDegree = kPi / 180;  // one degree in radians: scenes are in degrees, the code in radians
inline double to_degrees(double radians) { return radians * 180 / kPi; }

// Physics steps in `interval` seconds: it must be a positive multiple of the timestep `dt`, else
// an InputError "WHAT: ... is not a positive multiple of the physics timestep" (what names the
// file and field), followed by `fix` when given (what to change).
long steps_per(double interval, double dt, const std::string& what, const std::string& fix = "");

}  // namespace armsim
