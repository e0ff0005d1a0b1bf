#include <armsim/controllers/nmpc/model_nmpc.h>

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

}  // namespace

MujocoPrediction::MujocoPrediction(const mjModel* nominal, double sample_time, double timestep)
    : model_(copy_model(nominal)), n_(nominal->nu) {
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
      for (Eigen::VectorXd* v : {&s.q, &s.v, &s.a, &s.w}) v->resize(n);
      s.M.resize(n, n);
    }
  }
  for (Eigen::VectorXd* v : {&q_, &v_, &v_next_, &a_, &w_, &t1_, &t2_, &f_, &e2_, &fp_, &e2p_}) v->resize(n);
  damping_.resize(n);
  for (int j = 0; j < n; ++j) damping_[j] = m->dof_damping[j];
  for (Eigen::MatrixXd* M : {&H_, &K_, &P_, &Cv_, &dFdq_, &dE2dq_, &dConsdq_, &dFv_, &dFq_, &dwv_, &dwq_}) M->resize(n, n);
  for (Eigen::MatrixXd* M : {&G_, &dFu_, &dwu_}) M->resize(n, m->nu);
  Ak_.resize(nx, nx), tmpA_.resize(nx, nx), Bk_.resize(nx, n), tmpB_.resize(nx, n);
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
    q_ = Eigen::Map<const Eigen::VectorXd>(d->qpos, n);
    v_ = Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
    mj_step(model_.get(), d);
    capture(q_, v_, e.substeps[k]);
  }
  e.x_next.head(n) = Eigen::Map<const Eigen::VectorXd>(d->qpos, n);
  e.x_next.tail(n) = Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
  e.has_jacobians = false;
}

void MujocoPrediction::capture(const Eigen::VectorXd& q, const Eigen::VectorXd& v, Substep& s) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const int n = n_;
  s.q = q;
  s.v = v;
  s.a = Eigen::Map<const Eigen::VectorXd>(d->qacc, n);
  v_next_ = Eigen::Map<const Eigen::VectorXd>(d->qvel, n);
  s.w = (v_next_ - v) / m->opt.timestep;
  mj_fullM(m, s.M.data(), d->qM);  // symmetric: row- or column-major alike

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

void MujocoPrediction::rne(const Eigen::VectorXd& qvel, const Eigen::VectorXd* qacc, Eigen::VectorXd& out) {
  mjData* d = data_.get();
  Eigen::Map<Eigen::VectorXd>(d->qvel, n_) = qvel;
  if (qacc) Eigen::Map<Eigen::VectorXd>(d->qacc, n_) = *qacc;
  mj_comVel(model_.get(), d);
  mj_rne(model_.get(), d, qacc ? 1 : 0, out.data());
}

