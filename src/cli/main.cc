// The armsim command: list, check, run and compare scenes and controllers; train the neural model.
// Exit codes: 0 ok, 1 failure at run time, 2 bad input (file, field, value or option),
// 130 / 143 stopped by SIGINT / SIGTERM (temporaries removed; runs so far marked INCOMPLETE).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <iostream>

#include "commands.h"
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/arm/plant.h>
#include <armsim/core/text.h>
#include <armsim/core/version.h>

int main(int argc, char** argv) {
  CLI::App app{
      "armsim: a MuJoCo testbed for robot-arm controllers.\n"
      "Reproduces Farrokhi & Mazdarani's adaptive neuro-NMPC against computed torque on a\n"
      "3-DOF arm driven by DC servomotors through their armature voltages.\n"
      "Scenes are TOML files (models/scenes/*.toml); a scene may be named by its stem.\n"
      "Exit codes: 0 ok, 1 run-time failure (e.g. the plant became unstable), 2 bad input,\n"
      "130 / 143 stopped by SIGINT / SIGTERM."};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for every command");
  app.set_version_flag("--version", armsim::version_line(mj_versionString()),
                       "Print armsim's version, the git revision it was built from and MuJoCo's version");
  armsim::register_commands(app);
  try {
    armsim::load_plugin_arguments(argc, argv);  // before parsing: names on the command line may be theirs
  } catch (const std::exception& e) {
    fmt::print(stderr, "armsim: error: {}\n", e.what());
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 reports an unknown first word as "a subcommand is required": name the word instead.
    if (argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty()) {
      std::vector<std::string> names;
      for (const CLI::App* sub : app.get_subcommands({}))
        if (!sub->get_group().empty()) names.push_back(sub->get_name());  // hidden ones (group "") stay hidden
      fmt::print(stderr, "armsim: error: unknown command '{}' (commands: {}; see armsim --help)\n", argv[1],
                 armsim::join_names(names));
      return 2;
    }
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  armsim::install_signal_handlers();
  armsim::install_mujoco_handlers();
  try {
    return armsim::run_selected_command(app);
  } catch (const armsim::Interrupted& e) {
    fmt::print(stderr, "armsim: stopped: {}; temporary files removed\n", e.what());
    return e.exit_code();
  } catch (const armsim::InputError& e) {
    fmt::print(stderr, "armsim: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "armsim: run-time failure: {}\n", e.what());
    return 1;
  }
}
