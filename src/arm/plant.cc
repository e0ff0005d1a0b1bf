#include <armsim/arm/plant.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace armsim {

namespace {

struct WarningText {
  const char* name = nullptr;
  const char* meaning = nullptr;
};

// By MuJoCo's enum, so a renumbering cannot mislabel; a warning added later is named by number.
const WarningText& warning_text(int i) {
  static const std::array<WarningText, mjNWARNING> texts = [] {
    std::array<WarningText, mjNWARNING> t{};
    t[mjWARN_INERTIA] = {"inertia", "near-singular inertia matrix"};
    t[mjWARN_CONTACTFULL] = {"contact full", "too many contacts"};
    t[mjWARN_CNSTRFULL] = {"constraint full", "too many constraints"};
    t[mjWARN_VGEOMFULL] = {"visual geoms full", "too many visual geoms"};
    t[mjWARN_BADQPOS] = {"bad qpos", "joint angles not finite or huge"};
    t[mjWARN_BADQVEL] = {"bad qvel", "joint speeds not finite or huge"};
    t[mjWARN_BADQACC] = {"bad qacc", "joint accelerations not finite or huge"};
    t[mjWARN_BADCTRL] = {"bad ctrl", "voltages not finite or huge"};
    return t;
  }();
  return texts[i];
}

extern "C" void mujoco_warning(const char* message) { std::fprintf(stderr, "armsim: warning: MuJoCo: %s\n", message); }

// mju_error must not return (MuJoCo 2.2.2 goes on with a broken mjData if it does). Throwing is
// what MuJoCo's own model compiler does through the same C frames (libmujoco has unwind tables);
// the mjData it leaves is never used again: the exception ends the run that owns it.
extern "C" void mujoco_error(const char* message) { throw MujocoError(std::string("MuJoCo error: ") + message); }

}  // namespace

PlantUnstable::PlantUnstable(double t, const std::string& what)
    : std::runtime_error(fmt::format("plant became unstable at t = {:.3f} s: {}", t, what)), time(t) {}

void install_mujoco_handlers() {
  mju_user_warning = mujoco_warning;
  mju_user_error = mujoco_error;
}

Plant::Plant(const mjModel* model)
    : model_(copy_model(model)),
      data_(make_data(model_.get())),
      ee_site_(mj_name2id(model_.get(), mjOBJ_SITE, "ee")),
      payload_body_(mj_name2id(model_.get(), mjOBJ_BODY, "payload")),
      jac_(3, model_->nv) {
  install_mujoco_handlers();
  if (ee_site_ < 0 || payload_body_ < 0) throw std::invalid_argument("model lacks site 'ee' or body 'payload'");
  mj_forward(model_.get(), data_.get());
}

void Plant::reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0) {
  mj_resetData(model_.get(), data_.get());
  Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = q0;
  Eigen::Map<Eigen::VectorXd>(data_->qvel, model_->nv) = qdot0;
  warnings_seen_.fill(0);  // mj_resetData cleared MuJoCo's counters
  mj_forward(model_.get(), data_.get());
  check_state(0);
}

void Plant::set_voltages(const Eigen::VectorXd& volts) {
  Eigen::Map<Eigen::VectorXd>(data_->ctrl, model_->nu) = volts;
}

void Plant::set_disturbance(const Eigen::VectorXd& joint_torques) {
  Eigen::Map<Eigen::VectorXd>(data_->qfrc_applied, model_->nv) = joint_torques;
}

void Plant::set_payload_mass(double kg) {
  armsim::set_payload_mass(model_.get(), kg);
  // Only body_mass/body_inertia change; the dynamics read them afresh every step. (mj_setConst
  // would refresh derived constants but also overwrite the state with qpos0.)
  const double t = data_->time;
  mj_forward(model_.get(), data_.get());
  check_state(t);
}

