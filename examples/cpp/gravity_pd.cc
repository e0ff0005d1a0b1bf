// An armsim plug-in: a joint PD controller with the nominal model's feed-forward, registered as
// "gravity-pd". Build it against the installed package (examples/cpp/CMakeLists.txt), then
//   armsim compare rectangle --controllers ctc,gravity-pd --plugin build/libgravity_pd.so --out cmp
// Its scene table is [controllers.gravity-pd] (kp, kd, sample_time_s), checked here like a
// built-in controller's: a typo is an error naming the file and the field.
#include <mujoco/mujoco.h>

#include <memory>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/motor.h>
#include <armsim/controllers/joint_space_task.h>
#include <armsim/controllers/plugin.h>

namespace {

class GravityPd : public armsim::Controller {
 public:
  explicit GravityPd(const armsim::ControllerSetup& s)
      : model_(s.nominal_model),
        data_(mj_makeData(s.nominal_model), mj_deleteData),
        task_(s),
        kp_(armsim::require_nonnegative(s.params, "kp", s.params.number("kp", 400.0), 1e6)),
        kd_(armsim::require_nonnegative(s.params, "kd", s.params.number("kd", 40.0), 1e4)),
        sample_time_(armsim::require_positive(s.params, "sample_time_s", s.params.number("sample_time_s", 0.001), 1.0)),
        error_(Eigen::VectorXd::Zero(task_.joints())) {
    s.params.reject_unknown_keys();  // every key read above; any other is the user's typo
  }

  double sample_time() const override { return sample_time_; }

  // Torque = the nominal model's inverse dynamics along the reference (gravity, inertia,
  // friction) + PD on the joint error, scaled by the joint-space inertia's diagonal so that the
  // same gains suit every joint; then the motors' inverse model turns torques into volts.
  Eigen::VectorXd compute(const armsim::MeasuredState& x) override {
    const armsim::JointReference& r = task_.reference_at(x.time);
    error_ = r.q - x.q;
    const Eigen::VectorXd inertia = armsim::joint_space_inertia(model_, data_.get(), x.q).diagonal();
    const Eigen::VectorXd feedback = inertia.cwiseProduct(kp_ * error_ + kd_ * (r.qdot - x.qdot));
    const Eigen::VectorXd tau = armsim::nominal_joint_torques(model_, data_.get(), x.q, x.qdot, r.qddot, &r.qdot);
    bool saturated = false;
    Eigen::VectorXd volts = task_.clipped(armsim::voltages_for_joint_torques(task_.motors(), tau + feedback, x.qdot), saturated);
    saturated_ = saturated;
    return volts;
  }

  // One diag_* column per name in the time series, one value per sample.
  std::vector<std::string> diagnostic_names() const override {
    std::vector<std::string> names;
    for (int i = 1; i <= task_.joints(); ++i) names.push_back("error_mrad_" + std::to_string(i));
    names.push_back("saturated");
    return names;
  }
  void diagnostics(std::vector<double>& values) const override {
    values.clear();
    for (Eigen::Index i = 0; i < error_.size(); ++i) values.push_back(1e3 * error_[i]);
    values.push_back(saturated_ ? 1.0 : 0.0);
  }

 private:
  const mjModel* model_;  // the controller's own nominal copy, never the plant's
  std::unique_ptr<mjData, void (*)(mjData*)> data_;
  armsim::JointSpaceTask task_;
  double kp_, kd_, sample_time_;
  Eigen::VectorXd error_;
  bool saturated_ = false;
};

}  // namespace

ARMSIM_PLUGIN(gravity_pd) {
  armsim::register_controller(
      "gravity-pd", "plug-in example: joint PD (kp 400 /s^2, kd 40 /s, x M_ii) on the nominal inverse dynamics, 1 kHz",
      [](const armsim::ControllerSetup& s) { return std::make_unique<GravityPd>(s); });
}
