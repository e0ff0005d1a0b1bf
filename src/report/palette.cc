#include <armsim/report/palette.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace armsim {
namespace {
constexpr NamedColour kColours[kControllerColours] = {
    {"blue", {0.0f, 0.447f, 0.698f, 1.0f}},            // #0072B2
    {"orange", {0.902f, 0.624f, 0.0f, 1.0f}},          // #E69F00
    {"bluish green", {0.0f, 0.620f, 0.451f, 1.0f}},    // #009E73
    {"reddish purple", {0.8f, 0.475f, 0.655f, 1.0f}},  // #CC79A7
    {"vermillion", {0.835f, 0.369f, 0.0f, 1.0f}},      // #D55E00
};
}  // namespace

const NamedColour& controller_colour(int i) { return kColours[std::clamp(i, 0, kControllerColours - 1)]; }

std::string hex_colour(const NamedColour& c) {
  auto byte = [](float v) { return static_cast<int>(std::lround(255 * v)); };
  return fmt::format("#{:02X}{:02X}{:02X}", byte(c.rgba[0]), byte(c.rgba[1]), byte(c.rgba[2]));
}

}  // namespace armsim
