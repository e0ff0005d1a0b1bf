// The version of this build: the project's version (CMakeLists.txt) and the source tree's git
// revision when it was built ("unknown" outside a git checkout, "-dirty" with uncommitted changes).
#pragma once

#include <string>

namespace armsim {

const char* version();
const char* git_revision();
// "armsim 0.1.0 (git 0123456789ab), MuJoCo 2.2.2" for mujoco_version = mj_versionString().
std::string version_line(const char* mujoco_version);

}  // namespace armsim
