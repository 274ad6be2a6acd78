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

HWY_BEFORE_NAMESPACE();
namespace stereobs {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The coefficients of portable_math.cpp's NormalQuantile (AS 241) and PortableLog, in the same
// order.
constexpr double kA[] = {3.3871328727963666080e0,  1.3314166789178437745e+2,
                         1.9715909503065514427e+3, 1.3731693765509461125e+4,
                         4.5921953931549871457e+4, 6.7265770927008700853e+4,
                         3.3430575583588128105e+4, 2.5090809287301226727e+3};
constexpr double kB[] = {1.0,
                         4.2313330701600911252e+1,
                         6.8718700749205790830e+2,
                         5.3941960214247511077e+3,
                         2.1213794301586595867e+4,
                         3.9307895800092710610e+4,
                         2.8729085735721942674e+4,
                         5.2264952788528545610e+3};
constexpr double kC[] = {1.42343711074968357734e0,  4.63033784615654529590e0,
                         5.76949722146069140550e0,  3.64784832476320460504e0,
                         1.27045825245236838258e0,  2.41780725177450611770e-1,
                         2.27238449892691845833e-2, 7.74545014278341407640e-4};
constexpr double kD[] = {1.0,
                         2.05319162663775882187e0,
                         1.67638483018380384940e0,
                         6.89767334985100004550e-1,
                         1.48103976427480074590e-1,
                         1.51986665636164571966e-2,
                         5.47593808499534494600e-4,
                         1.05075007164441684324e-9};
constexpr double kOddInverse[] = {1.0,      1.0 / 3,  1.0 / 5,  1.0 / 7,  1.0 / 9,
                                  1.0 / 11, 1.0 / 13, 1.0 / 15, 1.0 / 17, 1.0 / 19,
                                  1.0 / 21, 1.0 / 23, 1.0 / 25};
constexpr double kLn2Hi = 6.93147180369123816490e-01;
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kSqrtHalf = 0.70710678118654752440;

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
      if (!hn::AllTrue(d, hn::Le(hn::Abs(q), bound)))
        for (size_t l = 0; l < lanes; ++l)
          if (!(std::fabs(p[i + l] - 0.5) <= 0.425)) tail[tails++] = i + l;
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
