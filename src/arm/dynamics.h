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

// C(q, a) b for the Christoffel factorisation of the Coriolis and centrifugal torques: the
// symmetric bilinear form whose diagonal C(q, v) v is the velocity product of RNE, obtained by
// polarisation of two RNE passes, [c(q, a + b) - c(q, a - b)] / 4 (gravity cancels). With this C,
// dM/dt - 2 C(q, qd) is skew-symmetric, which passivity-based (Slotine-Li) control relies on.
// Rigid bodies only (no friction); `data` is scratch owned by the caller.
Eigen::VectorXd coriolis_product(const mjModel* m, mjData* data, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace armsim
