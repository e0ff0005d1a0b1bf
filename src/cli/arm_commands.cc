// armsim arm import: a published arm (MJCF, URDF) converted to armsim's contract, with a scene
// template; and `armsim check ARM.xml`, an arm checked alone (src/import/arm_import.h).
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include <armsim/import/arm_import.h>

namespace armsim {
namespace {

int command_arm_import(const ArmImportOptions& o) {
  const ArmImportResult r = import_arm(o);
  for (const std::string& w : r.warnings) fmt::print(stderr, "armsim: warning: {}\n", w);
  fmt::print("{}", motor_table(r));
  fmt::print("wrote {} and {} (hand at rest: {:.4f} {:.4f} {:.4f} m)\nnext: armsim check {}; armsim train {}; armsim league {}\n",
             r.arm_file, r.scene_file, r.hand_rest.x(), r.hand_rest.y(), r.hand_rest.z(), r.arm_file, r.scene_file,
             r.scene_file);
  return 0;
}

}  // namespace

int command_check_arm(const std::string& file) {
  const ArmCheckReport r = check_arm_file(file);
  fmt::print("{}", format_arm_check(r));
  return r.violations.empty() ? 0 : 1;
}

void add_arm_commands(CLI::App& app, CommandActions& actions) {
  CLI::App* arm = app.add_subcommand("arm", "Bring a published arm to armsim (arm import)");
  arm->require_subcommand(1);
  auto o = std::make_shared<ArmImportOptions>();
  CLI::App* import = arm->add_subcommand(
      "import",
      fmt::format("Convert an MJCF or URDF arm to armsim's contract and write a scene template beside it (ARM.toml).\n"
                  "Every actuator becomes one DC motor per hinge joint, sized so that its stall torque n KT V / Ra is\n"
                  "{} x the joint's torque limit (URDF effort, else the actuator's forcerange, else kp x ctrlrange)\n"
                  "and its no-load speed V / (KE n) {} x the joint's speed limit (URDF velocity, else --speed-limit);\n"
                  "back-EMF damping n^2 KE KT / Ra, armature Jm n^2, Bm 0. Also: site 'ee' and body 'payload' at the\n"
                  "last body (or --ee), timestep 1 ms, contacts off, geoms with missing meshes dropped, hidden\n"
                  "collision geoms drawn (group 0), servo terms (forcerange, damping above {} of the back-EMF's)\n"
                  "removed, each with a warning. docs/own-arm.md.",
                  kStallTorquePerTorqueLimit, kNoLoadSpeedPerSpeedLimit, kServoDampingFraction));
  import->add_option("file", o->input, "The arm: MJCF (.xml) or URDF (.urdf)")->required();
  import->add_option("--out,-o", o->out, "The armsim arm to write (ARM.xml; the scene goes to ARM.toml)")->required();
  import->add_option("--ee", o->ee, "Body or site of the input where the 'ee' site and the 'payload' body go (default: the last body)");
  import->add_option("--motors", o->motors_file, "Motor table instead of sizing: CSV with the header joint,Ra,KE,KT,Bm,Jm,gear, or TOML with a [JOINT] "
                 "table of those keys per joint");
  import->add_option("--bus-voltage", o->bus_voltage, "The motors' voltage limit (V)")->capture_default_str();
  import->add_option("--speed-limit", o->default_speed_limit, "Joint speed limit where the file states none (rad/s)")
      ->capture_default_str();
  import->add_flag("--keep-contacts", o->keep_contacts, "Keep MuJoCo's contacts (default: off, as armsim's arms)");
  // Actions are looked up by top-level subcommand: `arm` runs the one of its subcommands given.
  actions[arm] = [arm, import, o] { return arm->got_subcommand(import) ? command_arm_import(*o) : 2; };
}

}  // namespace armsim
