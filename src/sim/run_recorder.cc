#include <armsim/sim/run_recorder.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include <armsim/core/errors.h>

namespace armsim {

std::function<void(const Plant&, const PathSample&)> RunRecorder::observer() {
  return [this](const Plant& plant, const PathSample& ref) {
    RecordedState s;
    // run_scene logs t = k * dt; MuJoCo's time is a running sum of dt that drifts from it in the
    // last bits, so recover k.
    const double dt = plant.timestep();
    s.t = std::lround(plant.time() / dt) * dt;
    s.q = plant.q();
    s.ee = plant.ee_position();
    s.ref = ref.position;
    s.volts = plant.voltages();
    s.payload_kg = plant.payload_mass();
    states_.push_back(s);
  };
}

RunRecorder RunRecorder::from_series(const TimeSeries& ts, const std::string& what) {
  auto col = [&](const std::string& name) {
    const int c = ts.column(name);
    if (c < 0) throw InputError(fmt::format("{}: no column '{}'", what, name));
    return static_cast<size_t>(c);
  };
  int joints = 0;
  while (ts.column(fmt::format("q{}", joints + 1)) >= 0) ++joints;
  if (joints == 0) col("q1");
  std::vector<size_t> q, v;
  for (int j = 1; j <= joints; ++j) q.push_back(col(fmt::format("q{}", j))), v.push_back(col(fmt::format("v{}", j)));
  const size_t t = col("t"), payload = col("payload_kg");
  const size_t ref[3] = {col("ref_x"), col("ref_y"), col("ref_z")}, ee[3] = {col("ee_x"), col("ee_y"), col("ee_z")};
  RunRecorder r;
  for (size_t row = 0; row < ts.rows(); ++row) {
    RecordedState s;
    s.t = ts.at(row, t);
    s.q.resize(joints);
    s.volts.resize(joints);
    for (int j = 0; j < joints; ++j) s.q[j] = ts.at(row, q[j]), s.volts[j] = ts.at(row, v[j]);
    for (int i = 0; i < 3; ++i) s.ref[i] = ts.at(row, ref[i]), s.ee[i] = ts.at(row, ee[i]);
    s.payload_kg = ts.at(row, payload);
    r.states_.push_back(s);
  }
  return r;
}

size_t RunRecorder::index_at(double t) const {
  if (states_.empty()) throw std::logic_error("RunRecorder: no states recorded");
  auto it = std::upper_bound(states_.begin(), states_.end(), t,
                             [](double value, const RecordedState& s) { return value < s.t; });
  return it == states_.begin() ? 0 : static_cast<size_t>(it - states_.begin()) - 1;
}

RecordedState RunRecorder::at(double t) const {
  const size_t i = index_at(t);
  const RecordedState& a = states_[i];
  if (i + 1 >= states_.size() || t <= a.t) return a;
  const RecordedState& b = states_[i + 1];
  const double w = (t - a.t) / (b.t - a.t);
  RecordedState s = a;
  s.t = t;
  s.q += w * (b.q - a.q);  // in place (s.q is a copy of a.q)
  s.ee = a.ee + w * (b.ee - a.ee);
  s.ref = a.ref + w * (b.ref - a.ref);
  return s;
}

}  // namespace armsim
