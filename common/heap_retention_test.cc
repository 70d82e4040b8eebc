#include "common/heap_retention.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>
#include <cstring>

namespace cred {
namespace {

void* volatile g_sink;  // so the compiler keeps the allocations

// A block above glibc's largest self-adjusted mmap threshold (32 MB): without
// RetainFreedMemory it is mapped on its own and unmapped when freed, so every
// allocation of it faults its pages in anew.
constexpr size_t kBlock = size_t{48} << 20;
static_assert(kBlock < kRetainedBlockBytes);

TEST(HeapRetentionTest, AFreedLargeBlockStaysInTheHeapForTheNextAllocation) {
  RetainFreedMemory();
  const struct mallinfo2 before = mallinfo2();
  void* block = std::malloc(kBlock);
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBlock);
  g_sink = block;
  const struct mallinfo2 held = mallinfo2();
  // From the heap, not a mapping of its own.
  EXPECT_EQ(held.hblkhd, before.hblkhd);
  EXPECT_GE(held.uordblks, kBlock);
  std::free(block);
  const struct mallinfo2 freed = mallinfo2();
  // Not trimmed: the heap keeps its size, now free.
  EXPECT_EQ(freed.arena, held.arena);
  EXPECT_GE(freed.fordblks, kBlock);

  // The next allocation of the same size takes that memory: the heap does not grow.
  void* again = std::malloc(kBlock);
  ASSERT_NE(again, nullptr);
  std::memset(again, 2, kBlock);
  g_sink = again;
  EXPECT_EQ(mallinfo2().arena, held.arena);
  std::free(again);
}

}  // namespace
}  // namespace cred
