// Bad inputs, table driven (issue 8, "Trust"): every row of tests/bad_inputs/*.toml becomes one
// test that builds a fresh directory (a shipped scene with its model and weights copied beside it,
// then edited as the row says), runs build/armsim there and checks what a user must be able to
// trust: the exit code, a message naming the file and the field (or the option), and that nothing
// is left behind (no output, no *.partial, no MUJOCO_LOG.TXT, no changed or removed input, no
// child process still running). The format of a row is described in tests/bad_inputs/README.md.
//
// The tables are read when the test program starts (test discovery): after editing a table,
// rebuild armsim_tests (e.g. `touch tests/test_bad_inputs.cc`) so that CTest sees the new rows.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <toml++/toml.h>
#include <vector>

#include "support.h"

namespace armsim {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Fixed, neutral names inside a case's directory: paths in messages must not be able to satisfy
// a "names the field" check by accident (the directory itself is just c<N>).
constexpr const char* kSceneFile = "scene.toml";
constexpr const char* kModel = "arm3.xml";
constexpr const char* kWeights = "weights.json";
constexpr const char* kOut = "armsim_out";

struct Case {
  std::string table;  // file stem: scene, mjcf, ...
  std::string id;
  std::string name;   // the GoogleTest parameter name
  int index = 0;
  std::shared_ptr<toml::table> row;
  std::string error;  // a problem of the row itself (unknown field, wrong type): the test fails with it
};

struct Tables {
  std::vector<Case> cases;
  std::map<std::string, int> count;  // per table
  std::vector<std::string> errors;   // a table that does not parse, duplicate ids
};

std::string bad_inputs_dir() { return test::source_path("tests/bad_inputs"); }

const std::set<std::string>& known_fields() {
  static const std::set<std::string> f = {
      "id",        "base",           "set",           "remove",          "replace",          "mjcf_replace",
      "weights_set", "weights_remove", "weights_replace", "weights_truncate", "files",          "dirs",
      "args",      "exit",           "stderr",        "signal",          "after_s",          "ulimit_f",
      "left",      "timeout_s"};
  return f;
}

// Strict checks of one row; returns the first problem or "".
std::string validate_row(const std::string& table, const toml::table& row) {
  for (const auto& [k, v] : row)
    if (!known_fields().count(std::string(k.str()))) return "unknown field '" + std::string(k.str()) + "'";
  const auto need_string = [&](const char* k, bool required) -> std::string {
    const toml::node* n = row.get(k);
    if (!n) return required ? std::string("missing field '") + k + "'" : "";
    return n->is_string() ? "" : std::string("field '") + k + "' must be a string";
  };
  const auto string_array = [&](const char* k, int inner) -> std::string {
    const toml::node* n = row.get(k);
    if (!n) return "";
    const toml::array* a = n->as_array();
    if (!a) return std::string("field '") + k + "' must be an array";
    for (const toml::node& e : *a) {
      if (inner == 0 && !e.is_string()) return std::string("field '") + k + "': elements must be strings";
      if (inner > 0) {
        const toml::array* p = e.as_array();
        if (!p || p->size() != static_cast<size_t>(inner) || !(*p)[0].is_string() || !(*p)[1].is_string())
          return std::string("field '") + k + "': elements must be [\"old\", \"new\"]";
      }
    }
    return "";
  };
  const auto string_table = [&](const char* k) -> std::string {
    const toml::node* n = row.get(k);
    if (!n) return "";
    const toml::table* t = n->as_table();
    if (!t) return std::string("field '") + k + "' must be a table";
    for (const auto& [key, v] : *t)
      if (!v.is_string()) return std::string("field '") + k + "." + std::string(key.str()) + "' must be a string";
    return "";
  };
  for (const std::string& e :
       {need_string("id", true), need_string("args", true), need_string("base", false), need_string("signal", false),
        need_string("left", false), string_array("remove", 0), string_array("stderr", 0), string_array("dirs", 0),
        string_array("weights_remove", 0), string_array("replace", 2), string_array("mjcf_replace", 2),
        string_array("weights_replace", 2), string_table("set"), string_table("weights_set"), string_table("files")})
    if (!e.empty()) return e;
  const std::string id = row["id"].value_or(std::string());
  if (id.rfind(table + ".", 0) != 0) return "id '" + id + "' must start with '" + table + ".'";
  if (id.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789._-") != std::string::npos)
    return "id '" + id + "': use a-z, 0-9, '.', '_', '-'";
  if (!row["exit"].is_integer()) return "field 'exit' (an integer) is required";
  if (const auto b = row["base"].value<std::string>(); b && !fs::is_regular_file(test::source_path("models/scenes/" + *b + ".toml")))
    return "base '" + *b + "': no such shipped scene";
  const std::string left = row["left"].value_or(std::string("nothing"));
  if (left != "nothing" && left != "incomplete") return "left must be \"nothing\" or \"incomplete\"";
  const auto sig = row["signal"].value<std::string>();
  if (sig) {
    if (*sig != "INT" && *sig != "TERM") return "signal must be \"INT\" or \"TERM\"";
    if (!row["after_s"].is_number()) return "a signal needs after_s (a number)";
    const int want = *sig == "INT" ? 130 : 143;
    if (row["exit"].value_or(0) != want) return "signal " + *sig + " expects exit " + std::to_string(want);
  } else {
    if (row.contains("after_s")) return "after_s without signal";
    const toml::array* s = row["stderr"].as_array();
    if (!s || s->empty()) return "stderr: at least one substring (the file and the field, or the option)";
  }
  if (row.contains("ulimit_f") && !(row["ulimit_f"].is_integer() && row["ulimit_f"].value_or(0) > 0))
    return "ulimit_f must be a positive integer (512-byte blocks)";
  if (row.contains("weights_truncate") && !(row["weights_truncate"].is_integer() && row["weights_truncate"].value_or(-1) >= 0))
    return "weights_truncate must be an integer >= 0 (bytes kept)";
  if (row.contains("timeout_s") && !row["timeout_s"].is_number()) return "timeout_s must be a number";
  if ((row.contains("set") || row.contains("remove") || row.contains("replace")) && !row.contains("base"))
    return "set/remove/replace edit the base scene: give base";
  return "";
}

std::string gtest_name(const std::string& id) {
  std::string n = id;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

const Tables& tables() {
  static const Tables t = [] {
    Tables out;
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(bad_inputs_dir(), ec))
      if (e.path().extension() == ".toml") files.push_back(e.path());
    if (ec) out.errors.push_back(bad_inputs_dir() + ": " + ec.message());
    std::sort(files.begin(), files.end());
    std::set<std::string> ids, names;
    for (const fs::path& f : files) {
      const std::string stem = f.stem().string();
      toml::table doc;
      try {
        doc = toml::parse_file(f.string());
      } catch (const toml::parse_error& e) {
        out.errors.push_back(f.filename().string() + ":" + std::to_string(e.source().begin.line) + ": " +
                             std::string(e.description()));
        continue;
      }
      for (const auto& [k, v] : doc)
        if (k.str() != "case") out.errors.push_back(f.filename().string() + ": unknown top-level key '" + std::string(k.str()) + "'");
      const toml::array* rows = doc["case"].as_array();
      out.count[stem] = 0;
      if (!rows) continue;
      for (size_t i = 0; i < rows->size(); ++i) {
        Case c;
        c.table = stem;
        c.index = static_cast<int>(out.cases.size());
        const toml::table* row = (*rows)[i].as_table();
        c.row = std::make_shared<toml::table>(row ? *row : toml::table{});
        c.error = row ? validate_row(stem, *row) : "not a table";
        c.id = (*c.row)["id"].value_or(stem + ".row" + std::to_string(i));
        c.name = gtest_name(c.id);
        if (!ids.insert(c.id).second) out.errors.push_back("duplicate id '" + c.id + "'");
        // GoogleTest aborts on duplicate parameter names: keep them apart, the count test fails.
        while (!names.insert(c.name).second) c.name += "_dup";
        if (!c.error.empty()) c.error = f.filename().string() + " case '" + c.id + "': " + c.error;
        ++out.count[stem];
        out.cases.push_back(std::move(c));
      }
    }
    return out;
  }();
  return t;
}

// ---- building a case's directory ---------------------------------------------------------------

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_all(const fs::path& p, const std::string& text) {
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

// Replaces the first occurrence; a row whose old text is not there is a broken row.
void replace_first(std::string& text, const std::string& from, const std::string& to, const std::string& what) {
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error(what + ": text not found: " + from);
  text.replace(at, from.size(), to);
}

void apply_replacements(std::string& text, const toml::table& row, const char* field) {
  if (const toml::array* a = row[field].as_array())
    for (const toml::node& e : *a) {
      const toml::array& p = *e.as_array();
      replace_first(text, *p[0].value<std::string>(), *p[1].value<std::string>(), field);
    }
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream in(key);
  for (std::string p; std::getline(in, p, '.');) parts.push_back(p);
  return parts;
}

bool is_index(const std::string& s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos; }

// Walks a dotted key ("controllers.nmpc.weights", "events.0.time_s"); creates missing tables when
// `create`. Returns the node holding the last part (a table or an array) or null.
toml::node* parent_of(toml::table& doc, const std::vector<std::string>& parts, bool create) {
  toml::node* cur = &doc;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* next = nullptr;
    if (toml::table* t = cur->as_table()) {
      next = t->get(parts[i]);
      if (!next && create) next = &t->insert_or_assign(parts[i], toml::table{}).first->second;
    } else if (toml::array* a = cur->as_array(); a && is_index(parts[i])) {
      const size_t k = std::stoul(parts[i]);
      next = k < a->size() ? a->get(k) : nullptr;
    }
    if (!next) return nullptr;
    cur = next;
  }
  return cur;
}

void set_key(toml::table& doc, const std::string& key, const std::string& value_text) {
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value_text);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error("set " + key + ": value is not TOML (" + std::string(e.description()) + "): " + value_text);
  }
  const std::vector<std::string> parts = split_key(key);
  toml::node* parent = parent_of(doc, parts, true);
  if (toml::table* t = parent ? parent->as_table() : nullptr) {
    t->insert_or_assign(parts.back(), *parsed.get("v"));
  } else if (toml::array* a = parent ? parent->as_array() : nullptr; a && is_index(parts.back()) &&
                                                                       std::stoul(parts.back()) < a->size()) {
    a->replace(a->cbegin() + static_cast<std::ptrdiff_t>(std::stoul(parts.back())), *parsed.get("v"));
  } else {
    throw std::runtime_error("set " + key + ": no such place in the scene");
  }
}

