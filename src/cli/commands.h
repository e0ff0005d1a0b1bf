#pragma once

#include <CLI/CLI.hpp>

namespace armsim {

// Each command file adds its subcommand and the action to run when it is selected.
void register_commands(CLI::App& app);
int run_selected_command(CLI::App& app);

}  // namespace armsim
