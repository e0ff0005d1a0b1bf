#include <armsim/core/subprocess.h>

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <stdexcept>

#include <armsim/core/interrupt.h>

extern char** environ;

namespace armsim {

std::string find_executable(const std::string& name) {
  auto executable = [](const std::string& p) {
    struct stat st;
    return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(p.c_str(), X_OK) == 0;
  };
  if (name.find('/') != std::string::npos) return executable(name) ? name : "";
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    if (executable(candidate)) return candidate;
  }
  return "";
}

pid_t spawn_child(const std::vector<std::string>& args, int stdin_fd, int stdout_fd, int stderr_fd,
                  const std::string& cwd) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdin_fd >= 0) posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO);
  if (stdout_fd >= 0) posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDOUT_FILENO);
  if (stderr_fd >= 0) posix_spawn_file_actions_adddup2(&actions, stderr_fd, STDERR_FILENO);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  // Its own process group: a terminal's Ctrl-C reaches armsim alone, which then stops the child.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start {}: {}", args[0], std::strerror(rc)));
  return pid;
}

int wait_child(pid_t pid, struct rusage* usage, bool forward_signal) {
  int status = 0;
  const timespec pause{0, 10'000'000};  // 10 ms: a prompt stop, no busy waiting
  while (true) {
    const pid_t r = wait4(pid, &status, WNOHANG, usage);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) throw std::runtime_error(fmt::format("wait4: {}", std::strerror(errno)));
    if (const int s = interrupt_signal()) {
      if (forward_signal) {
        kill(pid, s);
        for (int i = 0; i < 500; ++i) {  // 5 s to clean up
          if (wait4(pid, &status, WNOHANG, usage) == pid) throw Interrupted(s);
          nanosleep(&pause, nullptr);
        }
      }
      kill(pid, SIGKILL);
      while (wait4(pid, &status, 0, usage) < 0 && errno == EINTR) {
      }
      throw Interrupted(s);
    }
    nanosleep(&pause, nullptr);
  }
}

int run_child(const std::vector<std::string>& args, const std::string& cwd, std::string* output) {
  int fds[2] = {-1, -1};
  if (output && pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(fmt::format("pipe: {}", std::strerror(errno)));
  pid_t pid = -1;
  try {
    pid = spawn_child(args, -1, fds[1], -1, cwd);
  } catch (...) {
    if (output) close(fds[0]), close(fds[1]);
    throw;
  }
  if (output) close(fds[1]);
  if (output) {
    char buf[4096];
    while (true) {
      pollfd p{fds[0], POLLIN, 0};
      if (poll(&p, 1, 10) > 0) {
        const ssize_t n = read(fds[0], buf, sizeof buf);
        if (n > 0) output->append(buf, static_cast<size_t>(n));
        if (n == 0 || (n < 0 && errno != EINTR)) break;
      }
      if (interrupt_signal()) break;  // wait_child kills and throws
    }
    close(fds[0]);
  }
  return wait_child(pid);
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return fmt::format("exit status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("killed by signal {}", WTERMSIG(status));
  return fmt::format("wait status {}", status);
}

}  // namespace armsim
