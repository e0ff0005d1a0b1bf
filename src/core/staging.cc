#include <armsim/core/staging.h>

#include <fcntl.h>
#include <fmt/format.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>

namespace armsim {
namespace fs = std::filesystem;

namespace {

// "out/r/" and "out/r" are the same destination; the temporary goes beside it.
std::string strip_trailing_slashes(std::string p) {
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  return p;
}

// The manifest's entries if `dir` is an armsim output, and nothing else is in it.
bool is_replaceable_directory(const fs::path& dir, std::string& stranger) {
  std::set<std::string> entries;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) entries.insert(e.path().filename().string());
  if (ec) {
    stranger = ec.message();
    return false;
  }
  if (entries.empty()) return true;
  std::set<std::string> listed = {kManifestName};
  try {
    std::ifstream in(dir / kManifestName);
    if (!in) throw std::runtime_error("no manifest");
    const nlohmann::json manifest = nlohmann::json::parse(in);
    for (const auto& name : manifest.at("entries")) listed.insert(name.get<std::string>());
  } catch (const std::exception&) {
    stranger = *entries.begin();
    return false;
  }
  for (const std::string& e : entries)
    if (!listed.count(e)) {
      stranger = e;
      return false;
    }
  return true;
}

[[noreturn]] void fail_io(const std::string& path, const std::string& what, int err) {
  throw std::runtime_error(fmt::format("{}: {} ({})", path, what, std::strerror(err)));
}

}  // namespace

void check_path_option(const std::string& value, const std::string& option) {
  if (value.empty()) throw InputError(option + ": empty path");
  for (const unsigned char c : value)
    if (c < 0x20 || c == 0x7f)
      throw InputError(fmt::format("{}: the path holds a control byte (0x{:02x}); armsim refuses such names", option, c));
}

void check_output_directory(const std::string& dir_in, const std::string& option) {
  check_path_option(dir_in, option);
  const std::string dir = strip_trailing_slashes(dir_in);
  const std::string leaf = fs::path(dir).filename().string();
  if (leaf == "." || leaf == ".." || dir == "/")
    throw InputError(fmt::format("{} {}: name the output directory itself (e.g. out/run1)", option, dir_in));
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) return check_output_file(dir, option);  // parents must be creatable
  if (!fs::is_directory(st)) throw InputError(fmt::format("{} {}: exists and is not a directory", option, dir_in));
  std::string stranger;
  if (!is_replaceable_directory(dir, stranger))
    throw InputError(fmt::format("{} {}: a non-empty directory armsim did not write (it holds '{}'); name a new "
                                 "directory, or empty this one",
                                 option, dir_in, stranger));
}

void check_output_file(const std::string& path_in, const std::string& option) {
  check_path_option(path_in, option);
  const std::string path = strip_trailing_slashes(path_in);
  if (fs::is_directory(path)) throw InputError(fmt::format("{} {}: is a directory", option, path_in));
  // The nearest existing ancestor must be a directory (a file there makes creation impossible).
  for (fs::path p = fs::path(path).parent_path(); !p.empty(); p = p.parent_path()) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (fs::exists(st)) {
      if (!fs::is_directory(st)) throw InputError(fmt::format("{} {}: {} is not a directory", option, path_in, p.string()));
      if (access(p.c_str(), W_OK | X_OK) != 0)
        throw InputError(fmt::format("{} {}: cannot write in {} ({})", option, path_in, p.string(), std::strerror(errno)));
      // access() says yes to root everywhere; creating a file is the real test (e.g. /sys, a
      // read-only mount). The probe is removed at once, so nothing stays.
      // Per process and per call: the threads of a sweep write beside each other.
      static std::atomic<unsigned long> probes{0};
      const fs::path probe = p / fmt::format(".armsim-probe-{}-{}", getpid(), probes++);
      const int fd = open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
      if (fd < 0)
        throw InputError(fmt::format("{} {}: cannot write in {} ({})", option, path_in, p.string(), std::strerror(errno)));
      close(fd);
      unlink(probe.c_str());
      return;
    }
    if (p == p.parent_path()) return;
  }
}

