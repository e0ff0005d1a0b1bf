#include <armsim/controllers/plugin.h>

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <mutex>

#include <armsim/core/errors.h>

namespace armsim {
namespace {

std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}
std::vector<std::string>& loaded() {
  static std::vector<std::string> paths;
  return paths;
}
std::string& registering() {
  static std::string path;
  return path;
}

bool& scene_plugins_consent() {
  static bool allowed = false;
  return allowed;
}

}  // namespace

const std::string& current_plugin() { return registering(); }

std::vector<std::string> loaded_plugins() {
  std::lock_guard<std::mutex> lock(load_mutex());
  return loaded();
}

void allow_scene_plugins(bool allow) { scene_plugins_consent() = allow; }
bool scene_plugins_allowed() { return scene_plugins_consent(); }

bool plugin_loaded(const std::string& path) {
  std::error_code ec;
  const std::string file = std::filesystem::canonical(path, ec).string();
  if (ec) return false;
  std::lock_guard<std::mutex> lock(load_mutex());
  return std::find(loaded().begin(), loaded().end(), file) != loaded().end();
}

void load_plugin(const std::string& path) {
  namespace fs = std::filesystem;
  check_path_text(path, "plugin");
  std::error_code ec;
  const fs::path file = fs::canonical(path, ec);
  if (ec || !fs::is_regular_file(file))
    throw InputError(fmt::format("plugin '{}': no such file (a shared library built against armsim::plugin)", path));
  std::lock_guard<std::mutex> lock(load_mutex());
  for (const std::string& p : loaded())
    if (p == file.string()) return;
  // RTLD_NOW: a symbol the running armsim lacks (a plug-in built against another version) is
  // refused here, by name, rather than at the first call. Never closed: its code runs until exit.
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw InputError(fmt::format("plugin '{}': cannot load it: {}", path, dlerror()));
  using AbiFn = int (*)();
  using RegisterFn = void (*)();
  const auto abi = reinterpret_cast<AbiFn>(dlsym(handle, "armsim_plugin_abi_version"));
  const auto reg = reinterpret_cast<RegisterFn>(dlsym(handle, "armsim_plugin_register"));
  if (!abi || !reg)
    throw InputError(fmt::format("plugin '{}': not an armsim plug-in (no ARMSIM_PLUGIN(name) {{ ... }} "
                                 "function; see <armsim/controllers/plugin.h>)", path));
  if (abi() != kPluginAbiVersion)
    throw InputError(fmt::format("plugin '{}': built for plug-in ABI {}, this armsim has {}: rebuild it "
                                 "against this armsim's package", path, abi(), kPluginAbiVersion));
  registering() = file.string();
  try {
    reg();
  } catch (...) {
    registering().clear();
    throw;
  }
  registering().clear();
  loaded().push_back(file.string());
}

}  // namespace armsim
