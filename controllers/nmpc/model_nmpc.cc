#include <armsim/controllers/nmpc/model_nmpc.h>

#include <armsim/controllers/nmpc/nmpc_table.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace armsim {
namespace {

bool same_bits(const Eigen::VectorXd& a, ConstVectorRef b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

using RowMajorMap = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

// rhs = S^-1 rhs column by column, S symmetric positive definite (overwritten by its Cholesky
// factor): MuJoCo's dense Cholesky, which for a few joints costs a fraction of Eigen's blocked
// matrix solves.
void cholesky_solve_in_place(Eigen::MatrixXd& S, Eigen::Ref<Eigen::MatrixXd> rhs) {
  const int n = static_cast<int>(S.rows());
  if (mju_cholFactor(S.data(), n, mjMINVAL) < n)
    throw std::runtime_error("MujocoPrediction: the inertia is not positive definite");
  for (Eigen::Index c = 0; c < rhs.cols(); ++c) mju_cholSolve(rhs.col(c).data(), S.data(), rhs.col(c).data(), n);
}

}  // namespace

MujocoPrediction::MujocoPrediction(const mjModel* nominal, double sample_time, double timestep)
    : model_(copy_model(nominal)), rne_(nominal), n_(nominal->nu) {
  mjModel* m = model_.get();
  if (m->nq != n_ || m->nv != n_)
    throw std::invalid_argument(fmt::format("MujocoPrediction: the model has {} actuators but nq = {} and nv = {} "
                                            "(expected one hinge joint per motor)", n_, m->nq, m->nv));
  if (m->neq > 0 || m->ntendon > 0)
    throw std::invalid_argument(fmt::format("MujocoPrediction: the model has {} equality constraints and {} tendons "
                                            "(its derivatives cover joint friction and joint limits only)", m->neq, m->ntendon));
  for (int i = 0; i < m->nu; ++i) {
    if (m->actuator_trntype[i] != mjTRN_JOINT)
      throw std::invalid_argument(fmt::format("MujocoPrediction: actuator {} does not drive a joint", i));
    const MotorParams p = motor_params(m, i);
    m->actuator_gaintype[i] = mjGAIN_FIXED;
    m->actuator_biastype[i] = mjBIAS_NONE;
    mjtNum* gain = m->actuator_gainprm + i * mjNGAIN;
    mjtNum* bias = m->actuator_biasprm + i * mjNBIAS;
    std::fill(gain, gain + mjNGAIN, 0.0);
    std::fill(bias, bias + mjNBIAS, 0.0);
    gain[0] = p.KT / p.Ra;  // shaft torque per volt
    // The motor's damping -(Bm + KE KT / Ra) per unit of shaft speed (= gear * qdot) acts on the
    // joint through the gear once more: joint damping gear^2 (Bm + KE KT / Ra), which mjINT_EULER
    // integrates implicitly without MuJoCo's velocity derivative (qDeriv).
    const double gear = m->actuator_gear[i * 6];
    m->dof_damping[m->jnt_dofadr[m->actuator_trnid[2 * i]]] += gear * gear * (p.Bm + p.KE * p.KT / p.Ra);
    m->actuator_ctrllimited[i] = 0;  // the optimiser's bounds hold the voltages
  }
  m->opt.integrator = mjINT_EULER;
  // Nothing here reads the poses of geoms, sites, cameras or lights, which mj_kinematics computes
  // at every substep and every difference (a sixth of the cost). They go when the dynamics cannot
  // depend on them: no contacts (disabled, or no geom that can collide), no fluid forces, no
  // sensors. The test compares x_next bit for bit with a roll-out of the whole model.
  bool can_collide = m->npair > 0;
  for (int g = 0; g < m->ngeom; ++g) can_collide = can_collide || m->geom_contype[g] || m->geom_conaffinity[g];
  if (!can_collide) m->opt.disableflags |= mjDSBL_CONTACT;
  if ((m->opt.disableflags & mjDSBL_CONTACT) && m->opt.density == 0 && m->opt.viscosity == 0 && m->nsensor == 0)
    m->ngeom = m->nsite = m->ncam = m->nlight = 0;
  substeps_ = std::max(1L, std::lround(sample_time / timestep));
  m->opt.timestep = sample_time / substeps_;
  data_ = make_data(m);
  const int n = n_, nx = 2 * n_;
  cache_.resize(kCacheSize);
  for (Entry& e : cache_) {
    e.x.resize(nx), e.u.resize(n), e.x_next.resize(nx);
    e.A.resize(nx, nx), e.B.resize(nx, n);
    e.substeps.resize(substeps_);
    for (Substep& s : e.substeps) {
      for (Eigen::VectorXd* v : {&s.v, &s.a, &s.w}) v->resize(n);
      s.M.resize(n, n);
      s.cdof.resize(6 * n);
      s.cinert.resize(10 * m->nbody);
    }
  }
  for (Eigen::VectorXd* v : {&v_, &v_next_, &f_, &e2_}) v->resize(n);
  damping_.resize(n);
  for (int j = 0; j < n; ++j) damping_[j] = m->dof_damping[j];
  for (Eigen::MatrixXd* M : {&H_, &K_, &P_, &Cv_, &dFdq_, &dE2dq_, &dConsdq_, &dFv_}) M->resize(n, n);
  G_.resize(n, m->nu), dw_.resize(n, nx + m->nu), chain_a_.resize(n, nx), chain_b_.resize(n, m->nu);
  // Joint transmissions: the actuator moments (the gears) do not depend on the state.
  mj_forward(m, data_.get());
  for (int i = 0; i < m->nu; ++i)
    G_.col(i) = Eigen::Map<const Eigen::VectorXd>(data_->actuator_moment + i * n, n) * m->actuator_gainprm[i * mjNGAIN];
}

void MujocoPrediction::simulate(ConstVectorRef x, ConstVectorRef u, Entry& e) {
  mjData* d = data_.get();
  const int n = n_;
  // No warm start: the prediction depends on (x, u) alone. Of the inputs mj_step reads, only these
  // change here (applied forces stay zero); mj_resetData would also clear the whole buffer, which
  // costs more than two substeps. The test's reference resets fully and agrees bit for bit.
  d->time = 0;
  mju_zero(d->qacc_warmstart, model_->nv);
  mju_zero(d->act, model_->na);
  Eigen::Map<Eigen::VectorXd>(d->qpos, n) = x.head(n);
  Eigen::Map<Eigen::VectorXd>(d->qvel, n) = x.tail(n);
  Eigen::Map<Eigen::VectorXd>(d->ctrl, n) = u;
  for (int k = 0; k < substeps_; ++k) {
    v_ = Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
    mj_step(model_.get(), d);
    capture(v_, e.substeps[k]);
  }
  e.x_next.head(n) = Eigen::Map<const Eigen::VectorXd>(d->qpos, n);
  e.x_next.tail(n) = Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
  e.has_jacobians = false;
}

void MujocoPrediction::capture(const Eigen::VectorXd& v, Substep& s) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const int n = n_;
  s.v = v;
  s.a = Eigen::Map<const Eigen::VectorXd>(d->qacc, n);
  v_next_ = Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
  s.w = (v_next_ - v) / m->opt.timestep;
  mj_fullM(m, s.M.data(), d->qM);  // symmetric: row- or column-major alike
  // mj_step's kinematics are still those of (q, v): what the derivatives of RNE need.
  s.cdof = Eigen::Map<const Eigen::VectorXd>(d->cdof, 6 * n);
  s.cinert = Eigen::Map<const Eigen::VectorXd>(d->cinert, 10 * m->nbody);

