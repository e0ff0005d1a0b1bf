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
  return make_neuro_nmpc_with(setup, nmpc_plus_defaults());
}

}  // namespace armsim
