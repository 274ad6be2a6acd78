#include "stereobs/core/random.h"

#include <Random123/philox.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/philox_lanes.h"
#include "stereobs/core/portable_math.h"

namespace stereobs {

std::array<uint32_t, 4> RandomStream::Block(uint64_t b) const {
  const r123::Philox4x32 philox;
  const r123::Philox4x32::ctr_type ctr = {{static_cast<uint32_t>(b), static_cast<uint32_t>(b >> 32),
                                           image_index,
                                           (static_cast<uint32_t>(stream) << 8) | hypothesis}};
  const r123::Philox4x32::key_type key = {
      {static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)}};
  const auto out = philox(ctr, key);
  return {out[0], out[1], out[2], out[3]};
}

void RandomStream::Words(uint64_t first_block, size_t count, uint32_t* out) const {
  const uint64_t blocks = count;
  WordsOfRuns(&first_block, &blocks, 1, out);
}

void RandomStream::WordsOfRuns(const uint64_t* first, const uint64_t* count, size_t runs,
                               uint32_t* out) const {
  // Philox4x32-10 (Salmon et al. 2011), many blocks at a time (philox_lanes.cpp); checked
  // against Random123's Block() in random_test.cpp. The runs' counters are laid out a chunk at
  // a time, so that the vector lanes are full across the runs.
  constexpr size_t kChunk = 256;
  const uint32_t c2 = image_index, c3 = (static_cast<uint32_t>(stream) << 8) | hypothesis;
  const uint32_t k0 = static_cast<uint32_t>(seed), k1 = static_cast<uint32_t>(seed >> 32);
  uint32_t lo[kChunk], hi[kChunk];
  size_t n = 0;
  for (size_t r = 0; r < runs; ++r) {
    for (uint64_t block = first[r], left = count[r]; left > 0;) {
      const size_t m = static_cast<size_t>(std::min<uint64_t>(left, kChunk - n));
      for (size_t i = 0; i < m; ++i) {
        lo[n + i] = static_cast<uint32_t>(block + i);
        hi[n + i] = static_cast<uint32_t>((block + i) >> 32);
      }
      n += m, block += m, left -= m;
      if (n == kChunk) {
        PhiloxBlocks(lo, hi, n, c2, c3, k0, k1, out);
        out += 4 * n;
        n = 0;
      }
    }
  }
  if (n > 0) PhiloxBlocks(lo, hi, n, c2, c3, k0, k1, out);
}

__attribute__((target_clones("avx512f", "avx2", "default"))) void UniformsFromWordPairs(
    const uint32_t* __restrict words, size_t n, double* __restrict out) {
  constexpr uint64_t kTwo52Bits = 0x4330000000000000;  // the double 2^52
  for (size_t i = 0; i < n; ++i) {
    const uint64_t bits =
        ((static_cast<uint64_t>(words[2 * i]) << 32) | words[2 * i + 1]) >> 12;  // < 2^52
    const double value = std::bit_cast<double>(bits | kTwo52Bits) - 0x1p52;      // == bits
    out[i] = (value + 0.5) * 0x1p-52;
  }
}

double RandomStream::UniformAt(uint64_t k) const {
  const auto block = Block(k >> 1);
  const int w = static_cast<int>(k & 1) * 2;
  return UniformFromWords(block[w], block[w + 1]);
}

double RandomStream::NormalAt(uint64_t k) const { return NormalQuantile(UniformAt(k)); }

uint32_t CounterRng::NextWord() {
  if (used_ == 4) {
    words_ = stream_.Block(block_++);
    used_ = 0;
  }
  return words_[used_++];
}

double CounterRng::Uniform() {
  const uint32_t hi = NextWord();
  const uint32_t lo = NextWord();
  return UniformFromWords(hi, lo);
}

double CounterRng::Normal() { return NormalQuantile(Uniform()); }

uint64_t CounterRng::Poisson(double mean) {
  STEREOBS_CHECK(mean >= 0.0 && std::isfinite(mean));
  constexpr double kPiece = 128.0;
  uint64_t total = 0;
  double remaining = mean;
  while (remaining > 0.0) {
    const double m = remaining > kPiece ? kPiece : remaining;
    remaining -= m;
    // Sum of independent Poisson counts is Poisson with the summed mean.
    const double u = Uniform();
    double p = PortableExp(-m);
    double cdf = p;
    uint64_t k = 0;
    // The bound only stops a CDF that rounding keeps just below u (tail mass < 1e-300).
    const uint64_t bound = static_cast<uint64_t>(m + 40.0 * std::sqrt(m) + 100.0);
    while (u > cdf && k < bound) {
      ++k;
      p *= m / static_cast<double>(k);
      cdf += p;
    }
    total += k;
  }
  return total;
}

}  // namespace stereobs