  rows_.clear();
  for (int i = 0; i < d->nefc; ++i) {
    if (d->efc_state[i] != mjCNSTRSTATE_QUADRATIC) continue;
    if (d->efc_type[i] != mjCNSTR_FRICTION_DOF && d->efc_type[i] != mjCNSTR_LIMIT_JOINT)
      throw std::runtime_error(fmt::format("MujocoPrediction: constraint type {} has no derivatives here", d->efc_type[i]));
    rows_.push_back(i);
  }
  const int nq = static_cast<int>(rows_.size());
  s.JQ.resize(nq, n), s.DQ.resize(nq), s.dAref.resize(nq, n), s.darefpos.resize(nq), aref0_.resize(nq);
  if (nq == 0) return;
  const RowMajorMap J(d->efc_J, d->nefc, n);
  for (int r = 0; r < nq; ++r) {
    s.JQ.row(r) = J.row(rows_[r]);
    s.DQ[r] = d->efc_D[rows_[r]];
    aref0_[r] = d->efc_aref[rows_[r]];
  }
  // aref is affine in qvel (through efc_vel = J qvel) and in efc_pos: unit steps are exact.
  for (int j = 0; j < n; ++j) {
    Eigen::Map<Eigen::VectorXd>(d->qvel, n) = v;
    d->qvel[j] += 1;
    mj_referenceConstraint(m, d);
    for (int r = 0; r < nq; ++r) s.dAref(r, j) = d->efc_aref[rows_[r]] - aref0_[r];
  }
  Eigen::Map<Eigen::VectorXd>(d->qvel, n) = v;
  for (int r = 0; r < nq; ++r) d->efc_pos[rows_[r]] += 1;
  mj_referenceConstraint(m, d);
  for (int r = 0; r < nq; ++r) {
    d->efc_pos[rows_[r]] -= 1;
    // A joint limit's distance grows along its Jacobian row; a friction row has none.
    s.darefpos[r] = d->efc_type[rows_[r]] == mjCNSTR_LIMIT_JOINT ? d->efc_aref[rows_[r]] - aref0_[r] : 0.0;
  }
  Eigen::Map<Eigen::VectorXd>(d->qvel, n) = v_next_;  // the roll-out goes on from the step's state
}

