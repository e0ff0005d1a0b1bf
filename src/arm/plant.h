// The plant: one MuJoCo model and its data, stepped at the model's timestep. It is the only owner
// of the simulated truth; controllers see measurements of it, never its mjData.
#pragma once

#include <Eigen/Core>
#include <array>
#include <stdexcept>

#include <armsim/arm/model.h>

namespace armsim {

// The plant's state stopped being a physical one: MuJoCo raised a warning (and may have reset
// the state to q = 0), or a joint angle or speed is not finite. The message names the
// simulated time and the quantity.
struct PlantUnstable : std::runtime_error {
  PlantUnstable(double t, const std::string& what);
  double time;
};

// A MuJoCo error (mju_error): MuJoCo cannot go on with this mjData.
struct MujocoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Routes MuJoCo's messages away from stdout and MUJOCO_LOG.TXT: warnings go to stderr (the
// plant also checks its own warnings after every step), errors throw MujocoError. Idempotent;
// every Plant installs them.
void install_mujoco_handlers();

class Plant {
 public:
  // Takes its own copy of `model`, so events (payload mass) never leak into other users of it.
  explicit Plant(const mjModel* model);

  void reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qdot0);
  void set_voltages(const Eigen::VectorXd& volts);  // clipped by MuJoCo to each ctrlrange
  void set_disturbance(const Eigen::VectorXd& joint_torques);  // added as qfrc_applied (N m)
  void set_payload_mass(double kg);  // a point-like sphere at the end-effector
  // Takes every parameter of `model` (the same arm with other parameter errors: its sizes must be
  // this plant's), keeping the state and the payload: a plant that changes during a run.
  void adopt_parameters(const mjModel* model);
  // One physics step; throws PlantUnstable if it left a non-physical state (a few integer and
  // floating-point comparisons: the numbers are never changed).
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
  void check_state(double t_before);
  [[noreturn]] void fail(double t_before) const;
  std::array<int, mjNWARNING> warnings_seen_{};  // MuJoCo's warning counters after the last check
  int ee_site_, payload_body_;
  mutable bool kinematics_current_ = true;
  mutable Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jac_;  // MuJoCo's layout
};

}  // namespace armsim
