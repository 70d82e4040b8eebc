#pragma once
// Keeps the memory a process frees for its next allocations instead of
// handing it back to the kernel.
//
// glibc returns a freed block above its mmap threshold to the kernel at once
// (munmap) and trims the heap's free top above its trim threshold, and it
// moves both thresholds at run time, so whether a pattern of allocations is
// served from memory already mapped depends on what the process freed
// before. Memory handed back is faulted in again by the next allocation, at
// about 8 µs a page on the VMs of docs/scaling.md. A planner worker builds a
// Box2D world for every Lunar Lander rollout (about 46 a plan) and freed
// each one's blocks back to the kernel: about 750 page faults a plan, 14 %
// of its planning time (docs/scaling.md).

#include <cstddef>

namespace cred {

// Blocks up to this size come from the heap (glibc: M_MMAP_THRESHOLD).
inline constexpr size_t kRetainedBlockBytes = size_t{64} << 20;
// The heap is not trimmed while its free top is smaller (M_TRIM_THRESHOLD).
inline constexpr size_t kRetainedTopBytes = size_t{256} << 20;

// Fixes both thresholds for the whole process (every thread's arena). Call
// it first in main: it affects the allocations after it. The cost is memory
// a process used once and does not use again: it stays mapped, up to
// kRetainedTopBytes of heap top. Throws std::runtime_error if glibc refuses.
void RetainFreedMemory();

}  // namespace cred
