#include <armsim/scene/feasibility.h>

#include <fmt/format.h>

#include <algorithm>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/motor.h>

namespace armsim {

namespace {

std::string describe(const SceneEvent& e) {
  std::vector<std::string> parts;
  if (e.sets_payload) parts.push_back(e.payload_kg > 0 ? fmt::format("payload {} kg", e.payload_kg) : "payload removed");
  if (e.sets_disturbance)
    parts.push_back(fmt::format("disturbance [{}] N m for {} s", fmt::join(e.disturbance_nm, ", "), e.disturbance_duration));
  if (e.plant_model) {
    std::vector<std::string> keys;
    for (const ParameterErrors::Field& f : ParameterErrors::fields())
      if ((e.plant_errors.*f.values).size()) keys.push_back(fmt::format("{} [{}]", f.key, fmt::join(e.plant_errors.*f.values, ", ")));
    parts.push_back("plant " + fmt::format("{}", fmt::join(keys, ", ")));
  }
  return fmt::format("event at {} s: {}", e.time, fmt::join(parts, "; "));
}

}  // namespace

std::vector<PlantPhase> plant_phases(const Scene& scene) {
  const int n = scene.model->nu;
  // The instants the plant changes: events, and the ends of disturbances (as SceneStepper applies them).
  std::vector<double> starts{0.0};
  for (const SceneEvent& e : scene.events) {
    if (e.time < scene.duration) starts.push_back(e.time);
    if (e.sets_disturbance && e.time + e.disturbance_duration < scene.duration) starts.push_back(e.time + e.disturbance_duration);
  }
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());

  std::vector<PlantPhase> phases;
  for (size_t k = 0; k < starts.size(); ++k) {
    PlantPhase p;
    p.start = starts[k];
    p.end = k + 1 < starts.size() ? starts[k + 1] : scene.duration;
    p.model = scene.plant_model;
    p.disturbance_nm = Eigen::VectorXd::Zero(n);
    std::vector<std::string> causes;
    double disturbance_until = -1;
    for (const SceneEvent& e : scene.events) {
      if (e.time > p.start) break;
      if (e.plant_model) p.model = e.plant_model;
      if (e.sets_payload) p.payload_kg = e.payload_kg;
      if (e.sets_disturbance) {
        p.disturbance_nm = e.disturbance_nm;
        disturbance_until = e.time + e.disturbance_duration;
      }
      if (e.time == p.start) causes.push_back(describe(e));
    }
    if (disturbance_until >= 0 && p.start >= disturbance_until) {
      p.disturbance_nm.setZero();
      if (p.start == disturbance_until) causes.push_back(fmt::format("disturbance ends at {} s", disturbance_until));
    }
    p.cause = causes.empty() ? "start" : fmt::format("{}", fmt::join(causes, "; "));
    phases.push_back(std::move(p));
  }
  return phases;
}

FeasibilityReport path_feasibility(const Scene& scene, const PlantPhase& phase, int samples) {
  ModelPtr model = copy_model(phase.model.get());
  set_payload_mass(model.get(), phase.payload_kg);
  DataPtr data = make_data(model.get());
  const std::vector<MotorParams> motors = motor_params(model.get());
  FeasibilityReport report;
  report.phase = phase;
  // A constant-speed closed path repeats: one lap says all.
  const Path& path = *scene.path;
  const bool periodic = path.closed() && &path.constant_speed() == &path;
  const double end = periodic ? std::min(phase.end, phase.start + path.length() / path.speed()) : phase.end;
  JointReference ref;
  report.max_abs_voltage = Eigen::VectorXd::Zero(model->nu);
  report.max_abs_joint_speed = Eigen::VectorXd::Zero(model->nu);
  double worst = -1;
  for (int i = 0; i <= samples; ++i) {
    const double t = phase.start + (end - phase.start) * i / samples;
    ref = joint_reference(*scene.kinematics, path.sample(t), ref);
    // qfrc_applied adds the disturbance to the motors' torques: they supply the rest.
    const Eigen::VectorXd tau =
        nominal_joint_torques(model.get(), data.get(), ref.q, ref.qdot, ref.qddot) - phase.disturbance_nm;
    const Eigen::VectorXd v = voltages_for_joint_torques(motors, tau, ref.qdot).cwiseAbs();
    report.max_abs_voltage = report.max_abs_voltage.cwiseMax(v);
    report.max_abs_joint_speed = report.max_abs_joint_speed.cwiseMax(ref.qdot.cwiseAbs());
    if (v.maxCoeff() > worst) {
      worst = v.maxCoeff();
      report.worst_time = t;
    }
  }
  return report;
}

FeasibilityReport path_feasibility(const Scene& scene, double payload_kg, int samples) {
  PlantPhase whole;
  whole.end = scene.duration;
  whole.cause = fmt::format("payload {} kg", payload_kg);
  whole.payload_kg = payload_kg;
  whole.disturbance_nm = Eigen::VectorXd::Zero(scene.model->nu);
  whole.model = scene.plant_model;
  return path_feasibility(scene, whole, samples);
}

}  // namespace armsim
