// PhiloxBlocks (philox_lanes.h): Philox4x32-10 on many counters at once, in SIMD lanes.
//
// Compiled once per SIMD target by Highway's foreach_target.h. A round's two 32 x 32 -> 64-bit
// products are MulEven of the even lanes and of the odd lanes shifted down, their halves put
// back in place with OddEven; integer operations only, so every target gives the same words.
// (The plain loop left to the compiler became full 64 x 64-bit multiplies, three times the
// instructions.) Several vectors go through each round together: one vector's round is a chain
// of dependent operations.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereobs/core/philox_lanes.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <cstddef>
#include <cstdint>

#include "stereobs/core/philox_lanes.h"

HWY_BEFORE_NAMESPACE();
namespace stereobs {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr uint32_t kM0 = 0xD2511F53, kM1 = 0xCD9E8D57;
constexpr uint32_t kW0 = 0x9E3779B9, kW1 = 0xBB67AE85;

#if HWY_TARGET == HWY_SCALAR

// One lane: the round as Random123 writes it.
void Philox(const uint32_t* lo, const uint32_t* hi, size_t n, uint32_t c2, uint32_t c3, uint32_t k0,
            uint32_t k1, uint32_t* out) {
  for (size_t l = 0; l < n; ++l) {
    uint32_t x0 = lo[l], x1 = hi[l], x2 = c2, x3 = c3, key0 = k0, key1 = k1;
    for (int round = 0; round < 10; ++round) {
      const uint64_t p0 = uint64_t{kM0} * x0, p1 = uint64_t{kM1} * x2;
      const uint32_t y0 = static_cast<uint32_t>(p1 >> 32) ^ x1 ^ key0;
      const uint32_t y2 = static_cast<uint32_t>(p0 >> 32) ^ x3 ^ key1;
      x1 = static_cast<uint32_t>(p1);
      x3 = static_cast<uint32_t>(p0);
      x0 = y0;
      x2 = y2;
      key0 += kW0;
      key1 += kW1;
    }
    out[4 * l + 0] = x0, out[4 * l + 1] = x1, out[4 * l + 2] = x2, out[4 * l + 3] = x3;
  }
}

#else

// The low and high 32 bits of x m, lane by lane.
template <class D>
HWY_INLINE void MulHiLo(D d, hn::Vec<D> x, hn::Vec<D> m, hn::Vec<D>& hi, hn::Vec<D>& lo) {
  const hn::RepartitionToWide<D> dw;
  const auto even = hn::MulEven(x, m);  // lanes 0, 2, ... as 64-bit products
  const auto odd = hn::MulEven(hn::BitCast(d, hn::ShiftRight<32>(hn::BitCast(dw, x))), m);
  lo = hn::OddEven(hn::BitCast(d, hn::ShiftLeft<32>(odd)), hn::BitCast(d, even));
  hi = hn::OddEven(hn::BitCast(d, odd), hn::BitCast(d, hn::ShiftRight<32>(even)));
}

// G vectors of counters from lanes [l, l + G N) through the ten rounds, their words into out.
template <int G, class D>
HWY_INLINE void Group(D d, const uint32_t* lo, const uint32_t* hi, size_t l, size_t n, uint32_t c2,
                      uint32_t c3, uint32_t k0, uint32_t k1, uint32_t* out) {
  const size_t lanes = hn::Lanes(d);
  hn::Vec<D> x0[G], x1[G], x2[G], x3[G];
  for (int g = 0; g < G; ++g) {
    x0[g] = hn::LoadU(d, lo + l + g * lanes);
    x1[g] = hn::LoadU(d, hi + l + g * lanes);
    x2[g] = hn::Set(d, c2);
    x3[g] = hn::Set(d, c3);
  }
  const auto m0 = hn::Set(d, kM0), m1 = hn::Set(d, kM1);
  for (int round = 0; round < 10; ++round) {
    const auto key0 = hn::Set(d, k0), key1 = hn::Set(d, k1);
    for (int g = 0; g < G; ++g) {
      hn::Vec<D> hi0, lo0, hi1, lo1;
      MulHiLo(d, x0[g], m0, hi0, lo0);
      MulHiLo(d, x2[g], m1, hi1, lo1);
      x0[g] = hn::Xor3(hi1, x1[g], key0);
      x2[g] = hn::Xor3(hi0, x3[g], key1);
      x1[g] = lo1;
      x3[g] = lo0;
    }
    k0 += kW0;
    k1 += kW1;
  }
  for (int g = 0; g < G; ++g) {
    const size_t first = l + g * lanes;
    if (first >= n) break;
    if (first + lanes <= n) {
      hn::StoreInterleaved4(x0[g], x1[g], x2[g], x3[g], d, out + 4 * first);
    } else {  // the last, partial vector
      HWY_ALIGN uint32_t words[4 * HWY_MAX_BYTES / sizeof(uint32_t)];
      hn::StoreInterleaved4(x0[g], x1[g], x2[g], x3[g], d, words);
      for (size_t w = 0; w < 4 * (n - first); ++w) out[4 * first + w] = words[w];
    }
  }
}

void Philox(const uint32_t* lo, const uint32_t* hi, size_t n, uint32_t c2, uint32_t c3, uint32_t k0,
            uint32_t k1, uint32_t* out) {
  const hn::ScalableTag<uint32_t> d;
  const size_t lanes = hn::Lanes(d);
  size_t l = 0;
  for (; l + 4 * lanes <= n; l += 4 * lanes) Group<4>(d, lo, hi, l, n, c2, c3, k0, k1, out);
  if (l + 2 * lanes <= n) {
    Group<2>(d, lo, hi, l, n, c2, c3, k0, k1, out);
    l += 2 * lanes;
  }
  for (; l + lanes <= n; l += lanes) Group<1>(d, lo, hi, l, n, c2, c3, k0, k1, out);
  if (l < n) {  // the last, partial vector, from a copy padded with zeros
    HWY_ALIGN uint32_t lo_tail[HWY_MAX_BYTES / sizeof(uint32_t)] = {};
    HWY_ALIGN uint32_t hi_tail[HWY_MAX_BYTES / sizeof(uint32_t)] = {};
    for (size_t t = 0; t < n - l; ++t) lo_tail[t] = lo[l + t], hi_tail[t] = hi[l + t];
    Group<1>(d, lo_tail, hi_tail, 0, n - l, c2, c3, k0, k1, out + 4 * l);
  }
}

#endif

}  // namespace HWY_NAMESPACE
}  // namespace stereobs
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stereobs {

HWY_EXPORT(Philox);

void PhiloxBlocks(const uint32_t* lo, const uint32_t* hi, size_t n, uint32_t c2, uint32_t c3,
                  uint32_t k0, uint32_t k1, uint32_t* out) {
  HWY_DYNAMIC_DISPATCH(Philox)(lo, hi, n, c2, c3, k0, k1, out);
}

}  // namespace stereobs
#endif
