// Rigid-body dynamics and joint references as free functions over a model and scratch data:
// what computed torque, the feasibility check and the tests share.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>

#include <armsim/arm/arm_kinematics.h>
#include <armsim/task/path.h>

namespace armsim {

struct JointReference {
  Eigen::VectorXd q, qdot, qddot;  // one per joint; empty before the first reference
};

// q_r = IK(x_r) (continuing from previous.q), qd_r = J^+ xd_r, qdd_r = J^+ (xdd_r - Jdot qd_r),
// J^+ the inverse of a 3-joint arm's Jacobian, else its minimum-norm least-squares inverse (on a
// redundant arm the rest posture enters through IK's null-space pull on q_r alone). Keeps
// `previous` where the reference is unreachable (it never is on a validated scene); throws
// std::runtime_error if there is no previous one.
JointReference joint_reference(const ArmKinematics& k, const PathSample& ref, const JointReference& previous);

// Nominal joint torques M(q) qdd + c(q, qd) + g(q) + Fv qd + Fd sgn(qd), from the composite-rigid-
// body inertia and recursive Newton-Euler of the controller's own model (not mj_inverse, which is
// the independent reference in the tests). `data` is scratch owned by the caller. The sign of
// dry friction is taken from `friction_velocity` when given (a controller compensates friction
// along the motion it wants, not along the creep it measures), else from qdot.
Eigen::VectorXd nominal_joint_torques(const mjModel* m, mjData* data, const Eigen::VectorXd& q,
                                      const Eigen::VectorXd& qdot, const Eigen::VectorXd& qddot,
                                      const Eigen::VectorXd* friction_velocity = nullptr);

// The joint-space inertia M(q) (joint armature included), dense.
Eigen::MatrixXd joint_space_inertia(const mjModel* m, mjData* data, const Eigen::VectorXd& q);

// Per-joint weights (1/rad^2) of a redundant arm's posture error, sum_i w_i (q_i - rest_i)^2, from
// the arm itself rather than a constant tuned on one arm:
//   w_i = (M_ii(rest) / mean_j M_jj(rest)) / h_i^2,
// M the joint-space inertia at the rest posture (the armature, Jm n^2, included) and h_i half of
// joint i's range (pi for an unlimited joint). Dividing by h_i^2 measures each joint's error as a
// fraction of how far it can go (a 10 degree error on a wrist of +-265 degrees is not one on a
// shoulder of +-45); M_ii / mean M_jj weights it by what moving that joint costs (its kinetic
// energy per squared speed, relative to the arm's average joint): among the postures that serve
// the task equally, the one that moves the cheap joints, as a minimum-energy self-motion would.
// The NMPC applies it on the hand's null space only, with a large scale (nmpc.h). Dimensionless
// on average: a joint of average inertia off by its whole half-range costs 1. Sizes from the
// model (n = m->nv); `rest` has n entries. Throws std::invalid_argument otherwise.
Eigen::VectorXd posture_weights(const mjModel* m, const Eigen::VectorXd& rest);

// C(q, a) b for the Christoffel factorisation of the Coriolis and centrifugal torques: the
// symmetric bilinear form whose diagonal C(q, v) v is the velocity product of RNE, obtained by
// polarisation of two RNE passes, [c(q, a + b) - c(q, a - b)] / 4 (gravity cancels). With this C,
// dM/dt - 2 C(q, qd) is skew-symmetric, which passivity-based (Slotine-Li) control relies on.
// Rigid bodies only (no friction); `data` is scratch owned by the caller.
Eigen::VectorXd coriolis_product(const mjModel* m, mjData* data, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace armsim
