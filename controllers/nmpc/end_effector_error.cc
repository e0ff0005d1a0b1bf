#include <armsim/controllers/nmpc/end_effector_error.h>

#include <stdexcept>

#include <armsim/arm/chain_kinematics.h>

namespace armsim {

EndEffectorError::EndEffectorError(std::shared_ptr<const ArmKinematics> kinematics)
    : kinematics_(std::move(kinematics)),
      chain_(dynamic_cast<const ChainKinematics*>(kinematics_.get())),
      n_(kinematics_ ? kinematics_->joints() : 0),
      q_(n_),
      qdot_(n_),
      J_(3, n_),
      dJ_(3, n_ * n_),
      dv_dq_(3, n_) {
  if (!kinematics_) throw std::invalid_argument("EndEffectorError: no kinematics");
}

void EndEffectorError::evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qdot,
                                const PathSample& ref, bool partials) {
  q_ = q;
  qdot_ = qdot;
  have_partials_ = false;
  Eigen::Vector3d p;
  if (chain_) {
    Eigen::Ref<Eigen::Matrix3Xd> dJ(dJ_);
    chain_->position_jacobian(q, p, J_, partials ? &dJ : nullptr);
    have_partials_ = partials;
  } else {
    kinematics_->jacobian(q, J_);
    p = kinematics_->position(q);
  }
  position_error_ = p - ref.position;
  velocity_error_ = J_ * qdot - ref.velocity;
}

const Eigen::Matrix3Xd& EndEffectorError::velocity_error_dq() {
  // v = J(q) qdot: d v / d q_k = dJ/dq_k qdot.
  if (!have_partials_) kinematics_->jacobian_partials(q_, dJ_);
  have_partials_ = true;
  for (int k = 0; k < n_; ++k) dv_dq_.col(k).noalias() = dJ_.middleCols(k * n_, n_) * qdot_;
  return dv_dq_;
}

}  // namespace armsim