void Plant::adopt_parameters(const mjModel* model) {
  if (model->nbuffer != model_->nbuffer || model->nbody != model_->nbody || model->nu != model_->nu)
    throw std::invalid_argument("Plant::adopt_parameters: a model of another arm");
  const double payload = payload_mass(), t = data_->time;
  mj_copyModel(model_.get(), model);
  armsim::set_payload_mass(model_.get(), payload);
  mj_forward(model_.get(), data_.get());
  check_state(t);
}

void Plant::step() {
  const double t = data_->time;
  mj_step(model_.get(), data_.get());
  kinematics_current_ = false;
  check_state(t);
}

void Plant::check_state(double t_before) {
  // MuJoCo counts each warning in mjData; when the state goes bad it warns, resets the data
  // (time back to 0) and carries on. Any change of a counter, a time that went back or a
  // non-finite state ends the run.
  bool ok = data_->time >= t_before;
  for (int i = 0; i < mjNWARNING; ++i) ok &= data_->warning[i].number == warnings_seen_[i];
  for (int i = 0; i < model_->nq; ++i) ok &= std::isfinite(data_->qpos[i]);
  for (int i = 0; i < model_->nv; ++i) ok &= std::isfinite(data_->qvel[i]);
  if (!ok) fail(t_before);
}

void Plant::fail(double t_before) const {
  for (int i = 0; i < mjNWARNING; ++i)
    if (data_->warning[i].number != warnings_seen_[i]) {
      const WarningText& w = warning_text(i);
      const bool per_dof = i == mjWARN_BADQPOS || i == mjWARN_BADQVEL || i == mjWARN_BADQACC;
      const std::string where = per_dof ? fmt::format(", first at joint {}", data_->warning[i].lastinfo + 1) : "";
      throw PlantUnstable(t_before, w.name ? fmt::format("MuJoCo warning '{}' ({}{})", w.name, w.meaning, where)
                                           : fmt::format("MuJoCo warning number {}{}", i, where));
    }
  for (int i = 0; i < model_->nq; ++i)
    if (!std::isfinite(data_->qpos[i])) throw PlantUnstable(t_before, fmt::format("joint angle q{} = {}", i + 1, data_->qpos[i]));
  for (int i = 0; i < model_->nv; ++i)
    if (!std::isfinite(data_->qvel[i])) throw PlantUnstable(t_before, fmt::format("joint speed qd{} = {}", i + 1, data_->qvel[i]));
  throw PlantUnstable(t_before, fmt::format("MuJoCo reset the state (time went back to {} s)", data_->time));
}

void Plant::refresh_kinematics() const {
  // mj_step leaves the positions of the step's start in xpos and site_xpos: recompute them, only
  // when asked, so every measurement describes the state at time() and the bare loop stays lean.
  if (kinematics_current_) return;
  mj_kinematics(model_.get(), data_.get());
  mj_comPos(model_.get(), data_.get());
  kinematics_current_ = true;
}

void Plant::read_state(Eigen::VectorXd& q, Eigen::VectorXd& qdot) const {
  q = Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->nq);
  qdot = Eigen::Map<const Eigen::VectorXd>(data_->qvel, model_->nv);
}

Eigen::VectorXd Plant::q() const { return Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->nq); }
Eigen::VectorXd Plant::qdot() const { return Eigen::Map<const Eigen::VectorXd>(data_->qvel, model_->nv); }
Eigen::VectorXd Plant::voltages() const { return Eigen::Map<const Eigen::VectorXd>(data_->ctrl, model_->nu); }

Eigen::Vector3d Plant::ee_position() const {
  refresh_kinematics();
  return Eigen::Map<const Eigen::Vector3d>(data_->site_xpos + 3 * ee_site_);
}

Eigen::Vector3d Plant::ee_velocity() const {
  refresh_kinematics();
  // MuJoCo stores Jacobians row-major: 3 x nv.
  mj_jacSite(model_.get(), data_.get(), jac_.data(), nullptr, ee_site_);
  return jac_ * qdot();
}

double Plant::payload_mass() const { return model_->body_mass[payload_body_]; }

}  // namespace armsim
