#include <armsim/arm/chain_kinematics.h>

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace armsim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string joint_name(const mjModel* m, int j) {
  const char* name = mj_id2name(m, mjOBJ_JOINT, j);
  return name ? fmt::format("'{}'", name) : fmt::format("#{}", j);
}

Eigen::Vector3d vec3(const mjtNum* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

Eigen::Matrix3d rotation(const mjtNum* quat) {  // MuJoCo's (w, x, y, z)
  return Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3]).normalized().toRotationMatrix();
}

// A rotation turning the z axis onto the unit vector u (the identity when u is z).
Eigen::Matrix3d z_onto(const Eigen::Vector3d& u) {
  if (u == Eigen::Vector3d::UnitZ()) return Eigen::Matrix3d::Identity();
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), u).toRotationMatrix();
}

// LM damping, relative to |J|_F^2: the first, the smallest (Gauss-Newton) and the largest tried.
constexpr double kLambdaStart = 1e-6;
constexpr double kLambdaMin = 1e-15;
constexpr double kLambdaMax = 1e8;
// A step shorter than this (rad) makes no further progress.
constexpr double kTinyStep = 1e-13;
// The longest joint step of the position search (rad).
constexpr double kMaxStep = 0.5;
// Position error the null-space steps return to before comparing postures (m): far below the
// tolerance, so that the comparison sees the pull and not the slack of the tolerance.
constexpr double kPolish = 1e-14;
// Starts spread over the joint ranges, tried after the seed, rest and mid-range postures fail.
constexpr int kSpreadStarts = 12;
// Newton's method on the optimality conditions (redundant arms, from the seed): the most
// iterations, the longest joint step it may take (rad; a longer one means the seed is not near a
// solution and the damped searches take over), and the position error it converges to (m).
constexpr int kNewtonIterations = 6;
constexpr double kNewtonMaxStep = 0.1;
constexpr double kNewtonGoal = 1e-12;

}  // namespace

ChainKinematics::ChainKinematics(const mjModel* m, const IkSettings& ik)
    : tolerance_(ik.tolerance), max_iterations_(ik.max_iterations) {
  if (!m) throw std::invalid_argument("ChainKinematics: no model");
  const int site = mj_name2id(m, mjOBJ_SITE, "ee");
  if (site < 0) throw std::invalid_argument("model has no site 'ee'");
  if (m->njnt < 1) throw std::invalid_argument("model has no joints");
  if (m->njnt > kMaxJoints)
    throw std::invalid_argument(
        fmt::format("model has {} joints; the chain kinematics handle at most {}", m->njnt, kMaxJoints));
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] != mjJNT_HINGE)
      throw std::invalid_argument("joint " + joint_name(m, j) + ": the chain kinematics handle hinge joints only");
  if (!(tolerance_ > 0) || !std::isfinite(tolerance_))
    throw std::invalid_argument(fmt::format("IK tolerance must be finite and > 0 (got {})", tolerance_));
  if (max_iterations_ < 1) throw std::invalid_argument("IK max_iterations must be >= 1");
  n_ = m->njnt;

  // The bodies from the world down to the site's, then the fixed offsets and hinges along them.
  std::vector<int> path;
  for (int b = m->site_bodyid[site]; b > 0; b = m->body_parentid[b]) {
    if (m->body_mocapid[b] >= 0)
      throw std::invalid_argument(fmt::format("body '{}' of the end-effector's chain is a mocap body",
                                              mj_id2name(m, mjOBJ_BODY, b) ? mj_id2name(m, mjOBJ_BODY, b) : "?"));
    path.push_back(b);
  }
  std::reverse(path.begin(), path.end());
  std::array<Eigen::Vector3d, kMaxJoints> axes;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // the offset accumulated since the last hinge
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (int b : path) {
    t += R * vec3(m->body_pos + 3 * b);
    R = R * rotation(m->body_quat + 4 * b);
    for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      const Eigen::Vector3d anchor = vec3(m->jnt_pos + 3 * j);
      Link& l = link_[links_++];
      l.R = R;
      l.t = t + R * anchor;
      axes[links_ - 1] = vec3(m->jnt_axis + 3 * j).normalized();
      l.joint = j;
      l.q0 = m->qpos0[m->jnt_qposadr[j]];
      R.setIdentity();
      t = -anchor;
    }
  }
  if (links_ == 0) throw std::invalid_argument("no joint moves site 'ee' (it is not below any joint)");
  p_end_ = t + R * vec3(m->site_pos + 3 * site);
  // Each joint's frame turned so that its axis is z (R u = R S z with S z = u): then the joint's
  // rotation is a plane rotation of two columns, S^T carried into the next offset.
  Eigen::Matrix3d S_prev = Eigen::Matrix3d::Identity();
  for (size_t i = 0; i < links_; ++i) {
    const Eigen::Matrix3d S = z_onto(axes[i]);
    link_[i].R = S_prev.transpose() * link_[i].R * S;
    link_[i].t = S_prev.transpose() * link_[i].t;
    S_prev = S;
  }
  p_end_ = S_prev.transpose() * p_end_;

  lower_.setConstant(n_, -kInf);
  upper_.setConstant(n_, kInf);
  mid_.setZero(n_);
  for (int j = 0; j < n_; ++j) {
    if (!m->jnt_limited[j]) continue;
    lower_[j] = m->jnt_range[2 * j];
    upper_[j] = m->jnt_range[2 * j + 1];
    if (!(std::isfinite(lower_[j]) && std::isfinite(upper_[j]) && upper_[j] - lower_[j] > 4 * kRangeMargin))
      throw std::invalid_argument(fmt::format("joint {}: range must be finite with lower < upper (got {} {})",
                                              joint_name(m, j), lower_[j], upper_[j]));
    mid_[j] = 0.5 * (lower_[j] + upper_[j]);
  }
  if (ik.rest.size() != 0) {
    if (ik.rest.size() != n_)
      throw std::invalid_argument(
          fmt::format("IK rest posture: {} entries for an arm of {} joints", ik.rest.size(), n_));
    if (!ik.rest.allFinite()) throw std::invalid_argument("IK rest posture: entries must be finite");
    rest_ = clamp(ik.rest);
  }
}

