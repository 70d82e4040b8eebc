#pragma once
// Derives independent, reproducible seeds from a base seed and a stream index
// (SplitMix64 finaliser), so every round, environment and rollout has its own
// stream and a run is reproducible from its one session seed.

#include <cstdint>

namespace cred {

inline uint64_t DeriveSeed(uint64_t base, uint64_t stream) {
  uint64_t z = base + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace cred
