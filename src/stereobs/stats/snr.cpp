#include "stereobs/stats/snr.h"

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/non_central_f.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/tools/roots.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "stereobs/core/check.h"

namespace stereobs::stats {
namespace {

// P(F <= f) under noncentrality lambda.
double NoncentralFCdf(double f, double df1, double df2, double lambda) {
  if (lambda <= 0) return boost::math::cdf(boost::math::fisher_f_distribution<double>(df1, df2), f);
  return boost::math::cdf(boost::math::non_central_f_distribution<double>(df1, df2, lambda), f);
}

// The lambda with P(F <= f; lambda) = target; the CDF falls as lambda grows. 0 if even lambda
// = 0 gives less than target.
double SolveNoncentrality(double f, double df1, double df2, double target) {
  if (NoncentralFCdf(f, df1, df2, 0) <= target) return 0;
  double hi = std::max(1.0, f * df1);
  while (NoncentralFCdf(f, df1, df2, hi) > target) hi *= 2;
  auto g = [&](double lambda) { return NoncentralFCdf(f, df1, df2, lambda) - target; };
  std::uintmax_t iterations = 200;
  const auto [lo_b, hi_b] = boost::math::tools::toms748_solve(
      g, 0.0, hi, boost::math::tools::eps_tolerance<double>(40), iterations);
  return 0.5 * (lo_b + hi_b);
}

}  // namespace

int64_t MinimumTrainingImages(int64_t p) { return 2 * (p + 4); }

SnrEstimate EstimateHotellingSnr(double d2, int64_t n1, int64_t n2, int64_t p, double confidence) {
  STEREOBS_CHECK(n1 > 1 && n2 > 1 && p > 0 && n1 + n2 > p + 3);
  STEREOBS_CHECK(confidence > 0 && confidence < 1);
  SnrEstimate e;
  e.confidence = confidence;
  const double n = static_cast<double>(n1 + n2), dp = static_cast<double>(p);
  const double harmonic = 1.0 / static_cast<double>(n1) + 1.0 / static_cast<double>(n2);
  e.d2 = d2;
  e.snr = std::sqrt(std::max(0.0, d2));
  e.snr2_corrected = (n - dp - 3) / (n - 2) * d2 - dp * harmonic;
  e.snr_corrected = std::sqrt(std::max(0.0, e.snr2_corrected));
  const double scale = 1.0 / harmonic;  // n1 n2 / n
  const double df1 = dp, df2 = n - dp - 1;
  const double f = scale * (n - dp - 1) / (dp * (n - 2)) * d2;
  const double alpha = 1 - confidence;
  const double lambda_low = SolveNoncentrality(f, df1, df2, 1 - alpha / 2);
  const double lambda_high = SolveNoncentrality(f, df1, df2, alpha / 2);
  e.ci_low = std::sqrt(lambda_low / scale);
  e.ci_high = std::sqrt(lambda_high / scale);
  return e;
}

AucEstimate EstimateAuc(const std::vector<double>& present, const std::vector<double>& absent,
                        double confidence) {
  STEREOBS_CHECK(!present.empty() && !absent.empty());
  const size_t n1 = present.size(), n0 = absent.size();
  // psi(x, y) = 1 if x > y, 1/2 if tied, 0 else; V10 and V01 are its row and column means.
  std::vector<double> v10(n1, 0.0), v01(n0, 0.0);
  for (size_t i = 0; i < n1; ++i)
    for (size_t j = 0; j < n0; ++j) {
      const double psi = present[i] > absent[j] ? 1.0 : present[i] == absent[j] ? 0.5 : 0.0;
      v10[i] += psi;
      v01[j] += psi;
    }
  double auc = 0;
  for (double& v : v10) v /= static_cast<double>(n0), auc += v;
  for (double& v : v01) v /= static_cast<double>(n1);
  auc /= static_cast<double>(n1);
  auto variance = [auc](const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    double s = 0;
    for (double x : v) s += (x - auc) * (x - auc);
    return s / static_cast<double>(v.size() - 1);
  };
  AucEstimate e;
  e.confidence = confidence;
  e.auc = auc;
  e.variance = variance(v10) / static_cast<double>(n1) + variance(v01) / static_cast<double>(n0);
  const double z =
      boost::math::quantile(boost::math::normal_distribution<double>(), 1 - (1 - confidence) / 2);
  e.ci_low = std::max(0.0, auc - z * std::sqrt(e.variance));
  e.ci_high = std::min(1.0, auc + z * std::sqrt(e.variance));
  return e;
}

double StatisticSnr(const std::vector<double>& present, const std::vector<double>& absent) {
  auto mean_var = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::pair{m, s / static_cast<double>(v.size() - 1)};
  };
  STEREOBS_CHECK(present.size() > 1 && absent.size() > 1);
  const auto [m1, v1] = mean_var(present);
  const auto [m0, v0] = mean_var(absent);
  return (m1 - m0) / std::sqrt((v1 + v0) / 2);
}

double AucFromSnr(double snr) {
  return boost::math::cdf(boost::math::normal_distribution<double>(), snr / std::sqrt(2.0));
}

}  // namespace stereobs::stats
