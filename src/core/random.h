// Deterministic randomness: every consumer gets its own stream derived from (seed, index),
// never from a global generator or a thread id, so results do not depend on scheduling.
#pragma once

#include <cstdint>
#include <random>

namespace psfm {

// SplitMix64 mixing of (seed, stream index) into a 64-bit generator seed.
inline uint64_t DeriveSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

using Rng = std::mt19937_64;

inline Rng MakeRng(uint64_t seed, uint64_t stream = 0) { return Rng(DeriveSeed(seed, stream)); }

}  // namespace psfm
