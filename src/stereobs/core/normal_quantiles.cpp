// NormalQuantiles (portable_math.h): NormalQuantile over an array, in SIMD lanes.
//
// Compiled once per SIMD target by Highway's foreach_target.h. Each lane performs exactly the
// double operations of the scalar NormalQuantile and PortableLog in their order (no fused
// multiply-add: the project is built with -ffp-contract=off and these call Mul and Add
// separately), so each element is the scalar function's bits; frexp becomes the exponent
// field of the (normal) argument. The central branch runs on whole vectors; the elements in
// the tails (|p - 1/2| > 0.425, about 15 % of uniform arguments) are gathered a chunk at a time
// and run together. What the lanes do not handle as the scalar code does goes to the scalar
// function: a vector with an argument outside (0, 1) (whose check then fails), and a tail
// element that is subnormal or beyond r = 5 (p below about 1e-11).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereobs/core/normal_quantiles.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "stereobs/core/portable_math.h"
#include "stereobs/core/portable_math_constants.h"

HWY_BEFORE_NAMESPACE();
namespace stereobs {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using namespace portable_math;

// y = c[N-1]; y = y x + c[i] for i = N-2 .. 0, a multiplication then an addition.
template <class D, int N>
HWY_INLINE hn::Vec<D> Horner(D d, const double (&c)[N], hn::Vec<D> x) {
  auto y = hn::Set(d, c[N - 1]);
  for (int i = N - 2; i >= 0; --i) y = hn::Add(hn::Mul(y, x), hn::Set(d, c[i]));
  return y;
}

// PortableLog for positive normal x.
template <class D>
HWY_INLINE hn::Vec<D> Log(D d, hn::Vec<D> x) {
  const hn::RebindToSigned<D> di;
  const auto bits = hn::BitCast(di, x);
  // frexp: x = m 2^e with m in [0.5, 1), from the exponent field.
  auto e = hn::Sub(hn::ShiftRight<52>(bits), hn::Set(di, 1022));
  auto m = hn::BitCast(d, hn::Or(hn::And(bits, hn::Set(di, int64_t{0x000FFFFFFFFFFFFF})),
                                 hn::Set(di, int64_t{1022} << 52)));
  const auto below = hn::Lt(m, hn::Set(d, kSqrtHalf));
  m = hn::IfThenElse(below, hn::Add(m, m), m);  // m * 2.0, exactly
  e = hn::IfThenElse(hn::RebindMask(di, below), hn::Sub(e, hn::Set(di, 1)), e);
  const auto one = hn::Set(d, 1.0);
  const auto s = hn::Div(hn::Sub(m, one), hn::Add(m, one));
  const auto s2 = hn::Mul(s, s);
  const auto log_m = hn::Mul(hn::Mul(hn::Set(d, 2.0), s), Horner(d, kOddInverse, s2));
  const auto k = hn::ConvertTo(d, e);
  return hn::Add(hn::Mul(k, hn::Set(d, kLn2Hi)), hn::Add(hn::Mul(k, hn::Set(d, kLn2Lo)), log_m));
}

// The tails of elements idx[0..count) of p, into z: the lanes past `count` hold a harmless
// argument and are not stored.
void Tails(const double* p, const size_t* idx, size_t count, double* z) {
  const hn::ScalableTag<double> d;
  constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(double);
  const size_t lanes = hn::Lanes(d);
  const auto zero = hn::Zero(d), one = hn::Set(d, 1.0), half = hn::Set(d, 0.5);
  const auto smallest = hn::Set(d, std::numeric_limits<double>::min());
  alignas(64) double in[kMaxLanes], out[kMaxLanes], ok[kMaxLanes];
  for (size_t first = 0; first < count; first += lanes) {
    const size_t k = std::min(lanes, count - first);
    for (size_t l = 0; l < lanes; ++l) in[l] = l < k ? p[idx[first + l]] : 0.01;
    const auto P = hn::Load(d, in);
    const auto q = hn::Sub(P, half);
    const auto negative = hn::Lt(q, zero);
    const auto rt = hn::IfThenElse(negative, P, hn::Sub(one, P));
    const auto r = hn::Sqrt(hn::Neg(Log(d, hn::Max(rt, smallest))));
    const auto r1 = hn::Sub(r, hn::Set(d, 1.6));
    const auto zt = hn::Div(Horner(d, kC, r1), Horner(d, kD, r1));
    hn::Store(hn::IfThenElse(negative, hn::Neg(zt), zt), d, out);
    // A subnormal argument (frexp by the exponent field needs a normal one) or the far tail:
    // the scalar function.
    hn::Store(hn::IfThenElse(hn::And(hn::Ge(rt, smallest), hn::Le(r, hn::Set(d, 5.0))), one, zero),
              d, ok);
    for (size_t l = 0; l < k; ++l) {
      const size_t i = idx[first + l];
      z[i] = ok[l] != 0.0 ? out[l] : NormalQuantile(p[i]);
    }
  }
}

void Quantiles(const double* p, size_t n, double* z) {
  const hn::ScalableTag<double> d;
  const size_t lanes = hn::Lanes(d);
  const auto zero = hn::Zero(d), one = hn::Set(d, 1.0), half = hn::Set(d, 0.5);
  const auto bound = hn::Set(d, 0.425);
  // The central branch in whole vectors; the elements of the tails (about 15 % of uniform
  // arguments) gathered, a chunk at a time, and computed together in whole vectors too.
  constexpr size_t kChunk = 512;
  size_t tail[kChunk];
  for (size_t begin = 0; begin < n; begin += kChunk) {
    const size_t end = std::min(n, begin + kChunk);
    size_t tails = 0;
    size_t i = begin;
    for (; i + lanes <= end; i += lanes) {
      const auto P = hn::LoadU(d, p + i);
      // Outside (0, 1) (NaN included): the scalar function's own check.
      if (!hn::AllTrue(d, hn::And(hn::Gt(P, zero), hn::Lt(P, one)))) {
        for (size_t l = 0; l < lanes; ++l) z[i + l] = NormalQuantile(p[i + l]);
        continue;
      }
      const auto q = hn::Sub(P, half);
      const auto rc = hn::Sub(hn::Set(d, 0.180625), hn::Mul(q, q));
      hn::StoreU(hn::Div(hn::Mul(q, Horner(d, kA, rc)), Horner(d, kB, rc)), d, z + i);
      // The lanes with |p - 1/2| > 0.425, from the mask's bits (most vectors hold one).
      const auto outside = hn::Not(hn::Le(hn::Abs(q), bound));
      if (!hn::AllFalse(d, outside)) {
        uint8_t bits[8] = {};  // StoreMaskBits may write 8 bytes
        hn::StoreMaskBits(d, outside, bits);
        for (size_t byte = 0; byte * 8 < lanes; ++byte) {
          const size_t in_byte = std::min<size_t>(8, lanes - 8 * byte);
          for (unsigned b = bits[byte] & ((1u << in_byte) - 1); b != 0; b &= b - 1)
            tail[tails++] = i + 8 * byte + static_cast<size_t>(__builtin_ctz(b));
        }
      }
    }
    for (; i < end; ++i) z[i] = NormalQuantile(p[i]);
    Tails(p, tail, tails, z);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace stereobs
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stereobs {

HWY_EXPORT(Quantiles);

void NormalQuantiles(const double* p, size_t n, double* z) {
  HWY_DYNAMIC_DISPATCH(Quantiles)(p, n, z);
}

}  // namespace stereobs
#endif
