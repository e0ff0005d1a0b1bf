// What a video needs from a run, recorded by a RunOptions::observer at every logged instant.
// Rendering replays these records into a scratch mjData afterwards, so drawing never touches the
// plant and cannot change the simulated numbers.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include <armsim/task/path.h>
#include <armsim/arm/plant.h>
#include <armsim/sim/simulation.h>

namespace armsim {

struct RecordedState {
  double t = 0;                  // s
  Eigen::VectorXd q;             // joint angles (rad)
  Eigen::Vector3d ee, ref;       // end-effector and reference positions (m)
  Eigen::VectorXd volts;         // armature voltages applied (V)
  double payload_kg = 0;
  double error_mm() const { return 1000 * (ee - ref).norm(); }
};

class RunRecorder {
 public:
  // The recording a run's logged series holds (timeseries.csv read back: t, q1..qn, v1..vn,
  // ref_*, ee_*, payload_kg), exactly what the observer records at the logged instants.
  // InputError naming `what` (the file) if a column is missing.
  static RunRecorder from_series(const TimeSeries& series, const std::string& what);
  // An observer for run_scene; it only reads the plant. The recorder must outlive the run.
  std::function<void(const Plant&, const PathSample&)> observer();
  const std::vector<RecordedState>& states() const { return states_; }
  bool empty() const { return states_.empty(); }
  double end_time() const { return states_.empty() ? 0 : states_.back().t; }
  // State at time t: positions linearly interpolated between records, voltages and payload mass
  // those of the earlier record (the plant holds them too); clamped to the first and last records.
  RecordedState at(double t) const;
  // Index of the last record at or before t (0 if t precedes them all).
  size_t index_at(double t) const;

 private:
  std::vector<RecordedState> states_;
};

}  // namespace armsim
