#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <system_error>

#include <armsim/core/data_dirs.h>

namespace armsim {
namespace fs = std::filesystem;
namespace {

// The file holding this code: the Python module (a shared object) when Python loaded it, else
// the running program, which links the library statically.
fs::path code_file() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&code_file), &info) && info.dli_fname) {
    const std::string name = info.dli_fname;
    if (name.find(".so") != std::string::npos) return fs::path(name);
  }
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec);
}

}  // namespace

std::vector<fs::path> data_dirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("ARMSIM_DATA_DIR"); env && *env) dirs.emplace_back(env);
  dirs.emplace_back(".");
  std::error_code ec;
  const fs::path code = code_file();
  const fs::path file = code.empty() ? code : fs::weakly_canonical(code, ec);
  const fs::path build = fs::weakly_canonical(ARMSIM_BUILD_DIR, ec);
  const fs::path dir = file.parent_path();
  const auto [end, _] = std::mismatch(build.begin(), build.end(), dir.begin(), dir.end());
  if (!file.empty() && !build.empty() && end == build.end()) {
    dirs.emplace_back(ARMSIM_SOURCE_DIR);
  } else {
    const bool module = file.extension() == ".so";
    const fs::path installed_in =
        (module ? fs::path(ARMSIM_INSTALL_PYTHONDIR) / "armsim" : fs::path(ARMSIM_INSTALL_BINDIR)).lexically_normal();
    fs::path prefix = dir;
    for (auto it = installed_in.begin(); it != installed_in.end() && !prefix.empty(); ++it)
      prefix = prefix.parent_path();
    if (!file.empty()) dirs.push_back(prefix / ARMSIM_INSTALL_DATADIR);
    dirs.emplace_back(ARMSIM_DEFAULT_DATA_DIR);
  }
  return dirs;
}

}  // namespace armsim
