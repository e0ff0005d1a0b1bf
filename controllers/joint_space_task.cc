#include <armsim/controllers/joint_space_task.h>

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <armsim/arm/model.h>
#include <armsim/core/errors.h>
#include <armsim/core/units.h>

namespace armsim {

Eigen::VectorXd planned_speed_limit(const std::vector<MotorParams>& motors, double voltage_limit, double speed_limit) {
  Eigen::VectorXd speed(static_cast<Eigen::Index>(motors.size()));
  for (size_t i = 0; i < motors.size(); ++i)
    speed[static_cast<Eigen::Index>(i)] =
        kApproachMargin * std::min(speed_limit, kNoLoadSpeedShare * motors[i].joint_no_load_speed(voltage_limit));
  return speed;
}

Eigen::VectorXd derived_acceleration_limit(const mjModel* m, const std::vector<MotorParams>& motors,
                                           double voltage_limit, const Eigen::VectorXd& speed, const Eigen::VectorXd& q) {
  const int n = m->nv;
  if (q.size() != n || speed.size() != n || static_cast<int>(motors.size()) != n)
    throw std::invalid_argument("derived_acceleration_limit: q, speed and motors must have one entry per joint");
  DataPtr data = make_data(m);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd gravity = nominal_joint_torques(m, data.get(), q, zero, zero);  // at rest: gravity alone
  const Eigen::VectorXd inertia = joint_space_inertia(m, data.get(), q).diagonal();
  Eigen::VectorXd limit(n);
  for (int i = 0; i < n; ++i) {
    const MotorParams& motor = motors[static_cast<size_t>(i)];
    const double spare = motor.joint_stall_torque(voltage_limit) - motor.joint_damping() * speed[i] -
                         std::abs(gravity[i]) - m->dof_frictionloss[i];
    if (!(spare > 0))
      throw std::invalid_argument(fmt::format("joint {}'s motor has no torque to spare against gravity at the start "
                                              "pose at {} V and its planned speed",
                                              i + 1, voltage_limit));
    limit[i] = std::min(kDerivedAccelerationShare * spare / inertia[i], speed[i] / kMinimumRampTime);
  }
  return limit;
}

JointSpaceTask::JointSpaceTask(const ControllerSetup& s)
    : path_(s.path),
      kinematics_(s.kinematics),
      model_(s.nominal_model),
      motors_(s.motors),
      voltage_limit_(s.voltage_limit),
      speed_limit_(s.joint_speed_limit),
      acceleration_limit_(s.joint_acceleration_limit),
      scene_file_(s.scene_file),
      path_reference_(joint_reference(*kinematics_, path_->sample(0.0), JointReference{})),
      reference_(path_reference_) {
  const std::string approach = s.params.string("approach", s.approach);
  if (approach != "limited" && approach != "direct")
    s.params.fail("approach", fmt::format("must be \"limited\" or \"direct\", not \"{}\"", approach));
  limited_ = approach == "limited";
  if (limited_ && !(speed_limit_ > 0))
    s.params.fail("approach", "\"limited\" needs the scene's joint_speed_limit_deg_s, which this scene does not state");
}

const JointReference& JointSpaceTask::reference_at(const MeasuredState& x) {
  if (limited_ && !planned_) plan(x);
  path_reference_ = joint_reference(*kinematics_, path_->sample(x.time), path_reference_);
  if (limited_ && x.time < join_time_) {
    approach_.sample(x.time - start_time_, reference_.q, reference_.qdot, reference_.qddot);
    return reference_;
  }
  return reference_ = path_reference_;
}

void JointSpaceTask::plan(const MeasuredState& x) {
  planned_ = true;
  start_time_ = x.time;
  const int n = joints();
  planned_speed_ = planned_speed_limit(motors_, voltage_limit_, speed_limit_);
  try {
    planned_acceleration_ = kApproachMargin * (acceleration_limit_ > 0 ? Eigen::VectorXd::Constant(n, acceleration_limit_)
                                                                        : derived_acceleration_limit(model_, motors_, voltage_limit_,
                                                                                                     planned_speed_, x.q));
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: field 'joint_acceleration_limit_deg_s2': not stated, and none can be derived "
                                 "from the arm ({}): state it, or choose approach = \"direct\"",
                                 scene_file_, e.what()));
  }
  // The search follows the path's inverse kinematics from where the controller's chain stands.
  JointReference seed = path_reference_;
  const JointTarget target = [&](double t, Eigen::VectorXd& q, Eigen::VectorXd& qdot) {
    seed = joint_reference(*kinematics_, path_->sample(start_time_ + t), seed);
    q = seed.q;
    qdot = seed.qdot;
  };
  if (!plan_approach(x.q, x.qdot, target, planned_speed_, planned_acceleration_, ApproachSearch{}, approach_))
    throw InputError(fmt::format("{}: field 'approach': \"limited\" finds no time within {} s at which every joint "
                                 "can join the path at the planned speeds ({:.1f} deg/s: {} x the speed limit or {} of the "
                                 "motor's no-load speed): the path's joints move faster; choose approach = \"direct\"",
                                 scene_file_, ApproachSearch{}.horizon, to_degrees(planned_speed_.minCoeff()),
                                 kApproachMargin, kNoLoadSpeedShare));
  join_time_ = start_time_ + approach_.join_time();
}

void JointSpaceTask::summarise(std::vector<std::pair<std::string, double>>& metrics) const {
  if (limited_) metrics.emplace_back("approach_join_time_s", join_time_);
}

}  // namespace armsim