std::string ChainKinematics::kind() const { return fmt::format("serial chain of {} hinge joints", n_); }

void ChainKinematics::forward(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& p, Mat3X* z,
                              Mat3X* o) const {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < links_; ++i) {
    const Link& l = link_[i];
    x += R * l.t;
    R = R * l.R;
    if (z) z->col(i) = R.col(2);
    if (o) o->col(i) = x;
    // R Rz(angle): the first two columns turn.
    const double angle = q[l.joint] - l.q0, c = std::cos(angle), s = std::sin(angle);
    const Eigen::Vector3d c0 = R.col(0);
    R.col(0) = c * c0 + s * R.col(1);
    R.col(1) = c * R.col(1) - s * c0;
  }
  p = x + R * p_end_;
}

void ChainKinematics::jacobian_columns(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& p, Mat3X& z,
                                       Mat3X& J) const {
  Mat3X o(3, links_);
  z.resize(3, links_);
  J.resize(3, links_);
  forward(q, p, &z, &o);
  for (size_t i = 0; i < links_; ++i) J.col(i) = z.col(i).cross(p - o.col(i));
}

void ChainKinematics::check_columns(const Eigen::Ref<Eigen::Matrix3Xd>& M, int cols, const char* what) const {
  if (M.cols() != cols)
    throw std::invalid_argument(
        fmt::format("{}: 3 x {} for an arm of {} joints (need 3 x {})", what, M.cols(), n_, cols));
}

Eigen::Vector3d ChainKinematics::position(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_size(q, "q");
  Eigen::Vector3d p;
  forward(q, p, nullptr, nullptr);
  return p;
}

void ChainKinematics::scatter_jacobian(const Mat3X& Jl, Eigen::Ref<Eigen::Matrix3Xd> J) const {
  J.setZero();
  for (size_t i = 0; i < links_; ++i) J.col(link_[i].joint) = Jl.col(i);
}

void ChainKinematics::scatter_partials(const Mat3X& z, const Mat3X& Jl, Eigen::Ref<Eigen::Matrix3Xd> dJ) const {
  dJ.setZero();
  // d J_a / d q_b = z_min(a,b) x J_max(a,b) along the chain (links in path order).
  for (size_t a = 0; a < links_; ++a)
    for (size_t b = a; b < links_; ++b) {
      const Eigen::Vector3d h = z.col(a).cross(Jl.col(b));
      const int ja = link_[a].joint, jb = link_[b].joint;
      dJ.col(jb * n_ + ja) = h;  // dJ_a / dq_b
      dJ.col(ja * n_ + jb) = h;  // dJ_b / dq_a
    }
}

