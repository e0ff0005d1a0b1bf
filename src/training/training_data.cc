#include <armsim/training/training_data.h>

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include <armsim/training/excitation.h>
#include <armsim/arm/plant.h>
#include <armsim/core/units.h>

namespace armsim {

TrainingSettings training_settings_for(int joints, double voltage_limit) {
  TrainingSettings s;
  s.errors.link_mass_scale = Eigen::VectorXd::Ones(joints);
  if (joints > 1) s.errors.link_mass_scale[1] = 1.1;
  if (joints > 2) s.errors.link_mass_scale[2] = 0.9;
  s.wander_deg = Eigen::VectorXd::Constant(joints, 6.0);
  s.wander_deg[joints - 1] = 12.0;
  s.dither_v = Eigen::VectorXd::Constant(joints, joints == 3 ? 8.0 : voltage_limit * 2 / 3);
  if (joints == 3) {
    s.initial_q_deg = Eigen::Vector3d(0, 20, -60);
  } else {
    s.initial_q_deg = Eigen::VectorXd::Zero(joints);
    s.excitation = TrainingSettings::Excitation::kOperatingPoint;
  }
  return s;
}

TrainingSettings read_training_settings(const Scene& scene) {
  const int n = scene.model->nu;
  TrainingSettings s = training_settings_for(n, scene.voltage_limit);
  TableReader top(scene.document.get(), scene.file, "");
  const auto r = top.optional_table("training");
  if (!r) return s;
  s.duration = r->number("duration_s", s.duration, Range::positive(36000.0));
  s.sample_time = r->number("sample_time_s", s.sample_time, Range::positive(10.0));
  steps_per(s.sample_time, scene.model->opt.timestep, fmt::format("{}: field '{}'", scene.file, r->field("sample_time_s")));
  if (s.duration / s.sample_time > 1e6) r->fail("duration_s", "asks for more than a million samples");
  s.errors = read_parameter_errors(*r, n, s.errors);
  s.friction_scale = r->number("friction_scale", s.friction_scale, Range::nonnegative(100.0));
  s.initial_q_deg = r->vector("initial_q_deg", s.initial_q_deg);
  const std::string excitation = r->string("excitation", n == 3 ? "paper" : "operating_point");
  if (excitation == "operating_point") s.excitation = TrainingSettings::Excitation::kOperatingPoint;
  else if (excitation != "paper") r->fail("excitation", "must be \"paper\" or \"operating_point\"");
  if (s.excitation == TrainingSettings::Excitation::kPaper && n != 3)
    r->fail("excitation", fmt::format("\"paper\" (eq. 13) drives three motors; this arm has {}: use \"operating_point\"", n));
  s.wander_deg = r->vector("wander_deg", s.wander_deg);
  s.dither_v = r->vector("dither_v", s.dither_v);
  for (int i = 0; i < n; ++i) {
    require_nonnegative(*r, "wander_deg", s.wander_deg[i], 180.0);
    require_nonnegative(*r, "dither_v", s.dither_v[i], 1e3);
  }
  s.seed = static_cast<std::uint64_t>(r->integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  s.hidden = static_cast<int>(r->integer("hidden_neurons", s.hidden, 1, 64));
  s.max_epochs = static_cast<int>(r->integer("max_epochs", s.max_epochs, 1, 100000));
  s.output = r->string("weights", "");
  r->reject_unknown_keys();
  return s;
}

ModelPtr approximate_model(const Scene& scene, const TrainingSettings& settings) {
  ModelPtr approximate = copy_model(scene.model.get());
  mjModel* m = approximate.get();
  settings.errors.apply(m);
  for (int i = 0; i < m->nv; ++i) {
    m->dof_damping[i] *= settings.friction_scale;
    m->dof_frictionloss[i] *= settings.friction_scale;
  }
  return approximate;
}

Eigen::MatrixXd one_step_rollouts(const mjModel* model, const Eigen::MatrixXd& x, const Eigen::MatrixXd& u,
                                  double sample_time) {
  if (x.rows() != 2 * model->nv || u.rows() != model->nu || x.cols() != u.cols())
    throw std::invalid_argument("one_step_rollouts: expected x 2nv x K and u nu x K");
  Plant plant(model);
  const long per_sample = std::lround(sample_time / plant.timestep());
  Eigen::MatrixXd next(x.rows(), x.cols());
  for (Eigen::Index k = 0; k < x.cols(); ++k) {
    plant.reset(x.col(k).head(model->nv), x.col(k).tail(model->nv));
    plant.set_voltages(u.col(k));
    for (long s = 0; s < per_sample; ++s) plant.step();
    next.col(k) << plant.q(), plant.qdot();
  }
  return next;
}

PathHoldingExcitation::PathHoldingExcitation(const Scene& scene, const TrainingSettings& settings,
                                             const mjModel* inverse_model)
    : path_(scene.path), kinematics_(scene.kinematics), limit_(scene.voltage_limit),
      sample_time_(settings.sample_time), wander_rad_(settings.wander_deg * M_PI / 180),
      dither_v_(settings.dither_v), model_(inverse_model), data_(make_data(inverse_model)),
      motors_(motor_params(inverse_model)), rng_(settings.seed ^ 0x9e3779b97f4a7c15ULL) {}

Eigen::VectorXd PathHoldingExcitation::reference(double t) {
  previous_ = joint_reference(*kinematics_, path_->sample(t), previous_);
  // Incommensurate periods (s), one per joint, so the wander covers the joints' combinations.
  static constexpr double kPeriods[] = {41, 29, 23, 19, 17, 13, 11, 7};
  Eigen::VectorXd phase(previous_.q.size());
  for (Eigen::Index i = 0; i < phase.size(); ++i) phase[i] = std::sin(2 * M_PI * t / kPeriods[i % 8] + double(i));
  return previous_.q + wander_rad_.cwiseProduct(phase);
}

Eigen::VectorXd PathHoldingExcitation::voltages(double t, const Eigen::VectorXd& q) {
  // Half of the position error removed per sample; the motors are nearly velocity sources at this
  // time scale (mechanical time constants of milliseconds), so a speed is what the loop asks for.
  constexpr double kGain = 0.5;
  const double T = sample_time_;
  const Eigen::VectorXd r = reference(t), r_next = reference(t + T);
  const Eigen::VectorXd qdot_cmd = (r_next - r) / T + kGain * (r - q) / T;
  const Eigen::VectorXd tau = nominal_joint_torques(model_, data_.get(), q, qdot_cmd, Eigen::VectorXd::Zero(q.size()));
  Eigen::VectorXd v = voltages_for_joint_torques(motors_, tau, qdot_cmd);
  // Uniform in [-1, 1) from the raw generator (std distributions differ between libraries).
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] += dither_v_[i] * (2.0 * static_cast<double>(rng_() >> 11) * 0x1p-53 - 1.0);
  return v.cwiseMax(-limit_).cwiseMin(limit_);
}

TrainingTrajectory generate_training_trajectory(const Scene& scene, const TrainingSettings& settings) {
  const ModelPtr approximate = approximate_model(scene, settings);
  const mjModel* m = approximate.get();
  const bool paper = settings.excitation == TrainingSettings::Excitation::kPaper;
  PathHoldingExcitation around_path(scene, settings, m);
  Plant plant(m);
  const int n = m->nu;
  plant.reset(paper ? Eigen::VectorXd(settings.initial_q_deg * kDegree) : around_path.reference(0),
              Eigen::VectorXd::Zero(n));
  const long per_sample = std::lround(settings.sample_time / plant.timestep());
  const long samples = std::lround(settings.duration / settings.sample_time);
  TrainingTrajectory out;
  out.time.resize(samples + 1);
  out.states.resize(2 * n, samples + 1);
  out.volts.resize(n, samples);
  out.ee.resize(3, samples + 1);
  for (long k = 0; k <= samples; ++k) {
    const double t = k * per_sample * plant.timestep();
    out.time[k] = t;
    out.states.col(k) << plant.q(), plant.qdot();
    out.ee.col(k) = plant.ee_position();
    if (k == samples) break;
    out.volts.col(k) = paper ? Eigen::VectorXd(paper_excitation_voltage(t, scene.voltage_limit)) : around_path.voltages(t, plant.q());
    plant.set_voltages(out.volts.col(k));
    for (long s = 0; s < per_sample; ++s) plant.step();
  }
  return out;
}

}  // namespace armsim