// F = rne(v, w) = M w + c(v) + g, with constraint rows E2 = rne(v, a), and if asked the bias
// c(v) + g: all at the same velocities, so one mj_comVel serves them.
void MujocoPrediction::rne_terms(const Eigen::VectorXd& v, bool with_e2, Eigen::VectorXd& f, Eigen::VectorXd& e2,
                                 Eigen::VectorXd* bias) {
  mjData* d = data_.get();
  rne(v, &w_, f);
  if (with_e2) {
    Eigen::Map<Eigen::VectorXd>(d->qacc, n_) = a_;
    mj_rne(model_.get(), d, 1, e2.data());
  }
  if (bias) mj_rne(model_.get(), d, 0, bias->data());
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
//   d/dq: -dF/dq + (I - P) dE2/dq + P J_Q' D_Q daref_Q/dq   (F, E2 of rne_terms, with a, v, w held)
// d/dq and dc/dv by forward differences (truncation ~1e-7 relative, rounding ~1e-9); the rest is
// exact. Joint-friction rows have constant J, D and aref(v) (MuJoCo builds their impedance from
// dof_invweight0); joint-limit rows add aref's dependence on the distance to the stop (its
// impedance's small dependence on that distance is left out).
void MujocoPrediction::linearise(const Substep& s, Entry& e) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const int n = n_;
  const double dt = m->opt.timestep;
  const Eigen::VectorXd& q = s.q;
  const Eigen::VectorXd& v = s.v;
  a_ = s.a;
  w_ = s.w;
  // The kinematics at q, as the step had them.
  Eigen::Map<Eigen::VectorXd>(d->qpos, n) = q;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  H_ = s.M;
  H_.diagonal() += dt * damping_;
  lu_h_.compute(H_);

  const int nq = static_cast<int>(s.DQ.size());
  const bool with_e2 = nq > 0;
  rne_terms(v, with_e2, f_, e2_, &t2_);
  // dc/dv at v by forward differences: column j is 2 Gamma(v, e_j) + hv Gamma(e_j, e_j).
  const double hv = 1e-7 * std::max(1.0, v.lpNorm<Eigen::Infinity>());
  for (int j = 0; j < n; ++j) {
    vel_ = v;
    vel_[j] += hv;
    rne(vel_, nullptr, t1_);
    Cv_.col(j) = (t1_ - t2_) / hv;
  }
  dFv_ = -Cv_;
  dFv_.diagonal() -= damping_;
  if (nq > 0) {
    K_ = s.M + s.JQ.transpose() * s.DQ.asDiagonal() * s.JQ;
    lu_k_.compute(K_);
    P_ = lu_k_.solve(s.M).transpose();  // M K^-1, M and K symmetric
    dFv_ += s.JQ.transpose() * s.DQ.asDiagonal() * s.dAref;
    dConsdq_ = -s.JQ.transpose() * (s.DQ.cwiseProduct(s.darefpos)).asDiagonal() * s.JQ;  // d/dq of the rows' force term
  }

  // d/dq.
  const double h = 1e-7;
  for (int j = 0; j < n; ++j) {
    Eigen::Map<Eigen::VectorXd>(d->qpos, n) = q;
    d->qpos[j] += h;
    mj_kinematics(m, d);
    mj_comPos(m, d);
    rne_terms(v, with_e2, fp_, e2p_);
    dFdq_.col(j) = (fp_ - f_) / h;
    if (with_e2) dE2dq_.col(j) = (e2p_ - e2_) / h;
  }

  if (nq > 0) {
    dFu_.noalias() = P_ * G_;
    dFq_ = dE2dq_ - dFdq_;
    dFq_.noalias() -= P_ * (dE2dq_ + dConsdq_);
    dwv_ = P_ * dFv_;
    dFv_ = dwv_;
  } else {
    dFu_ = G_;
    dFq_ = -dFdq_;
  }
  dwu_ = lu_h_.solve(dFu_);
  dwv_ = lu_h_.solve(dFv_);
  dwq_ = lu_h_.solve(dFq_);

  // x' = (q + dt v', v'), v' = v + dt w.
  const auto I = Eigen::MatrixXd::Identity(n, n);
  Ak_.bottomLeftCorner(n, n) = dt * dwq_;
  Ak_.bottomRightCorner(n, n) = I + dt * dwv_;
  Ak_.topLeftCorner(n, n) = I + dt * Ak_.bottomLeftCorner(n, n);
  Ak_.topRightCorner(n, n) = dt * Ak_.bottomRightCorner(n, n);
  Bk_.bottomRows(n) = dt * dwu_;
  Bk_.topRows(n) = dt * Bk_.bottomRows(n);
  tmpA_.noalias() = Ak_ * e.A;
  e.A = tmpA_;
  tmpB_.noalias() = Ak_ * e.B;
  e.B = tmpB_ + Bk_;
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

std::unique_ptr<Controller> make_model_nmpc(const ControllerSetup& setup) {
  // The same cost and solver as `nmpc`: its settings come from [controllers.nmpc].
  const int joints = setup.kinematics ? setup.kinematics->joints() : static_cast<int>(setup.motors.size());
  const NmpcSettings settings = read_nmpc_settings(setup.params, joints);
  return std::make_unique<NmpcController>(
      setup, settings, std::make_unique<MujocoPrediction>(setup.nominal_model, settings.sample_time, settings.prediction_timestep));
}

}  // namespace armsim