void ChainKinematics::jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> J) const {
  check_size(q, "q");
  check_columns(J, n_, "Jacobian");
  Eigen::Vector3d p;
  Mat3X z, Jl;
  jacobian_columns(q, p, z, Jl);
  scatter_jacobian(Jl, J);
}

void ChainKinematics::jacobian_partials(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        Eigen::Ref<Eigen::Matrix3Xd> dJ) const {
  check_size(q, "q");
  check_columns(dJ, n_ * n_, "Jacobian partials");
  Eigen::Vector3d p;
  Mat3X z, J;
  jacobian_columns(q, p, z, J);
  scatter_partials(z, J, dJ);
}

void ChainKinematics::position_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Vector3d& p,
                                        Eigen::Ref<Eigen::Matrix3Xd> J, Eigen::Ref<Eigen::Matrix3Xd>* dJ) const {
  check_size(q, "q");
  check_columns(J, n_, "Jacobian");
  if (dJ) check_columns(*dJ, n_ * n_, "Jacobian partials");
  Mat3X z, Jl;
  jacobian_columns(q, p, z, Jl);  // the same p as forward() alone
  scatter_jacobian(Jl, J);
  if (dJ) scatter_partials(z, Jl, *dJ);
}

Eigen::Matrix3Xd ChainKinematics::jacobian_derivative(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                      const Eigen::Ref<const Eigen::VectorXd>& qdot) const {
  check_size(q, "q");
  check_size(qdot, "qdot");
  Eigen::Vector3d p;
  Mat3X z, J;
  jacobian_columns(q, p, z, J);
  // dJ_i/dt = (sum_{k<i} qdot_k z_k) x J_i + z_i x (sum_{k>=i} qdot_k J_k).
  Mat3X suffix(3, links_);
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  for (size_t i = links_; i-- > 0;) {
    v += qdot[link_[i].joint] * J.col(i);
    suffix.col(i) = v;
  }
  Eigen::Matrix3Xd out = Eigen::Matrix3Xd::Zero(3, n_);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < links_; ++i) {
    out.col(link_[i].joint) = w.cross(J.col(i)) + z.col(i).cross(suffix.col(i));
    w += qdot[link_[i].joint] * z.col(i);
  }
  return out;
}

// ---- inverse kinematics ---------------------------------------------------------------------

ChainKinematics::Vec ChainKinematics::clamp(const Vec& q) const {
  Vec out = q;
  for (int j = 0; j < n_; ++j)
    if (std::isfinite(lower_[j])) out[j] = std::clamp(q[j], lower_[j] + kRangeMargin, upper_[j] - kRangeMargin);
  return out;
}

ChainKinematics::Vec ChainKinematics::start_posture(const Eigen::VectorXd& seed) const {
  if (seed.size() != 0) return clamp(seed);
  if (rest_.size() != 0) return rest_;
  return mid_;
}

double ChainKinematics::accept_tolerance() const { return links_ >= 3 ? tolerance_ : std::max(tolerance_, 1e-9); }

