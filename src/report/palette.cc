#include <armsim/report/palette.h>

#include <fmt/format.h>

#include <cmath>

namespace armsim {
namespace {
constexpr NamedColour kColours[kControllerColours] = {
    {"blue", {0.0f, 0.447f, 0.698f, 1.0f}},            // #0072B2
    {"orange", {0.902f, 0.624f, 0.0f, 1.0f}},          // #E69F00
    {"bluish green", {0.0f, 0.620f, 0.451f, 1.0f}},    // #009E73
    {"reddish purple", {0.8f, 0.475f, 0.655f, 1.0f}},  // #CC79A7
    {"vermillion", {0.835f, 0.369f, 0.0f, 1.0f}},      // #D55E00
    {"sky blue", {0.337f, 0.706f, 0.914f, 1.0f}},      // #56B4E9
    {"wine", {0.533f, 0.133f, 0.333f, 1.0f}},          // #882255 (Tol's muted; Okabe-Ito's eighth is black, lost in shade)
    {"indigo", {0.2f, 0.133f, 0.533f, 1.0f}},          // #332288 (Tol's muted)
    {"yellow", {0.941f, 0.894f, 0.259f, 1.0f}},        // #F0E442 (last: the faintest on white)
};
}  // namespace

// Beyond the nine, colours repeat (the figures tell those apart by their dash pattern).
const NamedColour& controller_colour(int i) { return kColours[((i % kControllerColours) + kControllerColours) % kControllerColours]; }

std::string hex_colour(const NamedColour& c) {
  auto byte = [](float v) { return static_cast<int>(std::lround(255 * v)); };
  return fmt::format("#{:02X}{:02X}{:02X}", byte(c.rgba[0]), byte(c.rgba[1]), byte(c.rgba[2]));
}

}  // namespace armsim