void remove_key(toml::table& doc, const std::string& key) {
  const std::vector<std::string> parts = split_key(key);
  toml::node* parent = parent_of(doc, parts, false);
  toml::table* t = parent ? parent->as_table() : nullptr;
  if (!t || !t->contains(parts.back())) throw std::runtime_error("remove " + key + ": not in the scene");
  t->erase(parts.back());
}

// The shipped scene, made to run from the case's directory: the model and the network weights
// are the copies beside it.
std::string row_scene_text(const toml::table& row) {
  const std::string base = *row["base"].value<std::string>();
  std::string text = read_all(test::source_path("models/scenes/" + base + ".toml"));
  if (text.find("model = \"../arm3.xml\"") != std::string::npos) {
    replace_first(text, "model = \"../arm3.xml\"", std::string("model = \"") + kModel + "\"", "base scene");
    replace_first(text, "[controllers.nmpc]\n", std::string("[controllers.nmpc]\nweights = \"") + kWeights + "\"\n",
                  "base scene");
  } else {  // another shipped arm (the PUMA's scenes): its model and default weights stay in the source tree
    replace_first(text, "model = \"../", "model = \"" + test::source_path("models/"), "base scene");
  }
  if (row.contains("set") || row.contains("remove")) {
    // Structured edits re-serialise the document; `replace` then applies to that text (use a
    // string marker set here to splice in text TOML cannot hold, e.g. 1e999).
    toml::table doc = toml::parse(text);
    // Remove first, so that a row can replace a table by a value of another type.
    if (const toml::array* r = row["remove"].as_array())
      for (const toml::node& k : *r) remove_key(doc, *k.value<std::string>());
    if (const toml::table* s = row["set"].as_table())
      for (const auto& [k, v] : *s) set_key(doc, std::string(k.str()), *v.value<std::string>());
    std::ostringstream s;
    s << doc << "\n";
    text = s.str();
  }
  apply_replacements(text, row, "replace");
  return text;
}

