#include "inputs.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <armsim/controllers/controller.h>
#include <armsim/controllers/plugin.h>
#include <armsim/core/errors.h>
#include <armsim/core/parallel.h>
#include <armsim/core/progress.h>
#include <armsim/core/staging.h>

namespace armsim {

std::vector<std::string> default_controllers(Roster roster) {
  std::vector<std::string> names;
  for (const ControllerEntry& e : controller_registry())
    if (roster == Roster::kBench || e.name != kOpenLoopController) names.push_back(e.name);
  return names;
}

std::vector<std::string> checked_controller_names(const std::vector<std::string>& names, const std::string& option) {
  std::vector<std::string> out;
  for (const std::string& name : names) {
    find_controller(name);
    // Each run gets a sub-directory named after its controller: twice would overwrite.
    if (std::find(out.begin(), out.end(), name) != out.end())
      throw InputError(fmt::format("{}: '{}' is named twice", option, name));
    out.push_back(name);
  }
  if (out.empty()) throw InputError(fmt::format("{}: give at least one controller name", option));
  return out;
}

std::size_t checked_pool_size(int jobs, const std::string& option) {
  if (jobs < 0 || jobs > 1024) throw InputError(fmt::format("{}: {} is not in [1, 1024] (0: one per core)", option, jobs));
  return pool_size(jobs);
}

Scene load_checked_scene(const std::string& name, bool check_controllers, const std::vector<std::string>& overrides) {
  check_path_option(name, "scene");
  const std::string path = resolve_scene_path(name);
  Scene scene = check_controllers ? load_validated_scene(path, overrides) : load_scene(path, overrides);
  for (const std::string& w : scene.warnings) fmt::print(stderr, "armsim: warning: {}\n", w);
  return scene;
}

std::vector<std::unique_ptr<SceneStepper>> build_controllers(const Scene& scene, const std::vector<std::string>& names) {
  std::vector<std::unique_ptr<SceneStepper>> steppers;
  for (const std::string& n : names) steppers.push_back(std::make_unique<SceneStepper>(scene, n));
  return steppers;
}

std::vector<std::string> plugin_arguments() {
  std::vector<std::string> args;
  for (const std::string& p : loaded_plugins()) args.insert(args.end(), {"--plugin", p});
  return args;
}

std::string this_program() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find armsim's own executable (/proc/self/exe): " + ec.message());
  return self.string();
}

std::function<void(double)> run_progress(const RunProgress& progress, const std::string& label, bool quiet) {
  return progress ? progress(label) : progress_printer(label, quiet);
}

}  // namespace armsim
