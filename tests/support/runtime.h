// Helpers of the runtime tests (issue 8): armsim run in a directory of its own, with a signal
// after a delay, or under a file-size limit; listings of what it left behind.
#pragma once

#include <string>
#include <vector>

namespace armsim::test {

struct Outcome {
  int exit_code = -1;  // -1 if killed by a signal
  std::string out, err;
};

// Runs `armsim ARGS` (a shell-quoted string) with the working directory `cwd`, stdout and
// stderr apart; `prefix` goes before exec (e.g. "ulimit -f 50;").
Outcome run_in(const std::string& cwd, const std::string& args, const std::string& prefix = "");

// Starts `armsim ARGS` in `cwd`; once `ready` exists (a path, "{pid}" standing for armsim's
// process id; "" to skip) waits `delay_s` more and sends `signal`; returns the outcome.
Outcome run_and_signal(const std::string& cwd, const std::vector<std::string>& args, int signal,
                       const std::string& ready, double delay_s);

// Every path under `dir` (recursive), relative to it, sorted.
std::vector<std::string> tree(const std::string& dir);
// Those of tree(dir) whose name holds ".partial".
std::vector<std::string> partials(const std::string& dir);

// A copy of shipped scene `name` with its model path made absolute and `extra` appended, written
// to `dir`/`file`; returns the path.
std::string scene_copy(const std::string& name, const std::string& extra, const std::string& dir,
                       const std::string& file);

// A legal scene that blows up at a known time, written to `dir` (blowup.toml and stiff_arm.xml):
// a stiff elbow spring (2e5 N m/rad) that the 1 ms semi-implicit Euler step integrates only while
// a 100 kg payload adds inertia; the payload is released at 1.5 s and the elbow's accelerations
// pass MuJoCo's 1e10 limit a few steps later ("t = 1.50x s"). (Scenes refuse out-of-range
// disturbances and starts, so these cannot make a blow-up any more.) Returns the scene's path.
std::string blowup_scene(const std::string& dir);

}  // namespace armsim::test
