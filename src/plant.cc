#include "plant.h"

#include <stdexcept>

namespace armsim {

Plant::Plant(const mjModel* model)
    : model_(copy_model(model)),
      data_(make_data(model_.get())),
      ee_site_(mj_name2id(model_.get(), mjOBJ_SITE, "ee")),
      payload_body_(mj_name2id(model_.get(), mjOBJ_BODY, "payload")),
      jac_(3, model_->nv) {
  if (ee_site_ < 0 || payload_body_ < 0) throw std::invalid_argument("model lacks site 'ee' or body 'payload'");
  mj_forward(model_.get(), data_.get());
}

void Plant::reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0) {
  mj_resetData(model_.get(), data_.get());
  Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = q0;
  Eigen::Map<Eigen::VectorXd>(data_->qvel, model_->nv) = qdot0;
  mj_forward(model_.get(), data_.get());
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
  mj_forward(model_.get(), data_.get());
}

void Plant::step() {
  mj_step(model_.get(), data_.get());
  kinematics_current_ = false;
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
