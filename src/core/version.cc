#include <armsim/core/version.h>

#include <fmt/format.h>

#include "armsim_build_info.h"

namespace armsim {

const char* version() { return ARMSIM_VERSION; }
const char* git_revision() { return ARMSIM_GIT_REVISION; }

std::string version_line(const char* mujoco_version) {
  return fmt::format("armsim {} (git {}), MuJoCo {}", version(), git_revision(), mujoco_version);
}

}  // namespace armsim
