// The recursive Newton-Euler torques of MuJoCo's mj_rne and their exact derivatives in the joint
// positions and speeds, for kinematic trees of hinge and slide joints.
//
//   tau(q, v, a) = M(q) a + c(q, v) + g(q)      (mj_rne with flg_acc = 1: no damping, no friction)
//
// Everything is computed from MuJoCo's own com-based quantities at one kinematics: the dof axes
// d->cdof (nv x 6) and the body inertias d->cinert (nbody x 10), as mj_kinematics + mj_comPos
// leave them (and as mj_step leaves them, at the state it stepped from). No MuJoCo call is made,
// so a caller that keeps these 6 nv + 10 nbody numbers can differentiate later without
// recomputing the kinematics.
//
// Why this is exact: moving q_j by dq rigidly moves the subtree that joint j carries with the
// unit twist S_j = cdof_j, so every motion vector m, force vector f and inertia I of that subtree,
// expressed at a fixed point, changes by S_j x m, S_j x* f and S_j x* I - I S_j x, while what lies
// above joint j stays. Differentiating the two RNE passes with these rules (and Jacobi's identity)
// gives d tau / d q_j in closed form from the base pass; the speeds enter the passes
// polynomially, which gives d tau / d v_j. Each direction costs O(bodies below joint j).
// MuJoCo moves its com-based reference point with q, but the torques do not depend on where
// the spatial vectors are expressed, so the derivative at a fixed point is the derivative.
// Tests: tau equals mj_rne, and both derivatives equal central differences of mj_rne through
// mj_kinematics, mj_comPos and mj_comVel, on the shipped arms and on trees with several joints
// per body and slides.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <vector>

namespace armsim {

class RneDerivatives {
 public:
  // The topology and gravity of `m`; std::invalid_argument unless every joint is a hinge or a
  // slide (then nq = nv).
  explicit RneDerivatives(const mjModel* m);

  int dofs() const { return nv_; }

  // tau (nv) at v, a (nv) from cdof (nv x 6, as in mjData) and cinert (nbody x 10). dtau_dq and
  // dtau_dv (nv x nv, already of that size) are filled when non-null. Sizes are checked.
  void compute(const mjtNum* cdof, const mjtNum* cinert, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
               Eigen::VectorXd& tau, Eigen::MatrixXd* dtau_dq, Eigen::MatrixXd* dtau_dv);

 private:
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  // Column j of d tau / d q and of d tau / d v (each when non-null, nv entries) from the base
  // pass, in closed form over the subtree that dof j carries (see the .cc).
  void tangent(int j, const mjtNum* cdof, const mjtNum* cinert, double* dq, double* dv);

  int nv_, nbody_;
  std::vector<int> parent_, dof_body_, body_dofadr_, body_dofnum_;
  std::vector<std::vector<char>> in_subtree_;  // [root][b]: b is root or below it
  Vec6 world_acc_;                             // [0; -gravity]
  // Base pass (per body): velocity, acceleration, h = I cvel, the body's force and its subtree's;
  // per dof: the running velocity and acceleration before it.
  std::vector<Vec6> cvel_, cacc_, momentum_, force_, subtree_force_, vel_before_, acc_before_;
  std::vector<Vec6> dforce_, dforce_v_;  // tangent scratch (per body): sums of d f below, for q_j and v_j
};

}  // namespace armsim
