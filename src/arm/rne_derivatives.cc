#include <armsim/arm/rne_derivatives.h>

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <stdexcept>

namespace armsim {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec3 = Eigen::Vector3d;
using ConstVec6Map = Eigen::Map<const Vec6>;

// MuJoCo's spatial algebra, [rotation; translation] (mju_crossMotion, mju_crossForce,
// mju_mulInertVec in engine_util_spatial.c).
[[gnu::always_inline]] inline Vec6 cross_motion(const Vec6& a, const Vec6& b) {
  Vec6 r;
  const Vec3 w = a.head<3>(), u = b.head<3>();
  r.head<3>() = w.cross(u);
  r.tail<3>() = w.cross(Vec3(b.tail<3>())) + Vec3(a.tail<3>()).cross(u);
  return r;
}

[[gnu::always_inline]] inline Vec6 cross_force(const Vec6& a, const Vec6& f) {
  Vec6 r;
  const Vec3 w = a.head<3>(), ff = f.tail<3>();
  r.head<3>() = w.cross(Vec3(f.head<3>())) + Vec3(a.tail<3>()).cross(ff);
  r.tail<3>() = w.cross(ff);
  return r;
}

// cinert = (Ixx, Iyy, Izz, Ixy, Ixz, Iyz, h = mass * (com - point), mass):
// I x = [I w + h x v; mass v - h x w].
[[gnu::always_inline]] inline Vec6 inertia_times(const mjtNum* i, const Vec6& x) {
  Vec6 r;
  r[0] = i[0] * x[0] + i[3] * x[1] + i[4] * x[2] - i[8] * x[4] + i[7] * x[5];
  r[1] = i[3] * x[0] + i[1] * x[1] + i[5] * x[2] + i[8] * x[3] - i[6] * x[5];
  r[2] = i[4] * x[0] + i[5] * x[1] + i[2] * x[2] - i[7] * x[3] + i[6] * x[4];
  r[3] = i[8] * x[1] - i[7] * x[2] + i[9] * x[3];
  r[4] = i[6] * x[2] - i[8] * x[0] + i[9] * x[4];
  r[5] = i[7] * x[0] - i[6] * x[1] + i[9] * x[5];
  return r;
}

}  // namespace

RneDerivatives::RneDerivatives(const mjModel* m) : nv_(m->nv), nbody_(m->nbody) {
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE)
      throw std::invalid_argument(fmt::format("RneDerivatives: joint {} is neither a hinge nor a slide", j));
  parent_.assign(m->body_parentid, m->body_parentid + nbody_);
  dof_body_.assign(m->dof_bodyid, m->dof_bodyid + nv_);
  body_dofadr_.assign(m->body_dofadr, m->body_dofadr + nbody_);
  body_dofnum_.assign(m->body_dofnum, m->body_dofnum + nbody_);
  in_subtree_.assign(nbody_, std::vector<char>(nbody_, 0));
  for (int b = 0; b < nbody_; ++b)
    for (int a = b; ; a = parent_[a]) {  // b and its ancestors each have b below them
      in_subtree_[a][b] = 1;
      if (a == 0) break;
    }
  world_acc_.setZero();
  if (!(m->opt.disableflags & mjDSBL_GRAVITY)) world_acc_.tail<3>() = -Eigen::Map<const Vec3>(m->opt.gravity);
  for (auto* v : {&cvel_, &cacc_, &momentum_, &force_, &subtree_force_, &dforce_, &dforce_v_}) v->assign(nbody_, Vec6::Zero());
  vel_before_.assign(nv_, Vec6::Zero());
  acc_before_.assign(nv_, Vec6::Zero());
}