ChainKinematics::Vec ChainKinematics::step(const Vec& q, const Eigen::Vector3d& e, double mu, const Vec* null_target,
                                           double gain, double* null_norm) const {
  Eigen::Vector3d p;
  Mat3X z, J;
  jacobian_columns(q, p, z, J);
  const int m = static_cast<int>(links_);
  // Per link: held at a stop (its displacement fixed to reach the stop) or free.
  std::array<bool, kMaxJoints> held{};
  Vec d = Vec::Zero(m);  // the step, by link
  double nn = 0;
  mu = std::max(mu, 1e-15 * std::max(J.squaredNorm(), 1e-300));  // keeps the systems regular at a singularity
  for (int pass = 0; pass <= m; ++pass) {
    Mat3X Jf = J;
    Eigen::Vector3d r = e;
    for (int i = 0; i < m; ++i)
      if (held[i]) {
        r -= J.col(i) * d[i];
        Jf.col(i).setZero();
      }
    Vec df(m);
    const Eigen::Matrix3d JJt = Jf * Jf.transpose();
    if (m <= 3) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> A = Jf.transpose() * Jf;
      A.diagonal().array() += mu;
      df = A.ldlt().solve(Jf.transpose() * r);
    } else {
      Eigen::Matrix3d A = JJt;
      A.diagonal().array() += mu;
      df = Jf.transpose() * A.ldlt().solve(r);
      if (null_target) {
        Vec g(m);
        for (int i = 0; i < m; ++i) g[i] = held[i] ? 0.0 : (*null_target)[link_[i].joint] - q[link_[i].joint];
        // N g = g - J^+ J g over the free joints, J^+ = J^T (J J^T)^-1 (regularised at a singularity).
        Eigen::Matrix3d B = JJt;
        B.diagonal().array() += 1e-14 * std::max(JJt.trace(), 1e-300);
        const Vec ng = g - Jf.transpose() * B.ldlt().solve(Jf * g);
        nn = ng.norm();
        df += gain * ng;
      }
    }
    bool changed = false;
    for (int i = 0; i < m; ++i) {
      if (held[i]) continue;
      const int j = link_[i].joint;
      if (!std::isfinite(lower_[j])) {
        d[i] = df[i];
        continue;
      }
      const double lo = lower_[j] + kRangeMargin, hi = upper_[j] - kRangeMargin, to = q[j] + df[i];
      if (to < lo || to > hi) {
        held[i] = true;
        d[i] = (to < lo ? lo : hi) - q[j];
        changed = true;
      } else {
        d[i] = df[i];
      }
    }
    if (!changed) break;
  }
  if (null_norm) *null_norm = nn;
  Vec out = Vec::Zero(n_);
  for (int i = 0; i < m; ++i) out[link_[i].joint] = d[i];
  return out;
}

bool ChainKinematics::solve_position(const Eigen::Vector3d& p, Vec& q, double lambda, double goal,
                                     int& iterations) const {
  Eigen::Vector3d x;
  forward(q, x, nullptr, nullptr);
  Eigen::Vector3d e = p - x;
  double err = e.norm();
  const int budget = iterations + max_iterations_;
  while (err > goal && iterations < budget) {
    Eigen::Vector3d pp;
    Mat3X z, J;
    jacobian_columns(q, pp, z, J);
    const double scale = std::max(J.squaredNorm(), 1e-300);
    Vec dq = step(q, e, lambda * scale, nullptr, 0.0, nullptr);
    // A trust region in joint space: far from the point, long Gauss-Newton steps would throw the
    // joints against their stops, where the search stalls.
    const double longest = dq.lpNorm<Eigen::Infinity>();
    if (longest > kMaxStep) dq *= kMaxStep / longest;
    const Vec q_new = clamp(q + dq);
    ++iterations;
    Eigen::Vector3d x_new;
    forward(q_new, x_new, nullptr, nullptr);
    const Eigen::Vector3d e_new = p - x_new;
    const double err_new = e_new.norm();
    if (err_new < err) {
      const double moved = (q_new - q).norm();
      q = q_new;
      e = e_new;
      err = err_new;
      lambda = std::max(lambda * 0.1, kLambdaMin);
      if (moved < kTinyStep) break;  // stationary: a least-squares minimum (planar arm) or a stall
    } else {
      lambda *= 10;
      if (lambda > kLambdaMax) break;
    }
  }
  return err <= accept_tolerance();
}

void ChainKinematics::pull_to_rest(const Eigen::Vector3d& p, Vec& q, int& iterations) const {
  const Vec& target = rest_.size() != 0 ? rest_ : mid_;
  {
    Vec polished = q;
    if (solve_position(p, polished, kLambdaMin, kPolish, iterations)) q = polished;
  }
  double gain = 1.0;
  // The step J^+ e + gain N (target - q) at x (projected on the stops) and |N (target - q)|.
  auto null_step = [&](const Vec& x, Vec& dq) {
    Eigen::Vector3d px;
    forward(x, px, nullptr, nullptr);
    double norm = 0;
    dq = step(x, p - px, 0.0, &target, gain, &norm);
    ++iterations;
    return norm;
  };
  Vec dq;
  double null_norm = null_step(q, dq), cost = (q - target).squaredNorm();
  for (int it = 0; it < max_iterations_ && null_norm > kNullTolerance; ++it) {
    Vec q_try = clamp(q + dq);
    if (solve_position(p, q_try, kLambdaMin, kPolish, iterations)) {
      Vec dq_try;
      const double null_try = null_step(q_try, dq_try), cost_try = (q_try - target).squaredNorm();
      // Progress: a lower cost, or, where the cost no longer resolves it (|N g|^2 below its
      // rounding), a smaller projected gradient.
      const double resolution = 1e-13 * (1 + cost);
      if (cost_try < cost - resolution || (cost_try <= cost + resolution && null_try < null_norm)) {
        q = q_try;
        cost = cost_try;
        null_norm = null_try;
        dq = dq_try;
        if (gain < 1) {
          gain = std::min(1.0, 2 * gain);
          null_norm = null_step(q, dq);
        }
        continue;
      }
    }
    // The self-motion manifold curves away from the tangent step: a shorter one.
    gain *= 0.5;
    if (gain < 1e-3) return;
    null_norm = null_step(q, dq);
  }
}

