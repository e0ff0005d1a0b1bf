#include "training_data.h"

#include <cmath>

#include "excitation.h"
#include "plant.h"

namespace armsim {

TrainingSettings read_training_settings(const Scene& scene) {
  TrainingSettings s;
  TableReader top(scene.document.get(), scene.file, "");
  const auto r = top.optional_table("training");
  if (!r) return s;
  s.duration = require_positive(*r, "duration_s", r->number("duration_s", s.duration));
  s.sample_time = require_positive(*r, "sample_time_s", r->number("sample_time_s", s.sample_time));
  s.link_mass_scale = r->vector("link_mass_scale", Eigen::VectorXd(s.link_mass_scale));
  for (int i = 0; i < 3; ++i) require_positive(*r, "link_mass_scale", s.link_mass_scale[i]);
  s.friction_scale = require_nonnegative(*r, "friction_scale", r->number("friction_scale", s.friction_scale));
  s.initial_q_deg = r->vector("initial_q_deg", Eigen::VectorXd(s.initial_q_deg));
  const int seed = r->integer("seed", 1);
  if (seed < 0) r->fail("seed", "must be >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  s.hidden = r->integer("hidden_neurons", s.hidden);
  if (s.hidden < 1 || s.hidden > 64) r->fail("hidden_neurons", "must be between 1 and 64");
  s.max_epochs = r->integer("max_epochs", s.max_epochs);
  if (s.max_epochs < 1) r->fail("max_epochs", "must be >= 1");
  s.output = r->string("weights", "");
  r->reject_unknown_keys();
  return s;
}

TrainingTrajectory generate_training_trajectory(const Scene& scene, const TrainingSettings& settings) {
  ModelPtr approximate = copy_model(scene.model.get());
  mjModel* m = approximate.get();
  const char* bodies[3] = {"waist", "upper_arm", "forearm"};
  for (int i = 0; i < 3; ++i) {
    const int b = mj_name2id(m, mjOBJ_BODY, bodies[i]);
    m->body_mass[b] *= settings.link_mass_scale[i];
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * b + k] *= settings.link_mass_scale[i];
  }
  for (int i = 0; i < m->nv; ++i) {
    m->dof_damping[i] *= settings.friction_scale;
    m->dof_frictionloss[i] *= settings.friction_scale;
  }
  Plant plant(m);
  plant.reset(settings.initial_q_deg * M_PI / 180, Eigen::Vector3d::Zero());
  const long per_sample = std::lround(settings.sample_time / plant.timestep());
  const long samples = std::lround(settings.duration / settings.sample_time);
  TrainingTrajectory out;
  out.time.resize(samples + 1);
  out.states.resize(6, samples + 1);
  out.volts.resize(3, samples);
  out.ee.resize(3, samples + 1);
  for (long k = 0; k <= samples; ++k) {
    const double t = k * per_sample * plant.timestep();
    out.time[k] = t;
    out.states.col(k) << plant.q(), plant.qdot();
    out.ee.col(k) = plant.ee_position();
    if (k == samples) break;
    out.volts.col(k) = paper_excitation_voltage(t, scene.voltage_limit);
    plant.set_voltages(out.volts.col(k));
    for (long s = 0; s < per_sample; ++s) plant.step();
  }
  return out;
}

}  // namespace armsim
