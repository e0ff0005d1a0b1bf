#include <armsim/task/path.h>

#include <stdexcept>

#include <armsim/core/text.h>

namespace armsim {

std::vector<Eigen::Vector3d> sample_geometry(const Path& path, int points_per_lap) {
  if (points_per_lap < 1) throw std::invalid_argument("sample_geometry: points_per_lap must be >= 1");
  // Constant speed makes equal time steps equal arc-length steps.
  const Path& geometry = path.constant_speed();
  const double lap_time = geometry.length() / geometry.speed();
  // An open path's last point is its end; a closed one's would repeat the start.
  const int steps = geometry.closed() || points_per_lap == 1 ? points_per_lap : points_per_lap - 1;
  std::vector<Eigen::Vector3d> points;
  points.reserve(points_per_lap);
  for (int k = 0; k < points_per_lap; ++k) points.push_back(geometry.sample(lap_time * k / steps).position);
  return points;
}

namespace {

// Bound of accel_mps2: about 1 g, far beyond what the arms' motors give at the end effector.
constexpr double kMaxProfileAccelerationMps2 = 10.0;

}  // namespace

std::unique_ptr<Path> read_path(const TableReader& r) {
  const std::string kind = r.string("kind");
  const PathKind* found = nullptr;
  std::vector<std::string> names;
  for (const PathKind& k : path_kinds()) {
    if (k.name == kind) found = &k;
    names.push_back(k.name);
  }
  if (!found) r.fail("kind", "unknown path kind '" + kind + "' (known: " + join_names(names) + ")");
  double speed = 0.0, acceleration = 0.0;
  if (found->own_timing) {
    for (const char* key : {"speed_mps", "profile", "accel_mps2"})
      if (r.has(key)) r.fail(key, "does not apply to kind '" + kind + "': its data set the timing");
  } else {
    // Upper bound: a path the arm could never follow (its motors reach ~0.34 rad/s at the joints).
    speed = r.number("speed_mps", Range::positive(1.0));
    const std::string profile = r.string("profile", "constant");
    if (profile == "trapezoid")
      acceleration = r.number("accel_mps2", Range::positive(kMaxProfileAccelerationMps2));
    else if (profile != "constant")
      r.fail("profile", "must be \"constant\" or \"trapezoid\" (got '" + profile + "')");
    else if (r.has("accel_mps2"))
      r.fail("accel_mps2", "applies only to profile = \"trapezoid\"");
  }
  std::unique_ptr<Path> path;
  try {
    path = found->read(r, speed);
    if (acceleration > 0.0) path = make_trapezoid(std::move(path), acceleration);
  } catch (const std::invalid_argument& e) {
    // The factories' messages read "make_KIND: NAME must ...": name the scene's field NAME when it is one.
    const std::string what = e.what();
    const size_t from = what.find(": ") == std::string::npos ? 0 : what.find(": ") + 2;
    const std::string name = what.substr(from, what.find(' ', from) - from);
    r.fail(r.has(name) ? name : "kind", what.substr(from));
  }
  r.reject_unknown_keys();
  return path;
}

}  // namespace armsim
