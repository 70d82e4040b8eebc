#pragma once
// Runs fn(i) for every i in [0, n) on up to `threads` threads, this one
// among them. Each i is handed to a fixed thread (i mod threads), so a result
// that depends only on i is the same however many threads run: callers that
// reduce afterwards in the order of i get bit-identical answers to a plain
// loop. The first exception thrown (by the lowest-numbered thread) is
// rethrown after every thread has finished.

#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace cred {

// The thread count that `requested` stands for: itself when > 0, else the
// machine's cores.
inline int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

template <class Fn>
void ParallelFor(int n, int threads, Fn&& fn) {
  threads = std::clamp(threads, 1, std::max(1, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::vector<std::exception_ptr> errors(threads);
  auto run = [&](int t) {
    try {
      for (int i = t; i < n; i += threads) fn(i);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (std::thread& thread : pool) thread.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace cred
