#pragma once
// SplitMix64: a tiny portable generator. The standard library's distributions
// differ between implementations; this one gives the same seeded terrains,
// cities and rollouts everywhere.

#include <cmath>
#include <cstdint>

namespace cred {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}

  uint64_t Next() {
    uint64_t x = (state_ += 0x9E3779B97F4A7C15ull);
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n), n >= 1 (bias below 2^-40 for street-sized n).
  int Below(int n) { return static_cast<int>((Next() >> 11) % static_cast<uint64_t>(n)); }
  // Standard normal (Box–Muller).
  double Normal() {
    const double u = 1.0 - Uniform();  // (0, 1]
    const double v = Uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * v);
  }

 private:
  uint64_t state_;
};

// A seed for stream `index` of `seed`, so rollout k does not depend on how
// many rollouts come before it.
inline uint64_t StreamSeed(uint64_t seed, uint64_t index) {
  SplitMix64 a(seed);
  SplitMix64 b(a.Next() ^ (index * 0xD1B54A32D192ED03ull));
  return b.Next();
}

}  // namespace cred
