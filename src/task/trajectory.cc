// Path kind "trajectory": positions at given times from a CSV file (`t,x,y,z`), interpolated by a
// natural cubic spline in time; its own timing (speed_mps and the profile do not apply).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include <armsim/core/errors.h>
#include <armsim/task/arc_length.h>
#include <armsim/task/path.h>
#include <armsim/task/path_geometry.h>

namespace armsim {
namespace {

using namespace path_detail;
namespace fs = std::filesystem;

// Table intervals per time step (|r'| is smooth within one, only C1 across rows); distance chords
// per step, fewer for long files so that distance() stays cheap.
constexpr int kTablePartsPerStep = 8, kMaxDistanceChords = 40000, kMaxDistancePartsPerStep = 16;

class Trajectory final : public Path {
 public:
  Trajectory(const std::vector<double>& times, const Eigen::MatrixX3d& positions)
      : spline_(validated(times, positions), positions, false),
        table_([this](double t) { return spline_.at(t); }, subdivided(times, kTablePartsPerStep),
               [this](double t) { return spline_.rate(t); }),
        distance_([this](double t) { return spline_.at(t); },
                  subdivided(times, std::clamp(kMaxDistanceChords / static_cast<int>(times.size() - 1), 1,
                                               kMaxDistancePartsPerStep))),
        start_(positions.row(0).transpose()),
        end_(positions.row(positions.rows() - 1).transpose()),
        duration_(times.back()) {
    require(table_.length() > 0.0, "make_trajectory: positions must not all be the same point");
  }

  PathSample sample(double t) const override {
    if (t < 0.0) return {start_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    if (t >= duration_) return {end_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const CurvePoint c = spline_.at(t);
    return {c.position, c.first, c.second};
  }

  double distance(const Eigen::Vector3d& p) const override { return distance_(p); }
  double length() const override { return table_.length(); }
  double speed() const override { return table_.length() / duration_; }  // mean: length() / speed() = duration
  std::string kind() const override { return "trajectory"; }
  bool closed() const override { return false; }

 private:
  static std::vector<double> validated(const std::vector<double>& times, const Eigen::MatrixX3d& positions) {
    require(times.size() >= 2 && positions.rows() == static_cast<Eigen::Index>(times.size()),
            "make_trajectory: times must be at least 2, one per row of positions");
    require(times.front() == 0.0, "make_trajectory: times must start at 0");
    for (size_t i = 0; i + 1 < times.size(); ++i)
      require(std::isfinite(times[i + 1]) && times[i + 1] > times[i], "make_trajectory: times must increase strictly");
    require(positions.allFinite(), "make_trajectory: positions must be finite");
    return times;
  }

  CubicSpline spline_;
  ArcLengthTable table_;
  CurveDistance distance_;
  Eigen::Vector3d start_, end_;
  double duration_;
};

// Largest trajectory file and most rows: minutes of motion at 1 kHz, far beyond a scene's needs.
constexpr std::uintmax_t kMaxTrajectoryFileBytes = 64u << 20;
constexpr size_t kMaxTrajectoryRows = 1000000;

std::string trimmed(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r");
  return first == std::string::npos ? "" : text.substr(first, text.find_last_not_of(" \t\r") - first + 1);
}

struct TrajectoryData {
  std::vector<double> times;
  std::vector<Eigen::Vector3d> positions;
};

// Reads `t,x,y,z` rows after that header; throws InputError "FILE:LINE: what" (FILE as written in the scene).
TrajectoryData read_trajectory_csv(const fs::path& file, const std::string& shown) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(shown + ": no such file");
  const std::uintmax_t bytes = fs::file_size(file, ec);
  if (ec || bytes > kMaxTrajectoryFileBytes)
    throw InputError(shown + ": cannot read it or larger than 64 MB");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(shown + ": cannot read");
  const auto fail = [&](size_t line, const std::string& what) -> void {
    throw InputError(shown + ":" + std::to_string(line) + ": " + what);
  };
  std::string text;
  size_t line = 1;
  if (!std::getline(in, text)) fail(1, "empty file (the header t,x,y,z is required)");
  std::string header = trimmed(text);
  header.erase(std::remove(header.begin(), header.end(), ' '), header.end());
  if (header != "t,x,y,z") fail(1, "the header must be t,x,y,z (got '" + trimmed(text) + "')");
  TrajectoryData data;
  while (std::getline(in, text)) {
    ++line;
    const std::string row = trimmed(text);
    if (row.empty()) continue;
    if (data.times.size() == kMaxTrajectoryRows) fail(line, "more than 1000000 rows");
    double values[4];
    size_t from = 0;
    for (int column = 0; column < 4; ++column) {
      const size_t comma = column < 3 ? row.find(',', from) : row.size();
      if (comma == std::string::npos) fail(line, "4 comma-separated numbers t,x,y,z are required");
      const std::string cell = trimmed(row.substr(from, comma - from));
      if (column == 3 && cell.find(',') != std::string::npos) fail(line, "more than 4 columns (t,x,y,z)");
      const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), values[column]);
      if (cell.empty() || error != std::errc() || end != cell.data() + cell.size() || !std::isfinite(values[column]))
        fail(line, "column " + std::to_string(column + 1) + ": '" + cell + "' is not a finite number");
      from = comma + 1;
    }
    if (data.times.empty() && values[0] != 0.0) fail(line, "the times must start at 0 s");
    if (!data.times.empty() && !(values[0] > data.times.back()))
      fail(line, fmt::format("the times must increase strictly ({:g} s after {:g} s)", values[0], data.times.back()));
    data.times.push_back(values[0]);
    data.positions.emplace_back(values[1], values[2], values[3]);
  }
  if (data.times.size() < 2) fail(line, "at least 2 rows are required");
  return data;
}

}  // namespace

std::unique_ptr<Path> make_trajectory(const std::vector<double>& times, const Eigen::MatrixX3d& positions) {
  return std::make_unique<Trajectory>(times, positions);
}

// [path] key: file (a CSV file relative to the scene file).
std::unique_ptr<Path> read_trajectory(const TableReader& r, double) {
  const std::string name = r.string("file");
  if (name.empty()) r.fail("file", "must not be empty");
  const fs::path file = fs::path(r.file()).parent_path() / name;
  TrajectoryData data;
  try {
    data = read_trajectory_csv(file, file.lexically_normal().string());
  } catch (const InputError& e) {
    r.fail("file", e.what());
  }
  Eigen::MatrixX3d positions(data.positions.size(), 3);
  for (size_t i = 0; i < data.positions.size(); ++i) positions.row(i) = data.positions[i].transpose();
  return make_trajectory(data.times, positions);
}

}  // namespace armsim
