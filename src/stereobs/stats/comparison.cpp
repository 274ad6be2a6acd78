#include "stereobs/stats/comparison.h"

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "stereobs/core/check.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/stats/snr.h"

namespace stereobs::stats {
namespace {

double TwoSidedQuantile(double confidence) {
  return boost::math::quantile(boost::math::normal_distribution<double>(),
                               1 - (1 - confidence) / 2);
}

double TwoSidedP(double z) {
  if (!std::isfinite(z)) return z == z ? 0.0 : 1.0;
  return 2 * boost::math::cdf(
                 boost::math::complement(boost::math::normal_distribution<double>(), std::fabs(z)));
}

// Midranks (1-based, ties share their mean rank) of `v`.
std::vector<double> MidRanks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> ranks(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) ranks[order[k]] = rank;
    i = j + 1;
  }
  return ranks;
}

double SampleCovariance(const std::vector<double>& x, double mx, const std::vector<double>& y,
                        double my) {
  if (x.size() < 2) return 0;
  double s = 0;
  for (size_t i = 0; i < x.size(); ++i) s += (x[i] - mx) * (y[i] - my);
  return s / static_cast<double>(x.size() - 1);
}

// StatisticSnr of the resampled cases, read in place (two passes, no copies).
double ResampledSnr(const TestStatistics& s, const std::vector<uint32_t>& present,
                    const std::vector<uint32_t>& absent) {
  auto mean_var = [](const std::vector<double>& v, const std::vector<uint32_t>& at) {
    double m = 0;
    for (uint32_t i : at) m += v[i];
    m /= static_cast<double>(at.size());
    double q = 0;
    for (uint32_t i : at) q += (v[i] - m) * (v[i] - m);
    return std::pair{m, q / static_cast<double>(at.size() - 1)};
  };
  const auto [m1, v1] = mean_var(*s.present, present);
  const auto [m0, v0] = mean_var(*s.absent, absent);
  return (m1 - m0) / std::sqrt((v1 + v0) / 2);
}

}  // namespace

Difference FromBootstrap(double estimate, std::vector<double> values, double null,
                         double confidence, bool paired) {
  Difference d;
  d.estimate = estimate;
  d.confidence = confidence;
  d.paired = paired;
  const double n = static_cast<double>(values.size());
  double mean = 0;
  for (double v : values) mean += v;
  mean /= n;
  double s = 0;
  for (double v : values) s += (v - mean) * (v - mean);
  d.standard_error = std::sqrt(s / (n - 1));
  std::sort(values.begin(), values.end());
  auto quantile = [&](double q) {
    const double at = q * (n - 1);
    const size_t lo = static_cast<size_t>(std::floor(at));
    const size_t hi = std::min(values.size() - 1, lo + 1);
    return values[lo] + (at - static_cast<double>(lo)) * (values[hi] - values[lo]);
  };
  d.ci_low = quantile((1 - confidence) / 2);
  d.ci_high = quantile(1 - (1 - confidence) / 2);
  const double below = static_cast<double>(
      std::count_if(values.begin(), values.end(), [&](double v) { return v <= null; }));
  const double above = static_cast<double>(
      std::count_if(values.begin(), values.end(), [&](double v) { return v >= null; }));
  // At least one resample's worth: a bootstrap of B values cannot say less than 1 / B.
  d.p_value = std::min(1.0, std::max(2 * std::min(below, above), 1.0) / n);
  if (estimate == null && d.standard_error == 0) d.p_value = 1;
  return d;
}

Placements ComputePlacements(const std::vector<double>& present,
                             const std::vector<double>& absent) {
  STEREOBS_CHECK(!present.empty() && !absent.empty());
  const size_t n1 = present.size(), n0 = absent.size();
  std::vector<double> all(present);
  all.insert(all.end(), absent.begin(), absent.end());
  const std::vector<double> r_all = MidRanks(all), r1 = MidRanks(present), r0 = MidRanks(absent);
  Placements p;
  p.v10.resize(n1);
  p.v01.resize(n0);
  // Present case i beats (rank among all - rank among the present) absent cases, ties 1/2.
  for (size_t i = 0; i < n1; ++i) p.v10[i] = (r_all[i] - r1[i]) / static_cast<double>(n0);
  // Absent case j is beaten by the present cases ranked above it.
  for (size_t j = 0; j < n0; ++j)
    p.v01[j] = 1.0 - (r_all[n1 + j] - r0[j]) / static_cast<double>(n1);
  p.auc = std::accumulate(p.v10.begin(), p.v10.end(), 0.0) / static_cast<double>(n1);
  return p;
}