void MujocoPrediction::derive(Entry& e) {
  e.A.setIdentity();
  e.B.setZero();
  for (const Substep& s : e.substeps) linearise(s, e);
  e.has_jacobians = true;
}

// One Euler substep (MuJoCo 2.2.2's mj_Euler with joint damping B = diag(dof_damping)): with
// H = M + dt B,  w = H^-1 M a,  v' = v + dt w,  q' = q + dt v', where a is the constrained forward
// acceleration (M a = qfrc_smooth + qfrc_constraint, qfrc_smooth = tau(u) - c(q, v) - g(q) - B v).
// Then
//   dw = H^-1 [d(M a) - dM w]   (B is constant).
// The constraint rows in their quadratic zone (Q: force -D_i (J_i a - aref_i)) give
//   K a = qfrc_smooth + J_Q' D_Q aref_Q + (forces of the saturated rows, constant),
// K = M + J_Q' D_Q J_Q, so M da = P d(...) with P = M K^-1 (P = I without such rows). Hence
//   d/du: P G (G = actuator moment x gain: the force is affine in ctrl)
//   d/dv: P (-B - dc/dv + J_Q' D_Q daref_Q/dv)
//   d/dq: -dF/dq + (I - P) dE2/dq + P J_Q' D_Q daref_Q/dq
// with F = M w + c(v) + g and E2 = M a + c(v) + g at a, v, w held: RNE torques, whose derivatives
// in q (and dc/dv) come exactly from the kinematics the step left (arm/rne_derivatives.h). All of
// it is exact. Joint-friction rows have constant J, D and aref(v) (MuJoCo builds their impedance from
// dof_invweight0); joint-limit rows add aref's dependence on the distance to the stop (its
// impedance's small dependence on that distance is left out).
void MujocoPrediction::linearise(const Substep& s, Entry& e) {
  const int n = n_, nu = static_cast<int>(G_.cols());
  const double dt = model_->opt.timestep;
  const int nq = static_cast<int>(s.DQ.size());
  // dF/dq and dc/dv (F = M w + c(v) + g), and with constraint rows dE2/dq (E2 = M a + c(v) + g).
  rne_.compute(s.cdof.data(), s.cinert.data(), s.v, s.w, f_, &dFdq_, &Cv_);
  if (nq > 0) rne_.compute(s.cdof.data(), s.cinert.data(), s.v, s.a, e2_, &dE2dq_, nullptr);
  // The right-hand sides of dw = H^-1 [...] side by side, [d/dq | d/dv | d/du], solved at once.
  auto dq = dw_.leftCols(n), dv = dw_.middleCols(n, n), du = dw_.rightCols(nu);
  dFv_ = -Cv_;
  dFv_.diagonal() -= damping_;
  if (nq > 0) {
    K_ = s.M;
    K_.noalias() += s.JQ.transpose() * s.DQ.asDiagonal() * s.JQ;
    P_ = s.M;
    cholesky_solve_in_place(K_, P_);
    P_.transposeInPlace();  // M K^-1, M and K symmetric
    dFv_.noalias() += s.JQ.transpose() * s.DQ.asDiagonal() * s.dAref;
    dConsdq_ = -s.JQ.transpose() * (s.DQ.cwiseProduct(s.darefpos)).asDiagonal() * s.JQ;  // d/dq of the rows' force term
    dq = dE2dq_ - dFdq_;
    dq.noalias() -= P_ * (dE2dq_ + dConsdq_);
    dv.noalias() = P_ * dFv_;
    du.noalias() = P_ * G_;
  } else {
    dq = -dFdq_;
    dv = dFv_;
    du = G_;
  }
  H_ = s.M;
  H_.diagonal() += dt * damping_;
  cholesky_solve_in_place(H_, dw_);

  // x' = (q + dt v', v'), v' = v + dt w: the new speed rows are the old ones plus dt dw (along the
  // chain so far), the new position rows the old ones plus dt times the new speed rows.
  chain_a_.noalias() = dw_.leftCols(2 * n) * e.A;
  e.A.bottomRows(n) += dt * chain_a_;
  e.A.topRows(n) += dt * e.A.bottomRows(n);
  chain_b_ = du;
  chain_b_.noalias() += dw_.leftCols(2 * n) * e.B;
  e.B.bottomRows(n) += dt * chain_b_;
  e.B.topRows(n) += dt * e.B.bottomRows(n);
}

