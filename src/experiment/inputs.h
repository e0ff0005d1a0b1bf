// What every experiment checks the same way before it writes anything, whichever front end calls
// it: the scenes, the controllers' names, the controllers a league or a bench runs by default.
//
// Messages name the caller's options: `option_prefix` is "--" for the command (--duration) and ""
// for Python (duration), so one check serves both.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace armsim {

// Which experiment asks for the default controllers.
enum class Roster { kLeague, kBench };

// The open-loop baseline: it applies constant voltages and never tracks the path.
constexpr const char* kOpenLoopController = "constant";

// The controllers an experiment runs when none are named: every registered one (plug-ins
// included), except that a league leaves out the open-loop baseline, which would win its effort
// and speed columns by doing nothing, while a bench keeps it as the floor of a run's cost and memory.
std::vector<std::string> default_controllers(Roster roster);

// `names` checked: each registered and named once, at least one (InputError naming `option`).
std::vector<std::string> checked_controller_names(const std::vector<std::string>& names, const std::string& option);

// Threads for `jobs` runs at once (0: one per core; pool_size), InputError naming `option` unless
// 0 <= jobs <= 1024 (the command's --jobs range; Python passes what the caller gave).
std::size_t checked_pool_size(int jobs, const std::string& option);

// The scene of a name or path (checked as a path named "scene"); its warnings are printed on
// stderr (they go into summary.json too). With `check_controllers`, every controller whose
// [controllers.X] table it has is built. `armsim train` skips that: it runs none, and an nmpc
// table may name the very weights file it is about to write. `overrides`: KEY=VALUE assignments
// applied before any check.
Scene load_checked_scene(const std::string& name, bool check_controllers = true,
                         const std::vector<std::string>& overrides = {});

// One stepper per name, each built (its table, weights and sample time read) before any output.
std::vector<std::unique_ptr<SceneStepper>> build_controllers(const Scene& scene, const std::vector<std::string>& names);

// ["--plugin", LIB, ...] for every plug-in loaded: what an armsim child process (a bench's run, a
// Slurm job) needs to be told.
std::vector<std::string> plugin_arguments();

// The path of the running program (/proc/self/exe): the armsim a child or a job script runs.
std::string this_program();

// RunOptions::progress for the run of one controller, labelled "SCENE / CONTROLLER"; an empty
// factory means the default, progress_printer (nothing when quiet).
using RunProgress = std::function<std::function<void(double)>(const std::string& label)>;
std::function<void(double)> run_progress(const RunProgress& progress, const std::string& label, bool quiet);

}  // namespace armsim