Staged::Staged(const std::string& final_path, Kind kind, const std::string& option)
    : final_(strip_trailing_slashes(final_path)), kind_(kind) {
  if (kind == Kind::kDirectory)
    check_output_directory(final_, option);
  else
    check_output_file(final_, option);
  for (fs::path p = fs::path(final_).parent_path(); !p.empty() && !fs::exists(p); p = p.parent_path()) {
    created_parents_.push_back(p.string());
    if (p == p.parent_path()) break;
  }
  std::error_code ec;
  for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it)
    if (!fs::create_directory(*it, ec) && !fs::is_directory(*it)) {
      // Keep only the ones made: the destructor removes them.
      created_parents_.erase(created_parents_.begin(), it.base());
      discard();
      throw InputError(fmt::format("{} {}: cannot create directory {} ({})", option, final_path, *it,
                                   ec ? ec.message() : "exists"));
    }
  if (kind == Kind::kFile) {
    temp_ = final_ + ".partial";
    return;
  }
  temp_ = fmt::format("{}.partial-{}", final_, getpid());
  fs::remove_all(temp_, ec);  // a leftover of a killed process that had this id
  if (!fs::create_directory(temp_, ec)) {
    const std::string why = ec.message();
    temp_.clear();
    discard();
    throw InputError(fmt::format("{} {}: cannot create {}.partial-{} ({})", option, final_path, final_, getpid(), why));
  }
}

Staged::~Staged() {
  if (!committed_) discard();
}

// A constructor that throws runs no destructor: both call this.
void Staged::discard() {
  std::error_code ec;
  if (!temp_.empty()) fs::remove_all(temp_, ec);
  for (const std::string& p : created_parents_) fs::remove(p, ec);  // only if empty: never others' files
}

void Staged::commit(const std::string& written_by, bool even_if_interrupted) {
  if (kind_ == Kind::kFile) {
    if (std::rename(temp_.c_str(), final_.c_str()) != 0) fail_io(final_, "cannot rename into place", errno);
    committed_ = true;
    return;
  }
  if (!even_if_interrupted) throw_if_interrupted();
  nlohmann::json entries = nlohmann::json::array();
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(temp_)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  for (const std::string& n : names) entries.push_back(n);
  write_file(temp_ + "/" + kManifestName,
             nlohmann::json{{"written_by", written_by}, {"entries", entries}}.dump(2) + "\n");
  // Absent or empty: one rename. Otherwise swap with the old output (checked again: it may have
  // changed while armsim ran), then delete the old one, now at the temporary name.
  if (std::rename(temp_.c_str(), final_.c_str()) == 0) {
    committed_ = true;
    return;
  }
  if (errno != ENOTEMPTY && errno != EEXIST) fail_io(final_, "cannot rename the output directory into place", errno);
  std::string stranger;
  if (!is_replaceable_directory(final_, stranger))
    throw std::runtime_error(fmt::format("{}: now holds '{}', which armsim did not write; the new output ({}) is discarded",
                                         final_, stranger, temp_));
  if (renameat2(AT_FDCWD, temp_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) != 0) {
    // Filesystems without the atomic exchange: move the old one aside first.
    const std::string old = fmt::format("{}.old-{}", final_, getpid());
    if (std::rename(final_.c_str(), old.c_str()) != 0) fail_io(final_, "cannot move the previous output aside", errno);
    if (std::rename(temp_.c_str(), final_.c_str()) != 0) {
      const int err = errno;
      std::rename(old.c_str(), final_.c_str());
      fail_io(final_, "cannot rename the output directory into place", err);
    }
    temp_ = old;
  }
  committed_ = true;
  std::error_code ec;
  fs::remove_all(temp_, ec);  // the previous output
}

void write_file(const std::string& path, const std::string& text) {
  Staged staged(path, Staged::Kind::kFile, "output");
  write_whole_file(staged.path(), text);
  staged.commit();
}

void write_whole_file(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw InputError(fmt::format("{}: cannot write ({})", path, std::strerror(errno)));
  const char* p = text.data();
  size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      fail_io(path, "write failed", err);
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (::close(fd) != 0) fail_io(path, "write failed", errno);
}

}  // namespace armsim
