#pragma once
// Runs fn(i) for every i in [0, n) on up to `threads` threads, this one
// among them. Each i is handed to a fixed task (i mod threads), so a result
// that depends only on i is the same however many threads run: callers that
// reduce afterwards in the order of i get bit-identical answers to a plain
// loop. The first exception thrown (by the lowest-numbered task) is
// rethrown after every task has finished.
//
// The threads besides the caller come from one pool per process: a thread
// bound to each CPU the process may run on (its affinity mask when the pool
// starts, at the first call), kept for the life of the process. A call
// offers its tasks to the idle pool threads bound to CPUs other than the
// caller's, then runs every task none of them has taken yet, and returns
// when all have run. So concurrent and nested calls never wait for each
// other's threads, and with one CPU the work runs on the caller alone.
//
// Why bound threads: a thread started or woken for a burst of a few
// milliseconds is placed on its waker's CPU by some kernels, which then run
// the burst on one core while the other idles (the virtual machines this
// project is measured on, docs/benchmarks.md: a burst of 2 × 1 ms with a new
// thread is no faster there than on one thread); a thread bound to another
// CPU usually starts there at once, and a task it has not taken when the
// caller is done with its own is run by the caller.

#include <algorithm>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace cred {

// The thread count that `requested` stands for: itself when > 0, else the
// machine's cores.
inline int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

namespace internal {
// Runs task(t) for every t in [0, tasks) on the caller and idle pool
// threads, each t once; returns when all have run. task must not throw.
void RunOnPool(int tasks, const std::function<void(int)>& task);
// The CPU each pool thread is bound to (-1 where binding failed), one per
// CPU of the process's affinity mask when the pool started; starts the pool.
std::vector<int> PoolCpus();
}  // namespace internal

template <class Fn>
void ParallelFor(int n, int threads, Fn&& fn) {
  threads = std::clamp(threads, 1, std::max(1, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::vector<std::exception_ptr> errors(threads);
  internal::RunOnPool(threads, [&](int t) {
    try {
      for (int i = t; i < n; i += threads) fn(i);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace cred
