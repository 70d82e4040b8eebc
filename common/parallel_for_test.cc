#include "common/parallel_for.h"

#include <gtest/gtest.h>
#include <sched.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace cred {
namespace {

// A sum whose rounding depends on the order of its terms.
double OrderedSum(const std::vector<double>& terms) {
  double s = 0.0;
  for (double t : terms) s += t;
  return s;
}

TEST(ParallelForTest, EveryIndexRunsOnceAndResultsMatchOneThread) {
  const int n = 1000;
  std::vector<double> serial(n), parallel(n);
  auto value = [](int i) { return std::sin(0.1 * i) / (1.0 + i); };
  ParallelFor(n, 1, [&](int i) { serial[i] = value(i); });
  std::vector<std::atomic<int>> calls(n);
  ParallelFor(n, 4, [&](int i) {
    parallel[i] = value(i);
    ++calls[i];
  });
  for (int i = 0; i < n; ++i) EXPECT_EQ(calls[i].load(), 1) << "index " << i;
  EXPECT_EQ(OrderedSum(parallel), OrderedSum(serial));
}

TEST(ParallelForTest, EachIndexKeepsItsTaskHoweverManyThreadsTheMachineHas) {
  // Task t runs i = t, t + threads, ... in that order on one thread, so
  // per-task partial sums reduce the same way on any machine.
  const int n = 97, threads = 3;
  std::vector<std::thread::id> ran_on(n);
  std::vector<std::vector<int>> order(threads);
  std::mutex mutex;
  ParallelFor(n, threads, [&](int i) {
    std::lock_guard<std::mutex> lock(mutex);
    ran_on[i] = std::this_thread::get_id();
    order[i % threads].push_back(i);
  });
  for (int i = threads; i < n; ++i) EXPECT_EQ(ran_on[i], ran_on[i % threads]) << "index " << i;
  for (int t = 0; t < threads; ++t) {
    ASSERT_FALSE(order[t].empty());
    EXPECT_EQ(order[t].front(), t);
    for (size_t k = 1; k < order[t].size(); ++k) EXPECT_EQ(order[t][k], order[t][k - 1] + threads);
  }
}

TEST(ParallelForTest, RethrowsTheLowestTasksExceptionAfterAllFinish) {
  std::atomic<int> ran{0};
  try {
    ParallelFor(8, 4, [&](int i) {
      ++ran;
      if (i == 3) throw std::runtime_error("task 3");
      if (i == 1) throw std::runtime_error("task 1");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 1");
  }
  // Each task stops at its first exception: tasks 1 and 3 (i = 1, 3) run
  // no later index; tasks 0 and 2 run both of theirs.
  EXPECT_EQ(ran.load(), 6);
}

TEST(ParallelForTest, NestedAndConcurrentCallsComplete) {
  // Callers on several threads, each nesting a parallel loop in a parallel
  // loop: pool threads busy with one call are skipped by the others, so
  // none waits for another's work.
  std::atomic<long> total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 6; ++c) {
    callers.emplace_back([&] {
      for (int r = 0; r < 20; ++r) {
        ParallelFor(4, 4, [&](int) { ParallelFor(5, 2, [&](int j) { total += j; }); });
      }
    });
  }
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(total.load(), 6L * 20 * 4 * (0 + 1 + 2 + 3 + 4));
}

TEST(ParallelForTest, OnePoolThreadBoundToEachAllowedCpu) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(sched_getaffinity(0, sizeof allowed, &allowed), 0);
  std::vector<int> expected;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &allowed)) expected.push_back(c);
  }
  EXPECT_EQ(internal::PoolCpus(), expected);
}

}  // namespace
}  // namespace cred
