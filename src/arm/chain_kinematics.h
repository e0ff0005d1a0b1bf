// End-effector kinematics of any serial chain of hinge joints, read once from an mjModel and
// evaluated as a product of rigid transforms (no mjData). Every function is const, thread-safe
// and, except inverse() and the returning overloads of the base class, free of heap allocation.
//
// What is read. The bodies on the path from the world to the body of site "ee": each body's
// pos/quat in its parent, each of its hinge joints' anchor (jnt_pos) and unit axis (jnt_axis) in
// the body, the joint's reference angle (qpos0: the body turns by q - qpos0, as in MuJoCo), and
// the site's pos in its body. Bodies without joints (a fixed base, links between joints, several
// bodies between two joints) are composed into fixed offsets; several joints in one body are
// applied in MuJoCo's order. q has one entry per joint of the model (njnt, joint order, which the
// loader checks to be the actuator order); a joint that is not on the site's path has a zero
// Jacobian column.
//
// Derivatives. With z_i the world axis and o_i the world anchor of joint i and p the site:
//   J_i = z_i x (p - o_i);   dJ_i/dq_k = z_a x J_b with a = min(i, k), b = max(i, k)
// (the Hessian of p is symmetric); dJ/dt is evaluated in O(n) from prefix sums of qdot_k z_k and
// suffix sums of qdot_k J_k.
//
// Inverse kinematics, inverse(p, seed): returns joint angles q with
//   - |position(q) - p| <= IkSettings::tolerance (m) when 3 or more joints move the site; with
//     fewer (a planar 2-link arm, which reaches only the points of its plane) the least-squares
//     solution is returned when its residual is <= max(tolerance, 1e-9 m), so that a point of the
//     plane computed with rounding errors still counts and one 1e-8 m beside it does not;
//   - every limited joint inside [lower + kRangeMargin, upper - kRangeMargin] (jnt_range);
//   - when more than 3 joints move the site (redundant for the 3-D position task): a posture
//     nearest the rest posture (IkSettings::rest, or the mid-range posture when rest is empty)
//     on the self-motion manifold, i.e. a local minimum of |q - rest|^2 subject to
//     position(q) = p and the stops. With a seed (along a path), Newton's method on the
//     optimality conditions is tried first: at q, with J^T = Y R (Gram-Schmidt), multipliers
//     lambda = R^-1 Y^T (q - rest) and the Lagrangian's Hessian W = I - sum_c lambda_c d^2p_c/dq^2
//     (from the Jacobian's partials above), the step dq with J dq = e and N W dq = -N (q - rest),
//     N = I - Y Y^T. It converges quadratically (a seed 1 ms back along a path: 2 steps) and is
//     kept when |e| <= min(1e-12 m, tolerance) and |N (rest - q)| <= kNullTolerance within 6
//     steps, each shorter than 0.1 rad, with N W N positive definite on the null space (a minimum)
//     and no joint reaching a stop. Otherwise (a far seed, a stop, a singularity) the searches
//     below run from the seed as if it had not been tried: after the position converges, steps
//     J^+ e + g N (rest - q), N = I - J^+ J over the joints not held at a stop, each followed by
//     Gauss-Newton steps back to the point (to 1e-14 m), are taken until the projected gradient
//     |N (rest - q)| <= kNullTolerance (g = 1, halved while a step fails to lower |q - rest|;
//     at most max_iterations of them; the position tolerance holds whenever it stops). From
//     seeds on the same branch of the self-motion manifold the answer is the same to ~1e-9 rad.
// How: from `seed` (joints() entries: the previous solution along a path) or, when the seed is
// empty, from IkSettings::rest, else the mid-range posture (0 for unlimited joints), clamped into
// the ranges, a Levenberg-Marquardt iteration on |position(q) - p|^2: damping (relative to
// |J|_F^2) lowered 10x after every successful step, down to Gauss-Newton near the solution, and
// raised 10x after a failed one; joint steps capped at 0.5 rad; steps projected on the ranges (a
// joint that would pass a stop stops at it and the others make up for it). At most
// IkSettings::max_iterations steps per start. When a start stalls short of the point, the rest
// posture, the mid-range posture and 12 fixed postures spread over the ranges are tried in turn
// (so the answer is deterministic). Empty (std::nullopt) when no start reaches the point: beyond
// the reach, reachable only beyond the stops, off the plane of a planar arm, or a non-finite p.
// The closed-form arm (arm_kinematics.h) does not go through this: it ignores seeds and ranges.
//
// Sizes are checked as in the base class (std::invalid_argument): q, qdot and a non-empty seed
// have joints() entries, J is 3 x joints(), the partials 3 x joints()^2.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

#include <armsim/arm/arm_kinematics.h>

namespace armsim {

class ChainKinematics final : public ArmKinematics {
 public:
  // The largest chain handled (the hot paths work in fixed-capacity storage).
  static constexpr int kMaxJoints = 32;
  // How far inside its stops IK keeps a limited joint (rad).
  static constexpr double kRangeMargin = 1e-9;
  // Stop criterion of the null-space pull (rad): |N (rest - q)|.
  static constexpr double kNullTolerance = 1e-10;

