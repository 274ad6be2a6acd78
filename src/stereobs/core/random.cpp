#include "stereobs/core/random.h"

#include <Random123/philox.h>

#include <cmath>

#include "stereobs/core/check.h"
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

namespace {

constexpr size_t kLanes = 64;
constexpr size_t kShortLanes = 16;  // for short runs, such as the rows of a study's region

// Ten Philox4x32 rounds on L counters at once, structure of arrays. Integer arithmetic only, so
// every clone (chosen at run time for the processor) gives the same bits.
template <size_t L>
__attribute__((always_inline)) inline void Rounds(uint32_t* __restrict x0, uint32_t* __restrict x1,
                                                  uint32_t* __restrict x2, uint32_t* __restrict x3,
                                                  uint32_t k0, uint32_t k1) {
  constexpr uint64_t kM0 = 0xD2511F53, kM1 = 0xCD9E8D57;
  constexpr uint32_t kW0 = 0x9E3779B9, kW1 = 0xBB67AE85;
  for (int round = 0; round < 10; ++round) {
    for (size_t l = 0; l < L; ++l) {
      const uint64_t p0 = kM0 * static_cast<uint64_t>(x0[l]);
      const uint64_t p1 = kM1 * static_cast<uint64_t>(x2[l]);
      const uint32_t y0 = static_cast<uint32_t>(p1 >> 32) ^ x1[l] ^ k0;
      const uint32_t y2 = static_cast<uint32_t>(p0 >> 32) ^ x3[l] ^ k1;
      x1[l] = static_cast<uint32_t>(p1);
      x3[l] = static_cast<uint32_t>(p0);
      x0[l] = y0;
      x2[l] = y2;
    }
    k0 += kW0;
    k1 += kW1;
  }
}

__attribute__((target_clones("avx512f", "default"))) void PhiloxRounds(uint32_t* __restrict x0,
                                                                       uint32_t* __restrict x1,
                                                                       uint32_t* __restrict x2,
                                                                       uint32_t* __restrict x3,
                                                                       uint32_t k0, uint32_t k1) {
  Rounds<kLanes>(x0, x1, x2, x3, k0, k1);
}

__attribute__((target_clones("avx512f", "default"))) void PhiloxRoundsShort(
    uint32_t* __restrict x0, uint32_t* __restrict x1, uint32_t* __restrict x2,
    uint32_t* __restrict x3, uint32_t k0, uint32_t k1) {
  Rounds<kShortLanes>(x0, x1, x2, x3, k0, k1);
}

}  // namespace

void RandomStream::Words(uint64_t first_block, size_t count, uint32_t* out) const {
  const uint64_t blocks = count;
  WordsOfRuns(&first_block, &blocks, 1, out);
}

void RandomStream::WordsOfRuns(const uint64_t* first, const uint64_t* count, size_t runs,
                               uint32_t* out) const {
  // Philox4x32-10 (Salmon et al. 2011), many blocks at a time; checked against Random123's
  // Block() in random_test.cpp.
  const uint32_t c2 = image_index, c3 = (static_cast<uint32_t>(stream) << 8) | hypothesis;
  const uint32_t k0 = static_cast<uint32_t>(seed), k1 = static_cast<uint32_t>(seed >> 32);
  alignas(64) uint32_t x0[kLanes], x1[kLanes], x2[kLanes], x3[kLanes];
  uint64_t total = 0;
  for (size_t r = 0; r < runs; ++r) total += count[r];
  size_t r = 0;
  uint64_t block = 0, left = 0;  // the next block of run r, and the blocks it has left
  while (total > 0) {
    // Fewer than 48 blocks go 16 at a time: computing 64 for a region's row of ten blocks
    // would be most of a study's generation time.
    const size_t lanes = total >= 48 ? kLanes : kShortLanes;
    const size_t n = total < lanes ? static_cast<size_t>(total) : lanes;
    for (size_t l = 0; l < n; ++l) {
      while (left == 0) {
        block = first[r];
        left = count[r++];
      }
      x0[l] = static_cast<uint32_t>(block);
      x1[l] = static_cast<uint32_t>(block >> 32);
      ++block, --left;
    }
    for (size_t l = n; l < lanes; ++l) x0[l] = x1[l] = 0;  // computed, not kept
    for (size_t l = 0; l < lanes; ++l) x2[l] = c2, x3[l] = c3;
    if (lanes == kLanes)
      PhiloxRounds(x0, x1, x2, x3, k0, k1);
    else
      PhiloxRoundsShort(x0, x1, x2, x3, k0, k1);
    for (size_t l = 0; l < n; ++l) {
      out[4 * l + 0] = x0[l];
      out[4 * l + 1] = x1[l];
      out[4 * l + 2] = x2[l];
      out[4 * l + 3] = x3[l];
    }
    out += 4 * n;
    total -= n;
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
