#include <armsim/core/progress.h>

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <memory>

namespace armsim {

bool stderr_is_terminal() { return isatty(fileno(stderr)) == 1; }

ProgressLine::ProgressLine(double interval_s) : terminal_(stderr_is_terminal()), interval_s_(interval_s) {}

void ProgressLine::update(const std::string& text) {
  if (terminal_) {
    fmt::print(stderr, "\r{}", text);
    open_ = true;
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (written_once_ && std::chrono::duration<double>(now - last_written_).count() < interval_s_) {
    pending_ = text;
    return;
  }
  fmt::print(stderr, "{}\n", text);
  last_written_ = now;
  written_once_ = true;
  pending_.clear();
}

void ProgressLine::finish() {
  if (terminal_) {
    if (open_) fmt::print(stderr, "\n");
    open_ = false;
    return;
  }
  if (!pending_.empty()) fmt::print(stderr, "{}\n", pending_);
  pending_.clear();
}

std::function<void(double)> progress_printer(const std::string& label, bool quiet) {
  if (quiet) return nullptr;
  // Every 10 % is few enough lines for a log: no time throttling (interval 0).
  auto line = std::make_shared<ProgressLine>(0.0);
  return [label, line, last = -1](double f) mutable {
    const int pct = static_cast<int>(f * 100);
    if (pct / 10 == last / 10 && pct != 100) return;
    last = pct;
    line->update(fmt::format("  {:<28} {:3d}%", label, pct));
    if (pct >= 100) line->finish();
  };
}

}  // namespace armsim
