#include <armsim/arm/arm_kinematics.h>

#include <fmt/format.h>

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

#include <armsim/arm/chain_kinematics.h>

namespace armsim {

void ArmKinematics::check_size(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) const {
  if (v.size() != joints())
    throw std::invalid_argument(fmt::format("{}: {} entries for an arm of {} joints", what, v.size(), joints()));
}

Eigen::Matrix3Xd ArmKinematics::jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  Eigen::Matrix3Xd J(3, joints());
  jacobian(q, J);
  return J;
}

Eigen::Matrix3Xd ArmKinematics::jacobian_derivative(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                    const Eigen::Ref<const Eigen::VectorXd>& qdot) const {
  check_size(qdot, "qdot");
  const int n = joints();
  Eigen::Matrix3Xd dJ(3, n * n);
  jacobian_partials(q, dJ);
  Eigen::Matrix3Xd out = dJ.leftCols(n) * qdot[0];
  for (int k = 1; k < n; ++k) out += dJ.middleCols(k * n, n) * qdot[k];
  return out;
}

bool ArmKinematics::regular(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(jacobian(q));
  const Eigen::VectorXd sv = svd.singularValues();
  return sv[sv.size() - 1] >= 0.02 * sv[0];
}

namespace {

class ClosedFormKinematics final : public ArmKinematics {
 public:
  ClosedFormKinematics(const ArmGeometry& g, const IkSettings& ik) : g_(g), elbow_(ik.elbow) {}
  int joints() const override { return 3; }
  std::string kind() const override { return "closed-form waist/shoulder/elbow"; }
  Eigen::Vector3d position(const Eigen::Ref<const Eigen::VectorXd>& q) const override {
    check_size(q, "q");
    return forward_kinematics(g_, q);
  }
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> J) const override {
    check_size(q, "q");
    J = armsim::jacobian(g_, q);
  }
  void jacobian_partials(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::Matrix3Xd> dJ) const override {
    check_size(q, "q");
    const auto p = armsim::jacobian_partials(g_, q);
    for (int k = 0; k < 3; ++k) dJ.middleCols<3>(3 * k) = p[k];
  }
  Eigen::Matrix3Xd jacobian_derivative(const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdot) const override {
    check_size(q, "q");
    check_size(qdot, "qdot");
    return armsim::jacobian_derivative(g_, q, qdot);
  }
  bool has_elbow_branches() const override { return true; }
  // 5 cm off the waist axis (where the waist angle is undefined) and the elbow neither straight
  // nor folded (|sin q3| >= 0.05, about 3 degrees).
  bool regular(const Eigen::Ref<const Eigen::VectorXd>& q) const override {
    const Eigen::Vector3d p = position(q);
    return std::hypot(p.x() - g_.base.x(), p.y() - g_.base.y()) >= 0.05 && std::abs(std::sin(q[2])) >= 0.05;
  }
  std::optional<Eigen::VectorXd> inverse(const Eigen::Vector3d& p, const Eigen::VectorXd& /*seed*/) const override {
    const auto q = inverse_kinematics(g_, p, elbow_);
    if (!q) return std::nullopt;
    return Eigen::VectorXd(*q);
  }

 private:
  ArmGeometry g_;
  ElbowBranch elbow_;
};

}  // namespace

std::shared_ptr<const ArmKinematics> make_closed_form_kinematics(const ArmGeometry& g, const IkSettings& ik) {
  return std::make_shared<ClosedFormKinematics>(g, ik);
}

namespace {

// Whether two kinematics agree (position, Jacobian, its partials) to `tol` at fixed postures
// spread over the joint space (none singular, none special).
bool agree(const ArmKinematics& a, const ArmKinematics& b, double tol) {
  const int n = a.joints();
  if (b.joints() != n) return false;
  const double postures[][3] = {{0.3, -0.7, 1.1}, {-2.1, 0.4, -0.9}, {1.7, 1.9, -2.6}, {-0.2, -1.3, 0.5}};
  Eigen::Matrix3Xd Ja(3, n), Jb(3, n), dJa(3, n * n), dJb(3, n * n);
  for (const auto& row : postures) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q[i] = row[i % 3] * (1 + 0.1 * (i / 3));
    a.jacobian(q, Ja);
    b.jacobian(q, Jb);
    a.jacobian_partials(q, dJa);
    b.jacobian_partials(q, dJb);
    if (!((a.position(q) - b.position(q)).lpNorm<Eigen::Infinity>() <= tol &&
          (Ja - Jb).lpNorm<Eigen::Infinity>() <= tol && (dJa - dJb).lpNorm<Eigen::Infinity>() <= tol))
      return false;
  }
  return true;
}

}  // namespace

std::shared_ptr<const ArmKinematics> make_arm_kinematics(const mjModel* m, const IkSettings& ik) {
  if (!m) throw std::invalid_argument("make_arm_kinematics: no model");
  // The general chain first: it checks what every arm needs (site "ee", hinge joints, ranges).
  auto chain = std::make_shared<const ChainKinematics>(m, ik);
  const bool paper_arm = m->njnt == 3 && mj_name2id(m, mjOBJ_BODY, "waist") >= 0 &&
                         mj_name2id(m, mjOBJ_BODY, "upper_arm") >= 0 && mj_name2id(m, mjOBJ_BODY, "forearm") >= 0;
  if (paper_arm) {
    // A checked fast path: arm_geometry reads only the link lengths, so a model that names its
    // bodies so but is built otherwise (other axes, offsets) falls back to the chain.
    auto closed = make_closed_form_kinematics(arm_geometry(m), ik);
    if (agree(*closed, *chain, 1e-9)) return closed;
  }
  return chain;
}

}  // namespace armsim
