// Shared by the libFuzzer targets and their replay programs: a private scratch directory, and
// MuJoCo error handlers that turn mju_error (which by default exits the process, hiding the
// input from libFuzzer) into an abort with the message, so it is reported as a finding.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace armsim::fuzz {

// A fresh directory under $TMPDIR, removed at normal exit; kept after a crash for inspection.
class ScratchDir {
 public:
  ScratchDir() {
    const std::string pattern = (std::filesystem::temp_directory_path() / "armsim_fuzz_XXXXXX").string();
    std::string buf = pattern;
    if (!mkdtemp(buf.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    path_ = buf;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_bytes(const std::filesystem::path& file, const uint8_t* data, size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out.flush()) {
    std::perror(file.c_str());
    std::abort();
  }
}

// MuJoCo's compiler installs its own throwing handler while it compiles, so a mju_error that
// reaches ours escaped the loader: the armsim command would exit(1) without naming the field.
inline void mujoco_error(const char* message) {
  std::fprintf(stderr, "fuzz: mju_error outside the compiler: %s\n", message);
  std::abort();
}
inline void mujoco_warning(const char*) {}  // not a finding; and keeps MUJOCO_LOG.TXT from being written

inline void install_mujoco_handlers() {
  mju_user_error = mujoco_error;
  mju_user_warning = mujoco_warning;
}

// Anything but the reader's documented exception is a finding: abort so that libFuzzer saves it.
[[noreturn]] inline void unexpected_exception(const char* target) {
  try {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz %s: unexpected exception: %s\n", target, e.what());
  } catch (...) {
    std::fprintf(stderr, "fuzz %s: unexpected non-std exception\n", target);
  }
  std::abort();
}

}  // namespace armsim::fuzz
