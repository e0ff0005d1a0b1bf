// End-effector kinematics of an n-joint arm behind one small interface, chosen from the model:
// the closed form of the paper's waist/shoulder/elbow arm (kinematics.h) when the model is that
// arm (a fast path, checked against the general one at load), else the serial chain read from
// the MJCF (chain_kinematics.h). Every function is const and thread-safe.
//
// Sizes (checked, std::invalid_argument): q, qdot and seeds have joints() entries; a Jacobian is
// 3 x joints(); the partials are 3 x joints()^2, block k (columns k n .. k n + n - 1) = dJ/dq_k.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

#include <armsim/arm/kinematics.h>

namespace armsim {

// How inverse kinematics picks one solution among many.
struct IkSettings {
  // The paper's arm only (closed form): the elbow branch. Other arms continue from the previous
  // solution along the path instead.
  ElbowBranch elbow = ElbowBranch::kUp;
  // Rest posture (rad, joints() entries, or empty for none): the first seed on a path, and on a
  // redundant arm (n > 3) the posture the null space is pulled to.
  Eigen::VectorXd rest;
  double tolerance = 1e-10;  // m: distance to the target that counts as reached
  int max_iterations = 200;
};

class ArmKinematics {
 public:
  virtual ~ArmKinematics() = default;
  virtual int joints() const = 0;
  virtual std::string kind() const = 0;  // for messages and summaries
  // Position of site "ee" in the world (m).
  virtual Eigen::Vector3d position(const Eigen::Ref<const Eigen::VectorXd>& q) const = 0;
  // d position / d q (3 x n).
  virtual void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> J) const = 0;
  // dJ/dq_k side by side (3 x n^2): for d(J qdot)/dq and dJ/dt.
  virtual void jacobian_partials(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> dJ) const = 0;
  // dJ/dt = sum_k dJ/dq_k qdot_k (3 x n).
  virtual Eigen::Matrix3Xd jacobian_derivative(const Eigen::Ref<const Eigen::VectorXd>& q,
                                               const Eigen::Ref<const Eigen::VectorXd>& qdot) const;
  // Joint angles placing the end-effector at p. `seed` is the previous solution along the path
  // (empty: the rest posture); the closed form ignores it and takes the elbow branch. Empty when
  // p cannot be reached (beyond the arm's reach, outside its joint ranges, or a singular point).
  virtual std::optional<Eigen::VectorXd> inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& seed) const = 0;

  // Whether inverse() picks an elbow branch (IkSettings::elbow): the paper arm's closed form.
  virtual bool has_elbow_branches() const { return false; }
  // Whether q is away from singular poses, with margin: by default the Jacobian keeps its rank
  // (sigma_min / sigma_max >= 0.02); the closed form states the paper arm's own two singularities.
  virtual bool regular(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  Eigen::Matrix3Xd jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  // Throws std::invalid_argument naming `what` unless v has joints() entries.
  void check_size(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) const;
};

// The paper's arm: ArmGeometry's closed forms, a fast path checked against the chain (1e-9).
std::shared_ptr<const ArmKinematics> make_closed_form_kinematics(const ArmGeometry& g, const IkSettings& ik);
// Any arm: the closed form if `m` is the paper's waist/shoulder/elbow arm (its bodies are named
// so and the closed form agrees with the chain to 1e-9 at test postures), else the chain.
// Throws std::invalid_argument naming what the model lacks.
std::shared_ptr<const ArmKinematics> make_arm_kinematics(const mjModel* m, const IkSettings& ik);

}  // namespace armsim
