#include <armsim/core/parallel.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

#include <armsim/core/interrupt.h>

namespace armsim {

std::size_t pool_size(int requested) {
  if (requested > 0) return static_cast<std::size_t>(requested);
  return std::max(1u, std::thread::hardware_concurrency());
}

std::size_t parallel_for(std::size_t total, std::size_t jobs, const std::function<void(std::size_t)>& task) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&]() {
    while (!interrupt_signal() && !failed) {
      const std::size_t i = next++;
      if (i >= total) return;
      try {
        task(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  const std::size_t threads = std::min(std::max<std::size_t>(jobs, 1), total);
  if (threads == 1) {
    worker();  // no thread for a pool of one: the same order, easier to debug
  } else {
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
  return std::min(next.load(), total);
}

BatchProgress::BatchProgress(std::size_t total, std::string label, bool quiet, std::size_t already_done)
    : total_(total),
      done_(already_done),
      start_done_(already_done),
      label_(std::move(label)),
      quiet_(quiet),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void BatchProgress::done(const std::string& line) {
  const std::lock_guard<std::mutex> lock(mutex_);
  ++done_;
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = static_cast<double>(done_ - start_done_) / std::max(elapsed, 1e-9);
  const double left = static_cast<double>(total_ - done_) / rate;
  if (!line.empty()) {
    fmt::print(stderr, "[{}/{}] {} ({:.0f} s elapsed, about {:.0f} s left)\n", done_, total_, line, elapsed, left);
    return;
  }
  // Redrawn at most 5 times a second, and at the end.
  if (done_ != total_ && std::chrono::duration<double>(now - last_draw_).count() < 0.2) return;
  last_draw_ = now;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(kWidth * static_cast<double>(done_) / static_cast<double>(std::max<std::size_t>(total_, 1)));
  bar_.update(fmt::format("  {} [{}{}] {}/{}, {:.2f}/s, about {:.0f} s left   ", label_, std::string(filled, '#'),
                          std::string(kWidth - filled, '.'), done_, total_, rate, left));
}

void BatchProgress::finish() {
  const std::lock_guard<std::mutex> lock(mutex_);
  bar_.finish();
}

}  // namespace armsim
