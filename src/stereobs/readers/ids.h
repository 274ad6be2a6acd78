// The reader study's reproducible draws: case ids, pairings and orders from one recorded seed,
// by a counter-based generator (SplitMix64 of seed, stream and counter), so that the same seed
// gives the same study and the same orders on any machine and standard library.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace stereobs::readers {

// Streams of draws, one per use.
inline constexpr uint64_t kStreamCaseIds = 1, kStreamTrainingIds = 2, kStreamTrials = 3,
                          kStreamTrainingTrials = 5, kStreamReaderSeed = 7, kStreamOrder = 8;

// Draw `counter` of stream `stream` of `seed`: 64 uniform bits.
inline uint64_t UniformBits(uint64_t seed, uint64_t stream, uint64_t counter) {
  uint64_t z = seed ^ (stream * 0x9e3779b97f4a7c15ULL) ^ (counter * 0xbf58476d1ce4e5b9ULL);
  for (int round = 0; round < 2; ++round) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
  }
  return z;
}

// A permutation of 0 .. n-1 (Fisher-Yates; each index by an unbiased bounded draw).
inline std::vector<size_t> Permutation(size_t n, uint64_t seed, uint64_t stream) {
  std::vector<size_t> p(n);
  for (size_t i = 0; i < n; ++i) p[i] = i;
  uint64_t counter = 0;
  for (size_t i = n; i > 1; --i) {
    // The largest multiple of i below 2^64, so that every j is equally likely.
    const uint64_t limit = UINT64_MAX - UINT64_MAX % i;
    uint64_t r;
    do r = UniformBits(seed, stream, counter++);
    while (r >= limit);
    std::swap(p[i - 1], p[r % i]);
  }
  return p;
}

// "c001" .. "c120": the prefix and n, zero-padded to the digits of `count`.
inline std::string NumberedId(const char* prefix, size_t n, size_t count) {
  std::string number = std::to_string(n);
  const size_t digits = std::max<size_t>(2, std::to_string(count).size());
  if (number.size() < digits) number.insert(0, digits - number.size(), '0');
  return prefix + number;
}

}  // namespace stereobs::readers
