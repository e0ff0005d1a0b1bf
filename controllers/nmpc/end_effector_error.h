// The end effector's position and velocity errors of a predicted state against the path's
// reference, with their derivatives in the state: what the NMPCs' costs are made of (nmpc.cc's
// stage cost (12), nmpc_rti.cc's least squares). One forward pass of the chain per state when the
// arm's kinematics is a chain (ChainKinematics::position_jacobian), else the kinematics' own
// functions. Storage is allocated once; evaluate() allocates nothing.
#pragma once

#include <Eigen/Core>
#include <memory>

#include <armsim/arm/arm_kinematics.h>
#include <armsim/task/path.h>

namespace armsim {

class ChainKinematics;

class EndEffectorError {
 public:
  explicit EndEffectorError(std::shared_ptr<const ArmKinematics> kinematics);
  // The errors of (q, qdot) (n each) against `ref`. `partials`: also dJ/dq, when the velocity
  // error's derivative in q will be asked for (it is computed in the same pass on a chain).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot,
                const PathSample& ref, bool partials);
  const Eigen::Vector3d& position_error() const { return position_error_; }  // p(q) - p_ref (m)
  const Eigen::Vector3d& velocity_error() const { return velocity_error_; }  // J(q) qdot - v_ref (m/s)
  // d position_error / d q = d velocity_error / d qdot = J (3 x n).
  const Eigen::Matrix3Xd& jacobian() const { return J_; }
  // d velocity_error / d q (3 x n): columns dJ/dq_k qdot, of the last evaluate()'s q and qdot.
  const Eigen::Matrix3Xd& velocity_error_dq();
  const ArmKinematics& kinematics() const { return *kinematics_; }

 private:
  std::shared_ptr<const ArmKinematics> kinematics_;
  const ChainKinematics* chain_;  // kinematics_ when it is a chain, else null
  int n_;
  Eigen::VectorXd q_, qdot_;  // of the last evaluate()
  Eigen::Vector3d position_error_, velocity_error_;
  Eigen::Matrix3Xd J_, dJ_, dv_dq_;  // 3 x n, 3 x n^2, 3 x n
  bool have_partials_ = false;
};

}  // namespace armsim
