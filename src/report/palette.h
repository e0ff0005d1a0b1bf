// The controllers' colours, in order, in every picture: the figures' line types and the videos'
// overlaid arms, traces and plot lines: Okabe-Ito's seven colours with Tol's wine and indigo,
// told apart by readers with the common colour-vision deficiencies, so that each of a league's
// nine controllers (the constant aside) gets its own.
#pragma once

#include <string>

namespace armsim {

// The name goes into the videos' text overlay, which MuJoCo draws in one colour only.
struct NamedColour {
  const char* name;
  float rgba[4];
};
constexpr int kControllerColours = 9;
const NamedColour& controller_colour(int i);  // i >= 0; repeats after kControllerColours
// "#0072B2": the colour as gnuplot and HTML name it.
std::string hex_colour(const NamedColour& colour);

}  // namespace armsim