template <int M>
bool ChainKinematics::newton_to_rest_sized(const Eigen::Vector3d& p, Vec& q, int& iterations) const {
  // Storage of M link entries: fixed-size when M is, else of capacity kMaxJoints.
  constexpr int kCap = M == Eigen::Dynamic ? kMaxJoints : M;
  using VecM = Eigen::Matrix<double, M, 1, 0, kCap, 1>;
  using MatM3 = Eigen::Matrix<double, M, 3, 0, kCap, 3>;
  using Mat3M = Eigen::Matrix<double, 3, M, 0, 3, kCap>;
  using MatMM = Eigen::Matrix<double, M, M, 0, kCap, kCap>;
  const Vec& target = rest_.size() != 0 ? rest_ : mid_;
  const int m = static_cast<int>(links_);
  const double goal = std::min(kNewtonGoal, tolerance_);
  Vec x = q;
  for (int it = 0;; ++it) {
    Eigen::Vector3d f;
    Mat3X zl, Jl;
    jacobian_columns(x, f, zl, Jl);
    ++iterations;
    const Mat3M z = zl, J = Jl;
    const Eigen::Vector3d e = p - f;
    VecM g(m);  // the gradient of |q - target|^2 / 2, by link
    for (int i = 0; i < m; ++i) g[i] = x[link_[i].joint] - target[link_[i].joint];
    // J^T = Y R, Y orthonormal (m x 3), R upper triangular: Gram-Schmidt, each column
    // orthogonalised twice. N = I - Y Y^T projects on the null space of J.
    MatM3 Y(m, 3);
    Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
    const double scale = J.norm();
    for (int c = 0; c < 3; ++c) {
      VecM v = J.row(c).transpose();
      for (int pass = 0; pass < 2; ++pass)
        for (int d = 0; d < c; ++d) {
          const double r = Y.col(d).dot(v);
          R(d, c) += r;
          v -= r * Y.col(d);
        }
      R(c, c) = v.norm();
      if (!(R(c, c) > 1e-6 * scale)) return false;  // at or near a singularity
      Y.col(c) = v / R(c, c);
    }
    const Eigen::Vector3d yg = Y.transpose() * g;
    const VecM ng = g - Y * yg;  // N g
    if (e.norm() <= goal && ng.norm() <= kNullTolerance) {
      q = x;
      return true;
    }
    if (it == kNewtonIterations) return false;
    // Multipliers of min |q - target|^2 / 2 s.t. position(q) = p (least squares: J^T lambda ~ g,
    // lambda = R^-1 Y^T g) and the Lagrangian's Hessian W = I - sum_c lambda_c d^2 p_c/dq^2, whose
    // (a, b) entry, a <= b, is delta_ab - lambda . (z_a x J_b) = delta_ab - (lambda x z_a) . J_b.
    Eigen::Vector3d lambda;
    lambda[2] = yg[2] / R(2, 2);
    lambda[1] = (yg[1] - R(1, 2) * lambda[2]) / R(1, 1);
    lambda[0] = (yg[0] - R(0, 1) * lambda[1] - R(0, 2) * lambda[2]) / R(0, 0);
    MatMM W(m, m);
    for (int a = 0; a < m; ++a) {
      const Eigen::Vector3d w = lambda.cross(z.col(a));
      for (int b = a; b < m; ++b) W(a, b) = W(b, a) = (a == b ? 1.0 : 0.0) - w.dot(J.col(b));
    }
    // The Newton step dq = dy + v: J dq = e with dy = Y R^-T e in the row space, and v in the null
    // space solving N W v = -N (g + W dy), i.e. A v = -N (g + W dy) with A = N W N + Y Y^T, which
    // is positive definite exactly when the reduced Hessian Z^T W Z is (a minimum, not another
    // stationary point of the cost on the self-motion manifold).
    Eigen::Vector3d ya;
    ya[0] = e[0] / R(0, 0);
    ya[1] = (e[1] - R(0, 1) * ya[0]) / R(1, 1);
    ya[2] = (e[2] - R(0, 2) * ya[0] - R(1, 2) * ya[1]) / R(2, 2);
    const VecM dy = Y * ya;
    MatMM NW = W;
    NW.noalias() -= Y * (Y.transpose() * W);
    MatMM A = NW;
    A.noalias() -= (NW * Y) * Y.transpose();
    A.noalias() += Y * Y.transpose();
    const Eigen::LLT<MatMM> llt(A);
    if (llt.info() != Eigen::Success) return false;
    VecM rhs = ng;
    rhs.noalias() += NW * dy;
    const VecM dq = dy - llt.solve(rhs);
    if (!dq.allFinite() || dq.template lpNorm<Eigen::Infinity>() > kNewtonMaxStep) return false;
    for (int i = 0; i < m; ++i) {
      const int j = link_[i].joint;
      x[j] += dq[i];
      if (std::isfinite(lower_[j]) && (x[j] < lower_[j] + kRangeMargin || x[j] > upper_[j] - kRangeMargin))
        return false;  // a stop is in the way: the projected steps handle it
    }
  }
}

