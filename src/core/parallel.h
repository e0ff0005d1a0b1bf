// Independent tasks on a pool of threads: league, bench and sweep runs. Each task owns what it
// mutates (its plant, its controller, its mjData), so the results do not depend on the pool's size.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

#include <armsim/core/progress.h>

namespace armsim {

// The pool size for --jobs: `requested` if positive, else one thread per core.
std::size_t pool_size(int requested);

// Calls task(i) for every i in [0, total) on min(jobs, total) threads, each claiming the next
// index. Stops claiming when a task throws or SIGINT / SIGTERM arrives; after every thread has
// joined, rethrows the first exception. Returns how many tasks were claimed (total unless stopped).
std::size_t parallel_for(std::size_t total, std::size_t jobs, const std::function<void(std::size_t)>& task);

// Progress of a batch on stderr, safe to call from the pool's threads. done(line) counts one task:
// with a line, it prints "[k/N] LINE (E s elapsed, about L s left)"; without, it redraws one bar,
// "  LABEL [#####.....] k/N, R/s, about L s left". Nothing when quiet.
class BatchProgress {
 public:
  BatchProgress(std::size_t total, std::string label, bool quiet, std::size_t already_done = 0);
  void done(const std::string& line = "");
  void finish();  // ends the bar's line

 private:
  std::mutex mutex_;
  std::size_t total_, done_, start_done_;
  std::string label_;
  bool quiet_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  ProgressLine bar_;
};

}  // namespace armsim
