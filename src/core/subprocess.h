// Child processes (gnuplot, ffmpeg, ffprobe): started in their own process group, so a terminal's
// Ctrl-C reaches armsim alone, which then stops them itself (killed and waited) and cleans up.
#pragma once

#include <spawn.h>
#include <sys/resource.h>
#include <sys/types.h>

#include <string>
#include <vector>

namespace armsim {

// The full path of `name` found on PATH (or `name` itself if it contains a '/' and is executable);
// empty if there is none.
std::string find_executable(const std::string& name);

// Starts `argv` (argv[0] a full path) in its own process group, in `cwd` (empty: armsim's), with
// the given descriptors as its stdin, stdout and stderr (-1: armsim's own). Returns its pid;
// std::runtime_error "cannot start ARGV0: REASON" if it cannot start. Every child is started here.
pid_t spawn_child(const std::vector<std::string>& argv, int stdin_fd = -1, int stdout_fd = -1, int stderr_fd = -1,
                  const std::string& cwd = "");

// Waits for `pid`, polling the interrupt flag: on SIGINT / SIGTERM the child is killed and
// waited, then Interrupted is thrown. Returns the wait status. With `usage`, also the child's
// resource use (wait4; ru_maxrss: its peak resident memory in KiB). With `forward_signal`, the
// signal is passed on to the child instead, which gets a few seconds to stop by itself (an armsim
// child then marks its output INCOMPLETE) before it is killed.
int wait_child(pid_t pid, struct rusage* usage = nullptr, bool forward_signal = false);

// Runs `argv` (argv[0] a full path) in `cwd` (empty: armsim's) and waits as above. With
// `output`, the child's stdout is captured there. Returns the wait status; std::runtime_error if
// it cannot start.
int run_child(const std::vector<std::string>& argv, const std::string& cwd = "", std::string* output = nullptr);

// "exit status N" or "killed by signal N", for messages.
std::string describe_status(int status);

}  // namespace armsim