std::string weights_text(const toml::table& row) {
  std::string text = read_all(test::source_path("models/arm3.neural.json"));
  if (row.contains("weights_set") || row.contains("weights_remove")) {
    nlohmann::json doc = nlohmann::json::parse(text);
    if (const toml::array* r = row["weights_remove"].as_array())
      for (const toml::node& k : *r) {
        const nlohmann::json::json_pointer p(*k.value<std::string>());
        nlohmann::json& parent = doc.at(p.parent_pointer());
        if (parent.is_array())
          parent.erase(std::stoul(p.back()));
        else if (parent.erase(p.back()) != 1)
          throw std::runtime_error("weights_remove " + p.to_string() + ": not in the file");
      }
    if (const toml::table* s = row["weights_set"].as_table())
      for (const auto& [k, v] : *s) doc[nlohmann::json::json_pointer(std::string(k.str()))] = nlohmann::json::parse(*v.value<std::string>());
    text = doc.dump(1) + "\n";
  }
  apply_replacements(text, row, "weights_replace");
  if (const auto n = row["weights_truncate"].value<int64_t>()) text.resize(std::min<size_t>(text.size(), *n));
  return text;
}

void build_case_dir(const fs::path& dir, const toml::table& row) {
  std::string model = read_all(test::arm_model_path());
  apply_replacements(model, row, "mjcf_replace");
  write_all(dir / kModel, model);
  write_all(dir / kWeights, weights_text(row));
  if (row.contains("base")) write_all(dir / kSceneFile, row_scene_text(row));
  if (const toml::array* d = row["dirs"].as_array())
    for (const toml::node& n : *d) fs::create_directories(dir / *n.value<std::string>());
  // Last, so that a row can also overwrite scene.toml or the copies.
  if (const toml::table* f = row["files"].as_table())
    for (const auto& [k, v] : *f) write_all(dir / std::string(k.str()), *v.value<std::string>());
}