void MujocoPrediction::step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) {
  const int n = n_;
  if (x.size() != 2 * n || u.size() != n || x_next.size() != 2 * n)
    throw std::invalid_argument(fmt::format("MujocoPrediction::step: x, u, x_next have {}, {}, {} entries for {} joints",
                                            x.size(), u.size(), x_next.size(), n));
  const bool jacobians = A || B;
  Entry* hit = nullptr;
  for (Entry& e : cache_)
    if (e.valid && same_bits(e.x, x) && same_bits(e.u, u)) hit = &e;
  if (!hit) {
    hit = &cache_[cache_next_];
    cache_next_ = (cache_next_ + 1) % kCacheSize;
    hit->valid = false;  // until simulate returns
    hit->x = x;
    hit->u = u;
    simulate(x, u, *hit);
    hit->valid = true;
  }
  // Kept without Jacobians (a line-search point, say): derived from its substeps, no new roll-out.
  if (jacobians && !hit->has_jacobians) derive(*hit);
  x_next = hit->x_next;
  if (A) *A = hit->A;
  if (B) *B = hit->B;
}

MujocoPredictionSettings read_mujoco_prediction_settings(const TableReader& r, double sample_time) {
  MujocoPredictionSettings s;
  s.timestep = r.number("prediction_timestep_s", s.timestep, Range::positive(sample_time));
  return s;
}

std::unique_ptr<Controller> make_model_nmpc(const ControllerSetup& setup) {
  // The same cost and solver as `nmpc`: its settings come from [controllers.nmpc].
  const NmpcTable table = read_nmpc_table(setup);
  return std::make_unique<NmpcController>(
      setup, table.optimiser,
      std::make_unique<MujocoPrediction>(setup.nominal_model, table.optimiser.sample_time, table.oracle.timestep));
}

}  // namespace armsim
