#include "stereobs/core/portable_math.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "stereobs/core/check.h"
#include "stereobs/core/portable_math_constants.h"

namespace stereobs {
namespace {

// 2^n for -1022 <= n <= 1023, from its exponent field.
double PowerOfTwo(int n) { return std::bit_cast<double>(static_cast<uint64_t>(n + 1023) << 52); }

template <int N>
double Horner(const double (&c)[N], double x) {
  double y = c[N - 1];
  for (int i = N - 2; i >= 0; --i) y = y * x + c[i];
  return y;
}

}  // namespace

double PortableLog(double x) {
  STEREOBS_CHECK(x > 0.0 && std::isfinite(x));
  int e = 0;
  double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
  if (m < portable_math::kSqrtHalf) {
    m *= 2.0;
    e -= 1;
  }
  // log m = 2 atanh(s) = 2 (s + s^3/3 + s^5/5 + ...), s = (m-1)/(m+1), |s| <= 0.1716.
  const double s = (m - 1.0) / (m + 1.0);
  const double s2 = s * s;
  const double log_m = 2.0 * s * Horner(portable_math::kOddInverse, s2);
  const double k = static_cast<double>(e);
  return k * portable_math::kLn2Hi + (k * portable_math::kLn2Lo + log_m);
}

double PortableExp(double x) {
  if (std::isnan(x)) return x;
  if (x > 709.78) return std::numeric_limits<double>::infinity();
  if (x < -745.2) return 0.0;
  // x = k ln2 + r, |r| <= ln2/2; e^r by its Taylor series (r^14/14! < 2e-18).
  const double k = std::nearbyint(x / 0.69314718055994530942);
  const double r = (x - k * portable_math::kLn2Hi) - k * portable_math::kLn2Lo;
  static constexpr double kInverseFactorial[] = {1.0,
                                                 1.0,
                                                 1.0 / 2,
                                                 1.0 / 6,
                                                 1.0 / 24,
                                                 1.0 / 120,
                                                 1.0 / 720,
                                                 1.0 / 5040,
                                                 1.0 / 40320,
                                                 1.0 / 362880,
                                                 1.0 / 3628800,
                                                 1.0 / 39916800,
                                                 1.0 / 479001600,
                                                 1.0 / 6227020800.0,
                                                 1.0 / 87178291200.0};
  const double er = Horner(kInverseFactorial, r);
  // Two steps so that 2^k for k near -1074 or 1023 does not overflow or flush early. Each
  // factor is a normal power of two, so each product is ldexp's (exact, or for a subnormal
  // result rounded once, as ldexp rounds), without its library call.
  const int ki = static_cast<int>(k);
  return er * PowerOfTwo(ki / 2) * PowerOfTwo(ki - ki / 2);
}

double NormalQuantile(double p) {
  STEREOBS_CHECK(p > 0.0 && p < 1.0);
  const double q = p - 0.5;
  if (std::fabs(q) <= 0.425) {
    const double r = 0.180625 - q * q;
    return q * Horner(portable_math::kA, r) / Horner(portable_math::kB, r);
  }
  double r = q < 0.0 ? p : 1.0 - p;
  r = std::sqrt(-PortableLog(r));
  double z;
  if (r <= 5.0) {
    r -= 1.6;
    z = Horner(portable_math::kC, r) / Horner(portable_math::kD, r);
  } else {
    r -= 5.0;
    z = Horner(portable_math::kE, r) / Horner(portable_math::kF, r);
  }
  return q < 0.0 ? -z : z;
}

}  // namespace stereobs
