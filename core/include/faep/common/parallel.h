// A minimal fork-join loop for independent work items (the tour's path searches).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace faep {

// Calls fn(i) for every i in [0, n) on up to `threads` threads (the caller's included) and returns
// when all are done. Items are handed out one at a time, so uneven items balance. fn must be safe
// to call concurrently for different i (write only to slot i). The first exception thrown by fn
// is rethrown here after all threads have stopped. threads <= 1 or n <= 1: a plain loop.
template <class Fn>
void parallelFor(size_t n, int threads, Fn&& fn) {
  const size_t t = std::min<size_t>(n, static_cast<size_t>(std::max(1, threads)));
  if (t <= 1) {
    for (size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  auto work = [&] {
    for (size_t i = next++; i < n && !failed.load(std::memory_order_relaxed); i = next++) {
      try {
        fn(i);
      } catch (...) {
        if (!failed.exchange(true)) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(t - 1);
  for (size_t k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace faep
