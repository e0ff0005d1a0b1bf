// The list of controllers. Adding one: write its file pair in controllers/, add one line here
// (or, outside the tree, register it from a plug-in: controllers/plugin.h). A summary that names
// default gains is made from the keys the controller reads (its summary()), never typed here.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>

#include <armsim/controllers/adaptive.h>
#include <armsim/controllers/computed_torque.h>
#include <armsim/controllers/computed_torque_integral.h>
#include <armsim/controllers/constant_voltage.h>
#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/controllers/nmpc/model_nmpc.h>
#include <armsim/controllers/nmpc/neuro_nmpc.h>
#include <armsim/controllers/nmpc/nmpc_plus.h>
#include <armsim/controllers/nmpc/nmpc_rti.h>
#include <armsim/controllers/pid.h>
#include <armsim/controllers/plugin.h>
#include <armsim/core/text.h>

namespace armsim {

template <class C>
static std::unique_ptr<Controller> make(const ControllerSetup& s) {
  return std::make_unique<C>(s);
}

namespace {

std::deque<ControllerEntry>& registry() {
  static std::deque<ControllerEntry> entries = {
      {"nmpc", "adaptive neuro-NMPC (paper): 2n MLPs (six on the paper's arm) with on-line LM, cost (12), weights (41)", make_neuro_nmpc, "", ""},
      {"ctc", ComputedTorqueController::summary(), make<ComputedTorqueController>, "", ""},
      {"nmpc-plus", nmpc_plus_summary(), make_neuro_nmpc_plus, "nmpc", ""},
      {"ctc-i", ComputedTorqueIntegralController::summary(), make<ComputedTorqueIntegralController>, "", ""},
      {"pid", JointPidController::summary(), make<JointPidController>, "", ""},
      {"adaptive", AdaptiveController::summary(), make<AdaptiveController>, "", ""},
      {"nmpc-model", "oracle NMPC: the nmpc cost and solver predicting with the nominal MuJoCo model", make_model_nmpc, "nmpc", ""},
      {"nmpc-rti", "NMPC as a real-time iteration: one Gauss-Newton QP step per sample, nmpc's networks, speed limit in the QP", make_neuro_nmpc_rti, "", ""},
      {"nmpc-rti-model", "oracle nmpc-rti: the same solver predicting with the nominal MuJoCo model", make_model_nmpc_rti, "nmpc-rti", ""},
      {"constant", "open loop: constant voltages (benchmark baseline)", make<ConstantVoltageController>, "", ""},
  };
  return entries;
}

bool valid_name_part(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

}  // namespace

const std::deque<ControllerEntry>& controller_registry() { return registry(); }

void register_controller(const std::string& name, const std::string& summary, ControllerFactory make,
                         const std::string& params_table) {
  const std::string from = current_plugin().empty() ? "" : current_plugin() + ": ";
  if (!valid_name_part(name))
    throw InputError(fmt::format("{}register_controller: name '{}' must be letters, digits, '_' and '-' "
                                 "('@' marks a variant)", from, name));
  if (!make) throw InputError(fmt::format("{}register_controller('{}'): no factory", from, name));
  if (!params_table.empty() && !valid_name_part(params_table))
    throw InputError(fmt::format("{}register_controller('{}'): params_table '{}' must be letters, digits, '_' "
                                 "and '-'", from, name, params_table));
  for (const ControllerEntry& e : registry())
    if (e.name == name)
      throw InputError(fmt::format("{}register_controller: '{}' is taken (by {})", from, name,
                                   e.plugin.empty() ? "a built-in controller" : e.plugin));
  registry().push_back({name, summary, std::move(make), params_table, current_plugin()});
}

ControllerName split_controller_name(const std::string& name) {
  const size_t at = name.find('@');
  if (at == std::string::npos) return {name, ""};
  ControllerName n{name.substr(0, at), name.substr(at + 1)};
  if (!valid_name_part(n.variant))
    throw InputError(fmt::format("controller '{}': a variant is named CONTROLLER@NAME, NAME of letters, digits, "
                                 "'_' and '-' (e.g. nmpc@fast)", name));
  return n;
}

const ControllerEntry& find_controller(const std::string& name) {
  const std::string base = split_controller_name(name).base;
  std::vector<std::string> names;
  for (const ControllerEntry& e : controller_registry()) {
    if (e.name == base) return e;
    names.push_back(e.name);
  }
  throw InputError(fmt::format("unknown controller '{}'{} (known: {}; a variant: NAME@VARIANT)", name,
                               did_you_mean(base, names), join_names(names)));
}

}  // namespace armsim
