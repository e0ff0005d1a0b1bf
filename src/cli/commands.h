#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include <armsim/experiment/inputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace armsim {

// What to run when a subcommand is selected.
using CommandActions = std::map<CLI::App*, std::function<int()>>;

// Each command file adds its subcommands and their actions; register_commands calls them all.
void add_run_commands(CLI::App& app, CommandActions& actions);  // list, check, run, compare
void add_render_commands(CLI::App& app, CommandActions& actions);  // render, plot, view
void add_train_commands(CLI::App& app, CommandActions& actions);  // train (train_commands.cc)
void add_league_commands(CLI::App& app, CommandActions& actions);  // league (league_commands.cc)
void add_sweep_commands(CLI::App& app, CommandActions& actions);  // sweep, merge (sweep_commands.cc)
void add_bench_commands(CLI::App& app, CommandActions& actions);  // bench (bench_commands.cc)
void add_arm_commands(CLI::App& app, CommandActions& actions);  // arm import (arm_commands.cc)
// `armsim check ARM.xml`: an arm file (MJCF, URDF) checked alone; 0 when it meets the contract.
int command_check_arm(const std::string& file);
void register_commands(CLI::App& app);

// Shared by the commands, so each checks its values the same way before writing anything: the
// scene (load_checked_scene, experiment/inputs.h) and --duration if given (finite, in range; -1
// when absent: the scene's). Each command then builds the controllers it runs before any output.
// Adds --set KEY=VALUE (repeatable) to `command`.
CLI::Option* add_set_option(CLI::App* command, std::vector<std::string>& overrides);
double checked_duration(const std::optional<double>& seconds);
// Adds --duration to `command`; an empty value is refused (CLI11 would take it as absent).
CLI::Option* add_duration_option(CLI::App* command, std::optional<double>& seconds);
int run_selected_command(CLI::App& app);
// Adds --plugin LIB (repeatable) to `command`. The libraries are loaded before the command line
// is parsed (load_plugin_arguments), so that their controllers count as known everywhere.
void add_plugin_option(CLI::App* command);
// Loads the library of every `--plugin LIB` / `--plugin=LIB` in argv (up to a "--").
void load_plugin_arguments(int argc, char** argv);
// "a,b,c" as controller names, each registered and named once (checked_controller_names: an
// InputError otherwise, naming --controllers).
std::vector<std::string> controller_list(const std::string& list);
// Exit status and message of a run that ended early (its outputs are kept, marked INCOMPLETE):
// 128 + the signal when stopped by one, else 1.
int incomplete_exit(const RunResult& r, const std::string& where);

}  // namespace armsim
