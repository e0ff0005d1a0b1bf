// The list of path kinds. Adding one: write src/task/KIND.cc (the class, its factory and its
// reader of the [path] keys, see PathKind in path.h), declare its reader here, add one line below.
#include <armsim/task/path.h>

namespace armsim {

std::unique_ptr<Path> read_rectangle(const TableReader& r, double speed);  // rectangle.cc
std::unique_ptr<Path> read_circle(const TableReader& r, double speed);     // circle.cc
std::unique_ptr<Path> read_polyline(const TableReader& r, double speed);   // polyline.cc
std::unique_ptr<Path> read_spline(const TableReader& r, double speed);     // spline.cc
std::unique_ptr<Path> read_helix(const TableReader& r, double speed);      // helix.cc
std::unique_ptr<Path> read_lissajous(const TableReader& r, double speed);  // lissajous.cc
std::unique_ptr<Path> read_trajectory(const TableReader& r, double speed); // trajectory.cc

const std::vector<PathKind>& path_kinds() {
  static const std::vector<PathKind> kinds = {
      {"rectangle", "corner -> +u -> +v -> -u -> -v, sides size_u_m and size_v_m (v orthogonalised)", read_rectangle},
      {"circle", "center, plane normal, start_direction, radius_m: counter-clockwise about the normal", read_circle},
      {"polyline", "waypoints (open or closed), corners rounded by blend_radius_m", read_polyline},
      {"spline", "C2 cubic spline through waypoints (natural open, periodic closed), by arc length", read_spline},
      {"helix", "center, axis, start_direction, radius_m, pitch_m per turn, turns", read_helix},
      {"lissajous", "center, u, v, amplitudes, frequency_u:frequency_v (1:2 figure-8), phase_deg", read_lissajous},
      {"trajectory", "t,x,y,z rows of a CSV file (relative to the scene), natural cubic spline in time", read_trajectory,
       true},
  };
  return kinds;
}

}  // namespace armsim
