// Philox4x32-10 (Salmon et al. 2011) on many counters at once, in SIMD lanes; RandomStream's
// batched words (random.h) are computed here.
#pragma once

#include <cstddef>
#include <cstdint>

namespace stereobs {

// The words of n Philox4x32-10 blocks under key {k0, k1}: block l has the counter {lo[l],
// hi[l], c2, c3}, and its four words go to out[4 l .. 4 l + 3]. The same words as Random123's
// r123::Philox4x32 on every instruction set (integer arithmetic only).
void PhiloxBlocks(const uint32_t* lo, const uint32_t* hi, size_t n, uint32_t c2, uint32_t c3,
                  uint32_t k0, uint32_t k1, uint32_t* out);

}  // namespace stereobs