Difference AucDifference(const TestStatistics& a, const TestStatistics& b, bool paired,
                         double confidence) {
  const Placements pa = ComputePlacements(*a.present, *a.absent);
  const Placements pb = ComputePlacements(*b.present, *b.absent);
  const double n1a = static_cast<double>(pa.v10.size()), n0a = static_cast<double>(pa.v01.size());
  const double n1b = static_cast<double>(pb.v10.size()), n0b = static_cast<double>(pb.v01.size());
  auto var = [](const Placements& p, double n1, double n0) {
    return SampleCovariance(p.v10, p.auc, p.v10, p.auc) / n1 +
           SampleCovariance(p.v01, p.auc, p.v01, p.auc) / n0;
  };
  double variance = var(pa, n1a, n0a) + var(pb, n1b, n0b);
  if (paired) {
    STEREOBS_CHECK_EQ(pa.v10.size(), pb.v10.size());
    STEREOBS_CHECK_EQ(pa.v01.size(), pb.v01.size());
    const double cov = SampleCovariance(pa.v10, pa.auc, pb.v10, pb.auc) / n1a +
                       SampleCovariance(pa.v01, pa.auc, pb.v01, pb.auc) / n0a;
    variance -= 2 * cov;
  }
  Difference d;
  d.paired = paired;
  d.confidence = confidence;
  d.estimate = pa.auc - pb.auc;
  d.standard_error = std::sqrt(std::max(0.0, variance));
  const double z = TwoSidedQuantile(confidence);
  d.ci_low = d.estimate - z * d.standard_error;
  d.ci_high = d.estimate + z * d.standard_error;
  d.p_value = d.standard_error > 0 ? TwoSidedP(d.estimate / d.standard_error)
                                   : (d.estimate == 0 ? 1.0 : 0.0);
  return d;
}

Resamples DrawResamples(int64_t n_present, int64_t n_absent, int resamples, uint64_t seed) {
  STEREOBS_CHECK(n_present > 0 && n_absent > 0 && resamples > 1);
  Resamples r;
  r.present.resize(static_cast<size_t>(resamples));
  r.absent.resize(static_cast<size_t>(resamples));
  ParallelFor(0, resamples, [&](int64_t k) {
    for (uint32_t h = 0; h < 2; ++h) {
      const int64_t n = h ? n_present : n_absent;
      CounterRng rng(RandomStream{seed, Stream::kBootstrap, h, static_cast<uint32_t>(k)});
      auto& out = h ? r.present[static_cast<size_t>(k)] : r.absent[static_cast<size_t>(k)];
      out.resize(static_cast<size_t>(n));
      for (auto& index : out)
        index = static_cast<uint32_t>(
            (static_cast<uint64_t>(rng.NextWord()) * static_cast<uint64_t>(n)) >> 32);
    }
  });
  return r;
}

std::vector<double> BootstrapSnr(const TestStatistics& s, const Resamples& r) {
  std::vector<double> values(r.present.size());
  // Each resample writes its own slot: the same values on any thread count.
  ParallelFor(0, static_cast<int64_t>(values.size()), [&](int64_t i) {
    const size_t k = static_cast<size_t>(i);
    values[k] = ResampledSnr(s, r.present[k], r.absent[k]);
  });
  return values;
}

Difference SnrDifference(const TestStatistics& a, const TestStatistics& b, bool paired,
                         double confidence, uint64_t seed, int resamples) {
  if (paired) {
    STEREOBS_CHECK_EQ(a.present->size(), b.present->size());
    STEREOBS_CHECK_EQ(a.absent->size(), b.absent->size());
  }
  const double estimate = StatisticSnr(*a.present, *a.absent) - StatisticSnr(*b.present, *b.absent);
  const Resamples ra = DrawResamples(static_cast<int64_t>(a.present->size()),
                                     static_cast<int64_t>(a.absent->size()), resamples, seed);
  std::vector<double> values = BootstrapSnr(a, ra);
  const std::vector<double> vb = BootstrapSnr(
      b, paired ? ra
                : DrawResamples(static_cast<int64_t>(b.present->size()),
                                static_cast<int64_t>(b.absent->size()), resamples, seed + 1));
  for (size_t k = 0; k < values.size(); ++k) values[k] -= vb[k];
  return FromBootstrap(estimate, std::move(values), 0.0, confidence, paired);
}

Difference SnrRatio(const TestStatistics& a, const TestStatistics& b, int power, double confidence,
                    uint64_t seed, int resamples) {
  const double estimate =
      std::pow(StatisticSnr(*a.present, *a.absent) / StatisticSnr(*b.present, *b.absent), power);
  const Resamples r = DrawResamples(static_cast<int64_t>(a.present->size()),
                                    static_cast<int64_t>(a.absent->size()), resamples, seed);
  std::vector<double> values = BootstrapSnr(a, r);
  const std::vector<double> vb = BootstrapSnr(b, r);
  for (size_t k = 0; k < values.size(); ++k) values[k] = std::pow(values[k] / vb[k], power);
  return FromBootstrap(estimate, std::move(values), 1.0, confidence, true);
}

double HeldOutSnrStandardError(double snr, double n1, double n0) {
  return std::sqrt((n1 + n0) / (n1 * n0) + snr * snr / (2 * (n1 + n0)));
}

Difference HeldOutSnr(const TestStatistics& a, double confidence) {
  const double n1 = static_cast<double>(a.present->size()),
               n0 = static_cast<double>(a.absent->size());
  Difference d;
  d.confidence = confidence;
  d.estimate = StatisticSnr(*a.present, *a.absent);
  d.standard_error = HeldOutSnrStandardError(d.estimate, n1, n0);
  const double z = TwoSidedQuantile(confidence);
  d.ci_low = d.estimate - z * d.standard_error;
  d.ci_high = d.estimate + z * d.standard_error;
  d.p_value = TwoSidedP(d.estimate / d.standard_error);
  return d;
}

std::vector<double> HolmAdjusted(const std::vector<double>& p) {
  const size_t m = p.size();
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> adjusted(m);
  double running = 0;
  for (size_t k = 0; k < m; ++k) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - k) * p[order[k]]));
    adjusted[order[k]] = running;
  }
  return adjusted;
}

}  // namespace stereobs::stats
