// Controllers from outside the tree: a shared library that registers its controllers when armsim
// loads it (`--plugin libmine.so` on the commands, or a scene's `plugins = [...]`).
//
// A plug-in is one or more Controller subclasses plus, in one of its files,
//
//   #include <armsim/controllers/plugin.h>
//   ARMSIM_PLUGIN(mine) {
//     armsim::register_controller("mine", "what it does", [](const armsim::ControllerSetup& s) {
//       return std::make_unique<MyController>(s);
//     });
//   }
//
// built as a MODULE library linked to armsim::plugin (CMake package armsim): the headers only.
// Everything else (the registry, TableReader, the kinematics) resolves at load time against the
// armsim that loads it, so the plug-in must be built against the armsim version that runs it;
// a mismatch is refused through kPluginAbiVersion. examples/cpp/ is a complete one.
#pragma once

#include <string>
#include <vector>

#include <armsim/controllers/controller.h>

namespace armsim {

// Bumped whenever Controller, ControllerSetup or what they hold change layout. 3: diagnostics
// declared once as a Diagnostics list (name, unit, value) in place of three virtual functions.
// 4: ControllerSetup carries the arm file's hash, the scene's speed and acceleration limits and
// its approach; JointSpaceTask's approach (reference_at(MeasuredState)).
constexpr int kPluginAbiVersion = 4;

// Loads the plug-in at `path` once (a second load of the same file does nothing) and runs its
// registration. InputError naming the file for a library that cannot be loaded, has no
// ARMSIM_PLUGIN function, was built for another kPluginAbiVersion, or registers a bad name.
void load_plugin(const std::string& path);
// The plug-ins loaded so far (absolute paths), in load order.
std::vector<std::string> loaded_plugins();
// Whether the library at `path` is loaded already (compared as canonical paths).
bool plugin_loaded(const std::string& path);
// A scene's or a sweep's `plugins` list is native code a file asks to run: armsim loads such a
// library only with the user's consent, given where the user speaks, never in the file: the same
// library named by --plugin (loaded already), or --allow-scene-plugins (Python:
// armsim.allow_scene_plugins()). Off until allowed, for the whole process.
void allow_scene_plugins(bool allow);
bool scene_plugins_allowed();
// The plug-in whose registration is running (empty otherwise): register_controller's source.
const std::string& current_plugin();

}  // namespace armsim

// Defines the plug-in's registration function (its body follows the macro; `name`, an
// identifier, names the plug-in in armsim's messages) and the ABI stamp armsim checks first.
#define ARMSIM_PLUGIN(name)                                                                 \
  extern "C" __attribute__((visibility("default"))) int armsim_plugin_abi_version() {       \
    return ::armsim::kPluginAbiVersion;                                                      \
  }                                                                                          \
  extern "C" __attribute__((visibility("default"))) const char* armsim_plugin_name() {       \
    return #name;                                                                            \
  }                                                                                          \
  static void armsim_plugin_register_##name();                                               \
  extern "C" __attribute__((visibility("default"))) void armsim_plugin_register() {          \
    armsim_plugin_register_##name();                                                         \
  }                                                                                          \
  static void armsim_plugin_register_##name()
