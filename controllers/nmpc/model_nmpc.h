// `nmpc-model`: the NMPC of nmpc.h predicting with the controller's nominal MuJoCo model instead
// of neural networks. An oracle: it knows the arm exactly (but not the payload or plant errors),
// so it shows how good a predictive controller can be with this cost and solver.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <armsim/arm/model.h>
#include <armsim/arm/rne_derivatives.h>
#include <armsim/controllers/nmpc/nmpc.h>

namespace armsim {

// The oracle's key of [controllers.nmpc]: its integration step (prediction_timestep_s), at most the
// controller's sample time.
struct MujocoPredictionSettings {
  double timestep = 0.01;  // s
};
MujocoPredictionSettings read_mujoco_prediction_settings(const TableReader& params, double sample_time);

// The nominal arm (n = nu joints) over one controller sample. Its own model copy swaps the
// user-callback motors for built-in actuators of fixed gain (KT / Ra per volt) and moves their
// back-EMF and shaft damping into the joints' damping (gear^2 (Bm + KE KT / Ra)): the same
// dynamics (tests: accelerations equal to 1e-12), which mjINT_EULER integrates implicitly in that
// damping, so the stiff motors take a coarse step (`prediction_timestep_s`, default 10 ms).
// (MuJoCo 2.2's mjINT_IMPLICIT, used before, also differentiates the Coriolis forces at every
// step: a third of the cost, and it changed the prediction by < 0.1 of its own integration
// error.) x_next is that roll-out of mj_step calls.
// A and B are the exact linearisations of each substep along it, chained
// (A = A_K..A_1, B = sum_k A_K..A_{k+1} B_k): the input part from the actuator gain, the velocity
// part from the damping, the constraint rows in their quadratic zone and the exact derivative of
// the Coriolis forces, the position part from RNE's exact derivatives in q (arm/rne_derivatives.h,
// at the kinematics each mj_step leaves; see model_nmpc.cc).
// The last kCacheSize roll-outs are kept, keyed on the exact bits of (x, u), with what each
// substep's linearisation needs (copied from mjData after its mj_step, a few n x n matrices):
// the solver asks for the cost of the solution it has evaluated, and for the gradient at the
// point its line search has just evaluated without one, which then needs no new roll-out.
// Throws std::invalid_argument unless the model has one hinge per actuator (nq = nv = nu), driven
// through a joint transmission, and no equality constraints or tendons; std::runtime_error from step() if a constraint other than
// joint friction or a joint limit is active (contacts: the arms' geoms are visual only).
class MujocoPrediction : public PredictionModel {
 public:
  MujocoPrediction(const mjModel* nominal, double sample_time, double timestep);
  int joints() const override { return n_; }
  void step(ConstVectorRef x, ConstVectorRef u, VectorRef x_next, Eigen::MatrixXd* A, Eigen::MatrixXd* B) override;

  static constexpr int kCacheSize = 16;  // >= the horizons' roll-out length Np

 private:
  // What a substep's linearisation needs from its mj_step (the pre-step quantities).
  struct Substep {
    Eigen::VectorXd v, a, w;  // speed, constrained acceleration, implicit acceleration (n)
    Eigen::MatrixXd M;           // inertia (n x n)
    Eigen::VectorXd cdof, cinert;  // mjData's com-based dof axes (6 n) and body inertias (10 nbody)
    // The constraint rows in their quadratic zone: Jacobian, D, daref/dqvel, daref/dq (diagonal).
    Eigen::MatrixXd JQ, dAref;
    Eigen::VectorXd DQ, darefpos;
  };
  struct Entry {
    Eigen::VectorXd x, u, x_next;  // 2n, n, 2n
    Eigen::MatrixXd A, B;          // 2n x 2n, 2n x n, when has_jacobians
    std::vector<Substep> substeps;
    bool valid = false, has_jacobians = false;
  };
  // x (2n), u (n) -> e.x_next and e.substeps.
  void simulate(ConstVectorRef x, ConstVectorRef u, Entry& e);
  // Right after the mj_step from speeds v: keeps what linearise needs. Leaves the state of the
  // roll-out (qpos, qvel, qacc, warm start) as the step left it.
  void capture(const Eigen::VectorXd& v, Substep& s);
  // e.A, e.B from e.substeps: the substeps' Jacobians, chained.
  void derive(Entry& e);
  void linearise(const Substep& s, Entry& e);

  ModelPtr model_;
  DataPtr data_;
  RneDerivatives rne_;
  int substeps_;
  int n_;
  std::vector<Entry> cache_;
  int cache_next_ = 0;
  // Substep scratch (allocated once).
  Eigen::VectorXd damping_;  // dof_damping, the motors' included (n)
  Eigen::VectorXd v_, v_next_, f_, e2_, aref0_;
  Eigen::MatrixXd H_, K_, P_, G_, Cv_, dFdq_, dE2dq_, dConsdq_, dFv_;
  Eigen::MatrixXd dw_;                // d w / d (q, v, u): n x (2n + nu)
  Eigen::MatrixXd chain_a_, chain_b_;  // dw along the chain so far: n x 2n, n x nu
  std::vector<int> rows_;
};

std::unique_ptr<Controller> make_model_nmpc(const ControllerSetup& setup);

}  // namespace armsim
