#include "common/memo_cache.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace cred {
namespace {

TEST(MemoCacheTest, ComputesEachKeyOnceAndReturnsTheSameValue) {
  MemoCache<int> cache;
  int calls = 0;
  auto square = [&](double x) { return cache.GetOrCompute({x}, [&] { ++calls; return static_cast<int>(x * x); }); };
  EXPECT_EQ(square(3), 9);
  EXPECT_EQ(square(3), 9);
  EXPECT_EQ(square(4), 16);
  EXPECT_EQ(calls, 2);
  // Keys are exact: a different last bit is another key.
  EXPECT_EQ(cache.GetOrCompute({3.0000000000000004}, [&] { ++calls; return -1; }), -1);
  EXPECT_EQ(calls, 3);
}

TEST(MemoCacheTest, StaysWithinItsCapacity) {
  MemoCache<double> cache(4);
  for (int i = 0; i < 10; ++i) cache.GetOrCompute({static_cast<double>(i)}, [&] { return 2.0 * i; });
  EXPECT_LE(cache.size(), 4u);
  EXPECT_EQ(cache.GetOrCompute({9.0}, [] { return -1.0; }), 18.0);
}

TEST(MemoCacheTest, ConcurrentCallersAgree) {
  MemoCache<long> cache;
  std::atomic<int> calls{0};
  std::vector<long> seen(8);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 200; ++i)
        seen[t] += cache.GetOrCompute({static_cast<double>(i % 10)}, [&] { ++calls; return long{i % 10}; });
    });
  for (auto& thread : threads) thread.join();
  for (long s : seen) EXPECT_EQ(s, seen[0]);
  EXPECT_GE(calls.load(), 10);
  EXPECT_EQ(cache.size(), 10u);
}

}  // namespace
}  // namespace cred
