#include "runtime.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "support.h"

extern char** environ;

namespace armsim::test {
namespace fs = std::filesystem;

Outcome run_in(const std::string& cwd, const std::string& args, const std::string& prefix) {
  // Through a bash script: $'...' quoting and ulimit -f in KiB, whatever /bin/sh is.
  const std::string err_file = cwd + "/../stderr.txt", script = cwd + "/../command.sh";
  std::ofstream(script) << "cd '" << cwd << "' || exit 99\n" << prefix << "\nexec " << ARMSIM_BINARY << " " << args
                        << " 2>'" << err_file << "'\n";
  const CommandResult r = run_command("bash '" + script + "'");
  return {r.exit_code, r.output, read_file(err_file)};
}

Outcome run_and_signal(const std::string& cwd, const std::vector<std::string>& args, int signal,
                       const std::string& ready, double delay_s) {
  std::vector<std::string> all = {ARMSIM_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out_file = cwd + "/../stdout.txt", err_file = cwd + "/../stderr.txt";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  posix_spawn_file_actions_addopen(&actions, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid;
  Outcome o;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) return o;
  posix_spawn_file_actions_destroy(&actions);
  const auto start = std::chrono::steady_clock::now();
  std::string ready_path = ready;
  if (const size_t at = ready_path.find("{pid}"); at != std::string::npos) ready_path.replace(at, 5, std::to_string(pid));
  // Waits for `ready` (at most 60 s), unless the command ends first.
  int status = 0;
  bool ended = false;
  while (!ready_path.empty() && !fs::exists(ready_path) && std::chrono::steady_clock::now() - start < std::chrono::seconds(60))
    if ((ended = waitpid(pid, &status, WNOHANG) == pid)) break;
    else std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!ended) {
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
    kill(pid, signal);
    waitpid(pid, &status, 0);
  }
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.out = read_file(out_file);
  o.err = read_file(err_file);
  return o;
}

std::vector<std::string> tree(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    out.push_back(fs::relative(it->path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> partials(const std::string& dir) {
  std::vector<std::string> out;
  for (const std::string& p : tree(dir))
    if (fs::path(p).filename().string().find(".partial") != std::string::npos) out.push_back(p);
  return out;
}

std::string scene_copy(const std::string& name, const std::string& extra, const std::string& dir,
                       const std::string& file) {
  const std::string path = dir + "/" + file;
  std::ofstream(path) << shipped_scene_text(name) << "\n" << extra;
  return path;
}

std::string blowup_scene(const std::string& dir) {
  const std::string blow_up = "[[events]]\ntime_s = 0.0\npayload_kg = 100.0\n[[events]]\ntime_s = 1.5\npayload_kg = 0.0\n";
  std::string arm = read_file(arm_model_path());
  const std::string elbow = "<joint name=\"elbow\" type=\"hinge\"";
  arm.replace(arm.find(elbow), elbow.size(), elbow + " stiffness=\"2e5\"");
  std::ofstream(dir + "/stiff_arm.xml") << arm;
  std::string scene = read_file(scene_copy("rectangle", blow_up, dir, "blowup.toml"));
  const std::string model = "model = \"" + arm_model_path() + "\"";
  scene.replace(scene.find(model), model.size(), "model = \"stiff_arm.xml\"");
  std::ofstream(dir + "/blowup.toml") << scene;
  return dir + "/blowup.toml";
}

}  // namespace armsim::test