// What the directory holds: path -> type and content (files are small; symlinks by target).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> s;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string rel = fs::relative(it->path(), dir).string();
    if (it->is_symlink()) s[rel] = "link:" + fs::read_symlink(it->path()).string();
    else if (it->is_directory()) s[rel] = "dir";
    else s[rel] = "file:" + read_all(it->path());
  }
  return s;
}

// ---- running armsim ----------------------------------------------------------------------------

struct Outcome {
  int exit_code = -1;  // as a shell reports it: 128 + N when killed by signal N
  int killed_by = 0;
  bool timed_out = false, children_left = false;
  std::string out, err;
};

std::string substitute(std::string s, const std::map<std::string, std::string>& vars) {
  for (const auto& [k, v] : vars)
    for (size_t at; (at = s.find(k)) != std::string::npos;) s.replace(at, k.size(), v);
  return s;
}

// Runs `command` with /bin/sh in `dir`, in its own process group, stdout and stderr through
// pipes (which `ulimit -f` does not limit). SIGINT goes to the group, as a terminal's Ctrl-C does;
// SIGTERM to the process only, as `kill` does.
Outcome run_row_in(const fs::path& dir, const std::string& command, const std::string& signal_name, double after_s,
               long ulimit_blocks, double timeout_s) {
  int out_pipe[2], err_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    setpgid(0, 0);
    if (chdir(dir.c_str()) != 0) _exit(127);
    const int devnull = open("/dev/null", O_RDONLY);
    dup2(devnull, 0);
    dup2(out_pipe[1], 1);
    dup2(err_pipe[1], 2);
    // The product must handle these itself: start from the defaults a shell would give it.
    for (int s : {SIGINT, SIGTERM, SIGXFSZ, SIGPIPE, SIGHUP}) signal(s, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    // A bad input must not take the shared machine's memory (a billion neurons): 6 GB of
    // address space is far above what any good run maps, software GL included. Not under
    // AddressSanitizer, whose shadow memory reserves terabytes of address space up front; its
    // allocator's own limit stands in (hard_rss_limit_mb in scripts/sanitizer-env).
    if (!test::kAddressSanitizer) {
      const rlimit as{rlim_t{6} << 30, rlim_t{6} << 30};
      setrlimit(RLIMIT_AS, &as);
    }
    if (ulimit_blocks > 0) {
      const rlimit lim{static_cast<rlim_t>(ulimit_blocks) * 512, static_cast<rlim_t>(ulimit_blocks) * 512};
      setrlimit(RLIMIT_FSIZE, &lim);
    }
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  close(out_pipe[1]);
  close(err_pipe[1]);
  Outcome o;
  const auto start = Clock::now();
  const auto since = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  bool signalled = signal_name.empty(), exited = false;
  int status = 0;
  double exited_at = 0;
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&o.out, &o.err};
  int open_pipes = 2;
  while (open_pipes > 0 || !exited) {
    if (!exited && waitpid(pid, &status, WNOHANG) == pid) exited = true, exited_at = since();
    if (exited && open_pipes > 0 && since() - exited_at > 2.0) break;  // a child of armsim holds the pipes
    if (!exited && !signalled && since() >= after_s) {
      if (signal_name == "INT") kill(-pid, SIGINT);
      else kill(pid, SIGTERM);
      signalled = true;
    }
    if (!exited && since() > timeout_s) {
      o.timed_out = true;
      kill(-pid, SIGKILL);
      waitpid(pid, &status, 0);
      exited = true;
      exited_at = since();
    }
    if (open_pipes == 0) {
      usleep(5000);
      continue;
    }
    if (poll(fds, 2, 20) > 0)
      for (int i = 0; i < 2; ++i)
        if (fds[i].fd >= 0 && (fds[i].revents & (POLLIN | POLLHUP | POLLERR))) {
          char buf[65536];
          const ssize_t n = read(fds[i].fd, buf, sizeof buf);
          if (n > 0) {
            sinks[i]->append(buf, static_cast<size_t>(n));
          } else if (n == 0 || errno != EINTR) {
            close(fds[i].fd);
            fds[i].fd = -1;
            --open_pipes;
          }
        }
  }
  for (pollfd& f : fds)
    if (f.fd >= 0) close(f.fd);
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) o.killed_by = WTERMSIG(status), o.exit_code = 128 + o.killed_by;
  // Anything of armsim's (ffmpeg, gnuplot) still running would go on writing: report and end it.
  // Under AddressSanitizer, LeakSanitizer's tracer task (same process group) can outlive the exit
  // by a moment: give it up to 2 s there; elsewhere nothing may remain at all.
  for (int waited_ms = 0; test::kAddressSanitizer && waited_ms < 2000 && kill(-pid, 0) == 0; waited_ms += 20)
    usleep(20000);
  if (kill(-pid, 0) == 0) {
    o.children_left = true;
    kill(-pid, SIGKILL);
  }
  return o;
}

