#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <map>

namespace armsim {

// What to run when a subcommand is selected.
using CommandActions = std::map<CLI::App*, std::function<int()>>;

// Each command file adds its subcommands and their actions; register_commands calls them all.
void add_run_commands(CLI::App& app, CommandActions& actions);  // list, check, run, compare
void add_render_commands(CLI::App& app, CommandActions& actions);  // render, plot, view
void add_train_commands(CLI::App& app, CommandActions& actions);  // train (train_commands.cc)
void register_commands(CLI::App& app);
int run_selected_command(CLI::App& app);

}  // namespace armsim
