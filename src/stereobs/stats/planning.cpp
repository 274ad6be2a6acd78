#include "stereobs/stats/planning.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/portable_math.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/stats/snr.h"

namespace stereobs::stats {
namespace {

double TwoSidedZ(double confidence) { return NormalQuantile(0.5 + confidence / 2); }

}  // namespace

double HeldOutSnrRatio(int64_t p, int64_t n0, int64_t n1, double ideal_snr) {
  const double nu = static_cast<double>(n0 + n1 - 2), dims = static_cast<double>(p);
  if (!(nu > dims) || n0 < 1 || n1 < 1) return 0;
  const double covariance = 1 - dims / nu;
  const double d2 = ideal_snr * ideal_snr;
  if (!(d2 > 0)) return 0;
  const double mean = 1 + (1 / static_cast<double>(n0) + 1 / static_cast<double>(n1)) * dims / d2;
  return std::sqrt(covariance / mean);
}

int64_t SmallestCount(int64_t lo, int64_t hi, const std::function<bool(int64_t)>& ok) {
  if (ok(lo)) return lo;
  // Doubling, then bisection: ok(lo) is false, ok(b) true.
  int64_t a = lo, b = lo;
  while (true) {
    if (b >= hi) return hi;
    b = std::min(hi, std::max(b * 2, b + 1));
    if (ok(b)) break;
    a = b;
  }
  while (b - a > 1) {
    const int64_t m = a + (b - a) / 2;
    (ok(m) ? b : a) = m;
  }
  return b;
}

int64_t TrainingImagesForRatio(int64_t p, double ideal_snr, double ratio) {
  return SmallestCount(std::max<int64_t>(2, p / 2 + 2), int64_t{1} << 40,
                       [&](int64_t n) { return HeldOutSnrRatio(p, n, n, ideal_snr) >= ratio; });
}

double IdealSnrHalfWidth(double ideal_snr, int64_t p, int64_t train_per_class, double confidence) {
  const int64_t n = 2 * train_per_class;
  if (n <= p + 3) return INFINITY;
  // The plug-in D^2 expected for this SNR (the inverse of the unbiased correction).
  const double nd = static_cast<double>(n), pd = static_cast<double>(p);
  const double d2 = (nd - 2) / (nd - pd - 3) *
                    (ideal_snr * ideal_snr + pd * 2 / static_cast<double>(train_per_class));
  const SnrEstimate e = EstimateHotellingSnr(d2, train_per_class, train_per_class, p, confidence);
  return (e.ci_high - e.ci_low) / 2;
}

double HeldOutSnrHalfWidth(double held_out_snr, int64_t test_per_class, double confidence) {
  // The standard error HeldOutSnr reports, at n images of each class.
  const auto n = static_cast<double>(test_per_class);
  return TwoSidedZ(confidence) * HeldOutSnrStandardError(held_out_snr, n, n);
}

double AucVariance(double auc, int64_t n0, int64_t n1) {
  // The Mann-Whitney AUC's variance, [A (1 - A) + (n1 - 1)(Q1 - A^2) + (n0 - 1)(Q2 - A^2)] /
  // (n0 n1), for a binormal statistic of equal variances with this AUC: d = sqrt 2 Phi^-1(A),
  // and Q1 = Q2 = P(X1 > X0, X1' > X0) = integral of phi(x) Phi(d - x)^2 dx (trapezoids).
  const double a = std::clamp(auc, 1e-12, 1 - 1e-12);
  const double d = std::sqrt(2.0) * NormalQuantile(a);
  const double h = 0.002;
  double q = 0;
  for (double x = -12; x <= 12 + std::fabs(d); x += h) {
    const double phi = std::exp(-x * x / 2) / std::sqrt(2 * M_PI);
    const double cdf = 0.5 * std::erfc(-(d - x) / std::sqrt(2.0));
    q += h * phi * cdf * cdf;
  }
  const double m = static_cast<double>(n1), k = static_cast<double>(n0);
  return (a * (1 - a) + (m - 1) * (q - a * a) + (k - 1) * (q - a * a)) / (m * k);
}

double AucHalfWidth(double auc, int64_t test_per_class, double confidence) {
  return TwoSidedZ(confidence) * std::sqrt(AucVariance(auc, test_per_class, test_per_class));
}

}  // namespace stereobs::stats
