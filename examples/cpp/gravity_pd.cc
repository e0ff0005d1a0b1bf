// An armsim plug-in: a joint PD controller with the nominal model's feed-forward, registered as
// "gravity-pd". Build it against the installed package (examples/cpp/CMakeLists.txt), then
//   armsim compare rectangle --controllers ctc,gravity-pd --plugin build/libgravity_pd.so --out cmp
// Its scene table is [controllers.gravity-pd] (kp, kd, sample_time_s), each key read once with its
// default and range; armsim then refuses any other key, as for a built-in controller: a typo is an
// error naming the file and the field.
#include <mujoco/mujoco.h>

#include <memory>

#include <armsim/arm/dynamics.h>
#include <armsim/arm/motor.h>
#include <armsim/controllers/joint_space_task.h>
#include <armsim/controllers/plugin.h>

namespace {

class GravityPd : public armsim::Controller {
 public:
  static constexpr armsim::NumberKey kKp{"kp", 400.0, armsim::Range::nonnegative(1e6)};  // 1/s^2
  static constexpr armsim::NumberKey kKd{"kd", 40.0, armsim::Range::nonnegative(1e4)};   // 1/s
  static constexpr armsim::NumberKey kSampleTime{"sample_time_s", 0.001, armsim::Range::positive(1.0)};

  explicit GravityPd(const armsim::ControllerSetup& s)
      : model_(s.nominal_model),
        data_(mj_makeData(s.nominal_model), mj_deleteData),
        task_(s),
        kp_(s.params.number(kKp)),
        kd_(s.params.number(kKd)),
        sample_time_(s.params.number(kSampleTime)),
        error_(Eigen::VectorXd::Zero(task_.joints())) {}

  double sample_time() const override { return sample_time_; }

  // Torque = the nominal model's inverse dynamics along the reference (gravity, inertia,
  // friction) + PD on the joint error, scaled by the joint-space inertia's diagonal so that the
  // same gains suit every joint; then the motors' inverse model turns torques into volts.
  Eigen::VectorXd compute(const armsim::MeasuredState& x) override {
    const armsim::JointReference& r = task_.reference_at(x);
    error_ = r.q - x.q;
    const Eigen::VectorXd inertia = armsim::joint_space_inertia(model_, data_.get(), x.q).diagonal();
    const Eigen::VectorXd feedback = inertia.cwiseProduct(kp_ * error_ + kd_ * (r.qdot - x.qdot));
    const Eigen::VectorXd tau = armsim::nominal_joint_torques(model_, data_.get(), x.q, x.qdot, r.qddot, &r.qdot);
    bool saturated = false;
    Eigen::VectorXd volts = task_.clipped(armsim::voltages_for_joint_torques(task_.motors(), tau + feedback, x.qdot), saturated);
    saturated_ = saturated;
    return volts;
  }

  // The approach's join time (when the scene's `approach` or this table's is "limited").
  void summarise(const std::vector<double>& /*sample_times*/, const std::vector<std::vector<double>>& /*diagnostics*/,
                 double /*reach_time*/, std::vector<std::pair<std::string, double>>& metrics) const override {
    task_.summarise(metrics);
  }

  // One diag_* column each in the time series: name, unit, and the value read after every sample.
  armsim::Diagnostics diagnostics() const override {
    armsim::Diagnostics list;
    armsim::add_per_joint(list, "error_mrad_", "mrad", task_.joints(), [this](int i) { return 1e3 * error_[i]; });
    list.push_back(armsim::flag_diagnostic("saturated", saturated_));
    return list;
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
      "gravity-pd",
      "plug-in example: joint PD (kp " + armsim::number_text(GravityPd::kKp.fallback) + " /s^2, kd " +
          armsim::number_text(GravityPd::kKd.fallback) + " /s, x M_ii) on the nominal inverse dynamics, " +
          armsim::sample_rate_text(GravityPd::kSampleTime.fallback),
      [](const armsim::ControllerSetup& s) { return std::make_unique<GravityPd>(s); });
}