  // Throws std::invalid_argument naming what is missing or unsupported: no site "ee", a joint
  // that is not a hinge, more than kMaxJoints joints, no joint moving the site, a mocap body on
  // the site's path, a bad joint range, or a rest posture whose size is neither 0 nor njnt.
  ChainKinematics(const mjModel* m, const IkSettings& ik);

  int joints() const override { return n_; }
  std::string kind() const override;
  Eigen::Vector3d position(const Eigen::Ref<const Eigen::VectorXd>& q) const override;
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> J) const override;
  void jacobian_partials(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> dJ) const override;
  Eigen::Matrix3Xd jacobian_derivative(const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdot) const override;
  std::optional<Eigen::VectorXd> inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& seed) const override;
  using ArmKinematics::jacobian;
  // position(q), jacobian(q, J) and, when dJ is non-null, jacobian_partials(q, *dJ) (the same
  // values, bit for bit) from one forward pass: what a cost of the end effector's position and
  // velocity needs per state (the NMPC's stage cost).
  void position_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& p,
                         Eigen::Ref<Eigen::Matrix3Xd> J, Eigen::Ref<Eigen::Matrix3Xd>* dJ) const;

  // What one inverse() call did (diagnostics and tests).
  struct IkStats {
    int position_steps = 0;  // Levenberg-Marquardt / Gauss-Newton steps, rejected ones included
    int null_steps = 0;      // redundant arms: Newton iterations (evaluations at a posture), null-space
                             // step evaluations and the steps back to p
    int restarts = 0;        // starts tried after the first
  };
  std::optional<Eigen::VectorXd> inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& seed, IkStats* stats) const;

  // Joints moving the site (those on its path).
  int moving() const { return static_cast<int>(links_); }
  // The range IK keeps joint i in, before the margin (-inf / +inf when unlimited).
  double lower(int i) const { return lower_[i]; }
  double upper(int i) const { return upper_[i]; }

  // Fixed-capacity vectors and 3 x n matrices of the hot paths (no heap).
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
  using Mat3X = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxJoints>;

 private:
  // A fixed offset then a hinge: the frame at the joint's anchor, turned so that the joint's axis
  // is its z axis, is the previous such frame after its joint's rotation times (R, t); the joint
  // then turns it about z by q[joint] - q0.
  struct Link {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    int joint;
    double q0;
  };
  // Site position p and, per link, the world axis z and anchor o.
  void forward(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& p, Mat3X* z, Mat3X* o) const;
  // p, z and the Jacobian columns J by link.
  void jacobian_columns(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& p, Mat3X& z, Mat3X& J) const;
  void check_columns(const Eigen::Ref<Eigen::Matrix3Xd>& M, int cols, const char* what) const;
  // The by-link columns (of jacobian_columns) into the by-joint J (3 x n) and partials (3 x n^2).
  void scatter_jacobian(const Mat3X& Jl, Eigen::Ref<Eigen::Matrix3Xd> J) const;
  void scatter_partials(const Mat3X& z, const Mat3X& Jl, Eigen::Ref<Eigen::Matrix3Xd> dJ) const;

  Vec clamp(const Vec& q) const;  // into the ranges, kRangeMargin inside
  Vec start_posture(const Eigen::VectorXd& seed) const;
  double accept_tolerance() const;
  // A damped least-squares step (damping mu, m^2) for e = p - position(q), projected on the
  // stops (a joint that would pass one stops at it and the others make up for it); with
  // `null_target`, plus gain N (target - q), whose norm before the gain goes to *null_norm.
  Vec step(const Vec& q, const Eigen::Vector3d& e, double mu, const Vec* null_target, double gain,
           double* null_norm) const;
  // Levenberg-Marquardt from q (damping lambda |J|_F^2 to begin with) until |position - p| <=
  // goal or no progress; true when q reaches p within the promised tolerance.
  bool solve_position(const Eigen::Vector3d& p, Vec& q, double lambda, double goal, int& iterations) const;
  // Null-space steps toward the rest posture, each followed by steps back to p.
  void pull_to_rest(const Eigen::Vector3d& p, Vec& q, int& iterations) const;
  // Newton's method on the optimality conditions of min |q - rest|^2 s.t. position(q) = p from q;
  // true (q replaced) when it converged with every joint inside its stops.
  bool newton_to_rest(const Eigen::Vector3d& p, Vec& q, int& iterations) const;
  template <int M>  // M = links_ (fixed-size arithmetic) or Eigen::Dynamic
  bool newton_to_rest_sized(const Eigen::Vector3d& p, Vec& q, int& iterations) const;

  int n_ = 0;
  std::array<Link, kMaxJoints> link_;
  size_t links_ = 0;
  Eigen::Vector3d p_end_ = Eigen::Vector3d::Zero();  // the site in the last link's turned frame
  Vec lower_, upper_;
  Vec rest_;  // clamped into the ranges; empty when none was given
  Vec mid_;   // mid-range of limited joints, 0 for the others
  double tolerance_;
  int max_iterations_;
};

}  // namespace armsim