// CTest shows the parameter: the row's id, not its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.id; }

class BadInput : public ::testing::TestWithParam<Case> {};

TEST_P(BadInput, IsRejectedCleanly) {
  const Case& c = GetParam();
  ASSERT_TRUE(c.error.empty()) << c.error;
  const toml::table& row = *c.row;
  const fs::path dir = fs::temp_directory_path() / "armsim_bad_inputs" / std::to_string(getpid()) / ("c" + std::to_string(c.index));
  fs::remove_all(dir);
  fs::create_directories(dir);
  try {
    build_case_dir(dir, row);
  } catch (const std::exception& e) {
    FAIL() << "tests/bad_inputs/" << c.table << ".toml case '" << c.id << "' cannot be built: " << e.what();
  }
  const std::map<std::string, std::string> vars = {
      {"{dir}", dir.string()}, {"{scene}", kSceneFile}, {"{out}", kOut}, {"{model}", kModel}, {"{weights}", kWeights},
      {"{source}", test::source_path("")}};
  const std::string args_template = *row["args"].value<std::string>();
  // The output path: the argument word that holds {out} (so `--out {out}.mp4` watches the video).
  std::string out_path;
  {
    std::istringstream words(args_template);
    for (std::string w; words >> w;)
      if (w.find("{out}") != std::string::npos) {
        w.erase(std::remove(w.begin(), w.end(), '\''), w.end());
        w.erase(std::remove(w.begin(), w.end(), '"'), w.end());
        out_path = substitute(w, vars);
      }
  }
  const std::string args = substitute(args_template, vars);
  const auto before = snapshot(dir);
  const std::string sig = row["signal"].value_or(std::string());
  const Outcome o = run_row_in(dir, "exec " + std::string(ARMSIM_BINARY) + " " + args, sig, row["after_s"].value_or(0.0),
                           row["ulimit_f"].value_or(int64_t{0}), row["timeout_s"].value_or(30.0));
  ASSERT_FALSE(o.timed_out) << "case " << c.id << ": did not finish within the timeout (killed): armsim " << args
                            << "\n  stderr: " << o.err.substr(0, 2000);

  // Every problem of the run, collected into one failure that names them all.
  std::vector<std::string> problems;
  const int want = row["exit"].value_or(0);
  if (o.exit_code != want)
    problems.push_back("exit " + std::to_string(o.exit_code) +
                       (o.killed_by ? " (killed by signal " + std::to_string(o.killed_by) + ")" : "") + ", expected " +
                       std::to_string(want));
  std::string missing;
  if (const toml::array* s = row["stderr"].as_array())
    for (const toml::node& n : *s)
      if (o.err.find(*n.value<std::string>()) == std::string::npos) missing += " '" + *n.value<std::string>() + "'";
  if (!missing.empty()) problems.push_back("stderr does not name" + missing);
  if (o.out.find("WARNING") != std::string::npos) problems.push_back("MuJoCo WARNING on stdout");
  if (o.children_left) problems.push_back("a child process of armsim still ran after it exited");

  // Nothing left: every entry after the run was there before and unchanged, except (left =
  // "incomplete") the outputs written so far, when an INCOMPLETE marker inside the output path
  // (or beside an output file) says so.
  const bool marker_ok = row["left"].value_or(std::string("nothing")) == "incomplete";
  const auto after = snapshot(dir);
  const fs::path out(out_path);
  const auto is_marker = [&](const fs::path& p) {
    const std::string name = p.filename().string();
    return name.find("INCOMPLETE") != std::string::npos &&
           (p.parent_path() == out || (p.parent_path() == out.parent_path() && name.rfind(out.filename().string(), 0) == 0));
  };
  bool marked = false;
  for (const auto& [rel, what] : after) marked = marked || (what != "dir" && is_marker(rel));
  const auto allowed_marker = [&](const std::string& rel, const std::string&) {
    if (!marker_ok || !marked || out_path.empty()) return false;
    const fs::path p(rel);
    if (is_marker(p) || p == out) return true;
    for (fs::path up = p.parent_path(); !up.empty(); up = up.parent_path())
      if (up == out) return true;  // an output written so far, under the marked folder
    return false;
  };
  std::string left, changed, removed;
  for (const auto& [rel, what] : after) {
    const std::string name = fs::path(rel).filename().string();
    const auto was = before.find(rel);
    const bool is_partial = name.size() > 8 && name.compare(name.size() - 8, 8, ".partial") == 0;
    if (was == before.end() && (name == "MUJOCO_LOG.TXT" || is_partial || !allowed_marker(rel, what.substr(0, what.find(':')))))
      left += " " + rel + (what == "dir" ? "/" : "");
    else if (was != before.end() && was->second != what)
      changed += " " + rel;
  }
  for (const auto& [rel, what] : before)
    if (!after.count(rel)) removed += " " + rel;
  if (!left.empty()) problems.push_back("left behind:" + left);
  if (!changed.empty()) problems.push_back("input changed:" + changed);
  if (!removed.empty()) problems.push_back("input removed:" + removed);

  if (!problems.empty()) {
    std::string summary;
    for (const std::string& p : problems) summary += (summary.empty() ? "" : "; ") + p;
    ADD_FAILURE() << "BAD-INPUT " << c.id << ": " << summary << "\n  armsim " << args
                  << "\n  stderr: " << o.err.substr(0, 1500) << (o.out.empty() ? "" : "\n  stdout: " + o.out.substr(0, 500));
  }
  if (!HasFailure()) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::remove(dir.parent_path(), ec);  // only when empty
  }
}

std::string param_name(const ::testing::TestParamInfo<Case>& info) { return info.param.name; }

INSTANTIATE_TEST_SUITE_P(Table, BadInput, ::testing::ValuesIn(tables().cases), param_name);

TEST(BadInputTables, AtLeast150CasesCountedPerTable) {
  const Tables& t = tables();
  int total = 0;
  std::ostringstream counts;
  for (const auto& [table, n] : t.count) {
    counts << "  tests/bad_inputs/" << table << ".toml: " << n << " cases\n";
    total += n;
  }
  std::cout << "bad-input table:\n" << counts.str() << "  total: " << total << " cases\n";
  RecordProperty("bad_input_cases", total);
  for (const std::string& e : t.errors) ADD_FAILURE() << e;
  for (const Case& c : t.cases)
    if (!c.error.empty()) ADD_FAILURE() << c.error;
  for (const char* table : {"scene", "mjcf", "weights", "cli", "runtime"})
    EXPECT_TRUE(t.count.count(table)) << "tests/bad_inputs/" << table << ".toml is missing";
  EXPECT_GE(total, 150) << counts.str();
}

}  // namespace
}  // namespace armsim
