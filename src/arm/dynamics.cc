#include <armsim/arm/dynamics.h>

#include <fmt/format.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <armsim/arm/model.h>

namespace armsim {

JointReference joint_reference(const ArmKinematics& k, const PathSample& ref, const JointReference& previous) {
  const auto q = k.inverse(ref.position, previous.q);
  if (!q) {
    if (previous.q.size() == 0)
      throw std::runtime_error(fmt::format("the path's start ({:.3f}, {:.3f}, {:.3f}) m is out of the arm's reach",
                                           ref.position.x(), ref.position.y(), ref.position.z()));
    return previous;
  }
  JointReference out;
  out.q = *q;
  // The minimum-norm joint rates (the exact ones where J is square and regular).
  const Eigen::CompleteOrthogonalDecomposition<Eigen::Matrix3Xd> J(k.jacobian(out.q));
  out.qdot = J.solve(ref.velocity);
  out.qddot = J.solve(ref.acceleration - k.jacobian_derivative(out.q, out.qdot) * out.qdot);
  return out;
}

Eigen::VectorXd nominal_joint_torques(const mjModel* m, mjData* d, const Eigen::VectorXd& q,
                                      const Eigen::VectorXd& qdot, const Eigen::VectorXd& qddot,
                                      const Eigen::VectorXd* friction_velocity) {
  const int nv = m->nv;
  Eigen::Map<Eigen::VectorXd>(d->qpos, m->nq) = q;
  Eigen::Map<Eigen::VectorXd>(d->qvel, nv) = qdot;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_crb(m, d);  // joint-space inertia, armature (Jm n^2) included
  mj_comVel(m, d);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M(nv, nv);
  mj_fullM(m, M.data(), d->qM);
  Eigen::VectorXd bias(nv);
  mj_rne(m, d, 0, bias.data());  // c(q, qd) + g(q)
  Eigen::VectorXd tau = M * qddot + bias;
  for (int i = 0; i < nv; ++i) {
    // Eq. (2): viscous Fv qd plus dry Fd sgn(qd), the sign smoothed over 1 mrad/s so the
    // command does not chatter about rest.
    const double w = friction_velocity ? (*friction_velocity)[i] : qdot[i];
    const double sgn = std::clamp(w / 1e-3, -1.0, 1.0);
    tau[i] += m->dof_damping[i] * qdot[i] + m->dof_frictionloss[i] * sgn;
  }
  return tau;
}

Eigen::MatrixXd joint_space_inertia(const mjModel* m, mjData* d, const Eigen::VectorXd& q) {
  Eigen::Map<Eigen::VectorXd>(d->qpos, m->nq) = q;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_crb(m, d);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M(m->nv, m->nv);
  mj_fullM(m, M.data(), d->qM);
  return M;
}

Eigen::VectorXd posture_weights(const mjModel* m, const Eigen::VectorXd& rest) {
  if (rest.size() != m->nv || m->nq != m->nv)
    throw std::invalid_argument("posture_weights: the rest posture needs one entry per joint of a hinge/slide chain");
  const DataPtr data = make_data(m);
  const Eigen::VectorXd inertia = joint_space_inertia(m, data.get(), rest).diagonal();
  Eigen::VectorXd w(m->nv);
  for (int i = 0; i < m->nv; ++i) {
    const int j = m->dof_jntid[i];
    const double half_range = m->jnt_limited[j] ? 0.5 * (m->jnt_range[2 * j + 1] - m->jnt_range[2 * j]) : M_PI;
    w[i] = inertia[i] / inertia.mean() / (half_range * half_range);
  }
  return w;
}

Eigen::VectorXd coriolis_product(const mjModel* m, mjData* d, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const int nv = m->nv;
  Eigen::Map<Eigen::VectorXd>(d->qpos, m->nq) = q;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  Eigen::VectorXd plus(nv), minus(nv);
  Eigen::Map<Eigen::VectorXd>(d->qvel, nv) = a + b;
  mj_comVel(m, d);
  mj_rne(m, d, 0, plus.data());  // c(q, a + b) + g(q)
  Eigen::Map<Eigen::VectorXd>(d->qvel, nv) = a - b;
  mj_comVel(m, d);
  mj_rne(m, d, 0, minus.data());  // c(q, a - b) + g(q)
  return (plus - minus) / 4;
}

}  // namespace armsim