bool ChainKinematics::newton_to_rest(const Eigen::Vector3d& p, Vec& q, int& iterations) const {
  switch (links_) {  // the common sizes in fixed-size arithmetic
    case 4: return newton_to_rest_sized<4>(p, q, iterations);
    case 5: return newton_to_rest_sized<5>(p, q, iterations);
    case 6: return newton_to_rest_sized<6>(p, q, iterations);
    case 7: return newton_to_rest_sized<7>(p, q, iterations);
    default: return newton_to_rest_sized<Eigen::Dynamic>(p, q, iterations);
  }
}

std::optional<Eigen::VectorXd> ChainKinematics::inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& seed) const {
  return inverse(p, seed, nullptr);
}

std::optional<Eigen::VectorXd> ChainKinematics::inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& seed,
                                                        IkStats* stats) const {
  if (seed.size() != 0) check_size(seed, "seed");
  if (!p.allFinite()) return std::nullopt;
  if (seed.size() != 0 && !seed.allFinite()) throw std::invalid_argument("seed: entries must be finite");
  IkStats local;
  IkStats& s = stats ? *stats : local;
  s = IkStats{};

  // A redundant arm seeded near a solution (along a path): Newton's method on the optimality
  // conditions, which converges quadratically; the searches below when it does not apply.
  if (links_ > 3 && seed.size() != 0) {
    Vec q = clamp(seed);
    if (newton_to_rest(p, q, s.null_steps)) return Eigen::VectorXd(q);
  }

  // The starts, in order: the seed (or rest, or mid-range), rest, mid-range, then postures
  // spread over the ranges (a fixed Kronecker sequence: frac(s alpha_j), alpha_j = sqrt(prime_j)).
  std::array<Vec, 3 + kSpreadStarts> starts;
  int count = 0;
  starts[count++] = start_posture(seed);
  auto add = [&](const Vec& v) {
    for (int i = 0; i < count; ++i)
      if ((starts[i] - v).norm() < 1e-12) return;
    starts[count++] = v;
  };
  if (rest_.size() != 0) add(rest_);
  add(mid_);
  static constexpr int kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29,  31,  37,  41,  43,  47,  53,
                                    59, 61, 67, 71, 73, 79, 83, 89, 97, 101, 103, 107, 109, 113, 127, 131};
  for (int k = 1; k <= kSpreadStarts; ++k) {
    Vec v(n_);
    for (int j = 0; j < n_; ++j) {
      const double a = std::sqrt(double(kPrimes[j])) * k, f = a - std::floor(a);
      const double lo = std::isfinite(lower_[j]) ? lower_[j] : -M_PI, hi = std::isfinite(upper_[j]) ? upper_[j] : M_PI;
      v[j] = lo + (hi - lo) * (0.05 + 0.9 * f);
    }
    add(clamp(v));
  }
  for (int i = 0; i < count; ++i) {
    Vec q = starts[i];
    if (i > 0) ++s.restarts;
    if (!solve_position(p, q, kLambdaStart, tolerance_, s.position_steps)) continue;
    if (links_ > 3) pull_to_rest(p, q, s.null_steps);
    return Eigen::VectorXd(q);
  }
  return std::nullopt;
}

}  // namespace armsim
