// The plant: one MuJoCo model and its data, stepped at the model's timestep. It is the only owner
// of the simulated truth; controllers see measurements of it, never its mjData.
#pragma once

#include <Eigen/Core>

#include "model.h"

namespace armsim {

class Plant {
 public:
  // Takes its own copy of `model`, so events (payload mass) never leak into other users of it.
  explicit Plant(const mjModel* model);

  void reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0);
  void set_voltages(const Eigen::VectorXd& volts);  // clipped by MuJoCo to each ctrlrange
  void set_disturbance(const Eigen::VectorXd& joint_torques);  // added as qfrc_applied (N m)
  void set_payload_mass(double kg);  // a point-like sphere at the end-effector
  void step();

  double time() const { return data_->time; }
  double timestep() const { return model_->opt.timestep; }
  int dofs() const { return model_->nv; }
  Eigen::VectorXd q() const;
  // Copies the state into existing vectors (no allocation once they have the right size).
  void read_state(Eigen::VectorXd& q, Eigen::VectorXd& qdot) const;
  Eigen::VectorXd qdot() const;
  Eigen::VectorXd voltages() const;
  Eigen::Vector3d ee_position() const;
  Eigen::Vector3d ee_velocity() const;
  double payload_mass() const;

  // Read-only views for rendering and tests.
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return refresh_kinematics(), data_.get(); }

 private:
  ModelPtr model_;
  DataPtr data_;
  void refresh_kinematics() const;
  int ee_site_, payload_body_;
  mutable bool kinematics_current_ = true;
  mutable Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jac_;  // MuJoCo's layout
};

}  // namespace armsim