void RneDerivatives::compute(const mjtNum* cdof, const mjtNum* cinert, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                             Eigen::VectorXd& tau, Eigen::MatrixXd* dtau_dq, Eigen::MatrixXd* dtau_dv) {
  if (v.size() != nv_ || a.size() != nv_ || tau.size() != nv_ || (dtau_dq && (dtau_dq->rows() != nv_ || dtau_dq->cols() != nv_)) ||
      (dtau_dv && (dtau_dv->rows() != nv_ || dtau_dv->cols() != nv_)))
    throw std::invalid_argument(fmt::format("RneDerivatives::compute: v, a, tau need {} entries and the derivatives {} x {}", nv_,
                                            nv_, nv_));
  // Base pass, as mj_comVel and mj_rne (cdof_dot = velocity before the dof x cdof).
  cvel_[0].setZero();
  cacc_[0] = world_acc_;
  for (int b = 1; b < nbody_; ++b) {
    Vec6 vel = cvel_[parent_[b]], acc = cacc_[parent_[b]];
    for (int k = body_dofadr_[b]; k < body_dofadr_[b] + body_dofnum_[b]; ++k) {
      const ConstVec6Map s(cdof + 6 * k);
      vel_before_[k] = vel;
      acc_before_[k] = acc;
      vel += s * v[k];
      acc += cross_motion(vel_before_[k], s) * v[k] + s * a[k];  // cdof_dot v + cdof a
    }
    cvel_[b] = vel;
    cacc_[b] = acc;
    momentum_[b] = inertia_times(cinert + 10 * b, vel);
    force_[b] = inertia_times(cinert + 10 * b, acc) + cross_force(vel, momentum_[b]);
  }
  for (int b = 0; b < nbody_; ++b) subtree_force_[b] = force_[b];
  for (int b = nbody_ - 1; b > 0; --b)
    if (parent_[b]) subtree_force_[parent_[b]] += subtree_force_[b];
  for (int k = 0; k < nv_; ++k) tau[k] = ConstVec6Map(cdof + 6 * k).dot(subtree_force_[dof_body_[k]]);

  if (dtau_dq || dtau_dv)
    for (int j = 0; j < nv_; ++j)
      tangent(j, cdof, cinert, dtau_dq ? dtau_dq->col(j).data() : nullptr, dtau_dv ? dtau_dv->col(j).data() : nullptr);
}

// Direction j, root body r (dof j's), V0 and A0 the velocity and acceleration before dof j.
// Position: the subtree of r turns with S = cdof_j while V0, A0 stay, so (Jacobi's identity)
//   d cvel_b = S x (cvel_b - V0),  d cacc_b = S x (cacc_b - A0) - (S x V0) x (cvel_b - V0),
//   d f_b = S x* f_b + R_b,  R_b = -I_b (S x A0 + (S x V0) x (cvel_b - V0)) - (S x V0) x* h_b - cvel_b x* I_b (S x V0).
// A dof that turns as well gets d tau_k = cdof_k . (sum of R below it) (its S x terms cancel);
// the others above it get cdof_k . (S x* F_r + sum of R below r).
// Speed: d cvel_b = S,  d cacc_b = S x cvel_b - 2 S x V0,  d f_b = I_b d cacc_b + S x* h_b + cvel_b x* I_b S.
void RneDerivatives::tangent(int j, const mjtNum* cdof, const mjtNum* cinert, double* dq, double* dv) {
  const int root = dof_body_[j];
  const std::vector<char>& below = in_subtree_[root];
  const ConstVec6Map S(cdof + 6 * j);
  const Vec6& V0 = vel_before_[j];
  const Vec6 u = cross_motion(S, V0);
  const Vec6 alpha = cross_motion(S, acc_before_[j]) - cross_motion(u, V0);  // the per-body u x (-V0) folded in
  for (int b = root; b < nbody_; ++b) {
    if (!below[b]) continue;
    const mjtNum* I = cinert + 10 * b;
    const Vec6& vel = cvel_[b];
    const Vec6& h = momentum_[b];
    if (dq) dforce_[b] = -inertia_times(I, alpha + cross_motion(u, vel)) - cross_force(u, h) - cross_force(vel, inertia_times(I, u));
    if (dv) dforce_v_[b] = inertia_times(I, cross_motion(S, vel) - 2 * u) + cross_force(S, h) + cross_force(vel, inertia_times(I, Vec6(S)));
  }
  for (int b = nbody_ - 1; b > root; --b) {
    if (!below[b]) continue;
    if (dq) dforce_[parent_[b]] += dforce_[b];
    if (dv) dforce_v_[parent_[b]] += dforce_v_[b];
  }
  const Vec6 top = dq ? Vec6(dforce_[root] + cross_force(S, subtree_force_[root])) : Vec6::Zero();  // d F above r
  for (int k = 0; k < nv_; ++k) {
    const int b = dof_body_[k];
    const ConstVec6Map s(cdof + 6 * k);
    if (below[b]) {
      if (dq) dq[k] = b != root || k > j ? s.dot(dforce_[b]) : s.dot(top);
      if (dv) dv[k] = s.dot(dforce_v_[b]);
    } else if (in_subtree_[b][root]) {  // above the subtree
      if (dq) dq[k] = s.dot(top);
      if (dv) dv[k] = s.dot(dforce_v_[root]);
    } else {
      if (dq) dq[k] = 0;
      if (dv) dv[k] = 0;
    }
  }
}

}  // namespace armsim
