// Progress of long work on stderr: on a terminal one line redrawn in place; in a log file or a
// pipe whole lines, few of them, so that a log stays readable (no carriage returns).
#pragma once

#include <chrono>
#include <functional>
#include <string>

namespace armsim {

// Whether stderr is a terminal (a redrawn line reads well there, not in a file).
bool stderr_is_terminal();

// One progress line. On a terminal every update() redraws it ("\r"); otherwise update() keeps the
// text and writes it as a line at most once per `interval_s`, and finish() writes the last text
// if it was not written yet, so a log gets the first, one every interval and the final state.
class ProgressLine {
 public:
  explicit ProgressLine(double interval_s = 5.0);
  void update(const std::string& text);
  // Ends the line: a newline on a terminal, the pending text elsewhere. Safe to call twice.
  void finish();

 private:
  bool terminal_;
  double interval_s_;
  std::chrono::steady_clock::time_point last_written_;
  bool written_once_ = false;
  std::string pending_;  // not a terminal: the newest text not yet written
  bool open_ = false;    // a terminal: a line is drawn and not yet ended
};

// "  LABEL  NN%" every 10 % (and at 100 %, then the line ends), for RunOptions::progress and the
// like (fraction done in [0, 1]); empty when `quiet`.
std::function<void(double)> progress_printer(const std::string& label, bool quiet);

}  // namespace armsim
