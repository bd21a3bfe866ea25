/// @file
/// A parallel loop over independent work items on a few threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace hlmpc {

/// Number of worker threads for a request: `requested` if positive, else one per hardware thread
/// (at least 1), never more than `items` (but at least 1).
inline int worker_count(int requested, std::size_t items) {
  int n = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  n = std::max(n, 1);
  return static_cast<int>(std::min<std::size_t>(n, std::max<std::size_t>(items, 1)));
}

/// Calls `f(worker, i)` for every i in [0, count) on `workers` threads, `worker` in
/// [0, workers) naming the thread (the calling thread is worker 0), so that each worker can own
/// its state. Items are handed out in increasing order. If a call throws, no further item starts
/// and the first exception is rethrown once all threads have stopped.
template <class F>
void parallel_for(std::size_t count, int workers, F&& f) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex mutex;
  auto work = [&](int worker) {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        f(worker, i);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!error) error = std::current_exception();
        next = count;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace hlmpc
