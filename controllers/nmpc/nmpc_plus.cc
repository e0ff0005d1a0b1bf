#include <armsim/controllers/nmpc/nmpc_plus.h>

#include <fmt/format.h>

#include <armsim/controllers/nmpc/neuro_nmpc.h>

namespace armsim {

NmpcSettings nmpc_plus_defaults() {
  NmpcSettings s;
  s.q_near = 300;  // with r_near = 30: position stays in the cost near the path
  s.speed_margin = true;
  return s;
}

std::string nmpc_plus_summary() {
  const NmpcSettings d = nmpc_plus_defaults();
  return fmt::format("neuro-NMPC beyond the paper: nmpc's networks and solver, position kept in the cost near the path "
                     "(weights_near [{}, {}]){}",
                     d.q_near, d.r_near, d.speed_margin ? ", speed limit less the model's one-step error" : "");
}

std::unique_ptr<Controller> make_neuro_nmpc_plus(const ControllerSetup& setup) {
  NmpcSettings defaults = nmpc_plus_defaults();
  // Under the scene's limit, which binds it like every controller: its predictions hold at 0.2 s
  // samples only, so it plans under kNmpcPlusSpeedShare of the limit (see nmpc_plus.h).
  if (setup.joint_speed_limit > 0) defaults.qdot_max = kNmpcPlusSpeedShare * setup.joint_speed_limit;
  return make_neuro_nmpc_with(setup, defaults);
}

}  // namespace armsim
