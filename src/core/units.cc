#include <armsim/core/units.h>

#include <fmt/format.h>

#include <armsim/core/errors.h>

namespace armsim {

long steps_per(double interval, double dt, const std::string& what, const std::string& fix) {
  const double ratio = interval / dt;
  const long n = std::lround(ratio);
  if (n < 1 || std::abs(ratio - n) > 1e-6)
    throw InputError(fmt::format("{}: {} s is not a positive multiple of the physics timestep ({} s){}{}",
                                 what, interval, dt, fix.empty() ? "" : "; ", fix));
  return n;
}

}  // namespace armsim
