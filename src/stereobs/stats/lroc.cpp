#include "stereobs/stats/lroc.h"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>

#include "stereobs/core/check.h"

namespace stereobs::stats {
namespace {

constexpr double kNone = -std::numeric_limits<double>::infinity();

double Psi(double x, double y) { return x > y ? 1.0 : x == y ? 0.5 : 0.0; }

void CheckScores(const SearchScores& s) {
  STEREOBS_CHECK(!s.absent.empty() && !s.present.empty());
  STEREOBS_CHECK_EQ(s.present.size(), s.localized.size());
}

double NormalInterval(double confidence) {
  return boost::math::quantile(boost::math::normal_distribution<double>(),
                               1 - (1 - confidence) / 2);
}

}  // namespace

std::vector<double> LocalizedRatings(const SearchScores& s) {
  CheckScores(s);
  std::vector<double> out(s.present.size());
  for (size_t j = 0; j < out.size(); ++j) out[j] = s.localized[j] ? s.present[j] : kNone;
  return out;
}

OperatingPoints LrocCurve(const SearchScores& s) {
  const std::vector<double> hits = LocalizedRatings(s);
  std::vector<double> a = s.absent, p;
  for (double v : hits)
    if (v != kNone) p.push_back(v);
  std::sort(a.begin(), a.end(), std::greater<>());
  std::sort(p.begin(), p.end(), std::greater<>());
  std::vector<double> thresholds = a;
  thresholds.insert(thresholds.end(), p.begin(), p.end());
  std::sort(thresholds.begin(), thresholds.end(), std::greater<>());
  thresholds.erase(std::unique(thresholds.begin(), thresholds.end()), thresholds.end());
  OperatingPoints c;
  c.fpf.push_back(0);
  c.tpf.push_back(0);
  const double n0 = static_cast<double>(a.size()), n1 = static_cast<double>(hits.size());
  size_t ia = 0, ip = 0;
  for (double t : thresholds) {
    while (ia < a.size() && a[ia] >= t) ++ia;
    while (ip < p.size() && p[ip] >= t) ++ip;
    c.fpf.push_back(static_cast<double>(ia) / n0);
    c.tpf.push_back(static_cast<double>(ip) / n1);
  }
  return c;
}

AucEstimate LrocArea(const SearchScores& s, double confidence) {
  return EstimateAuc(LocalizedRatings(s), s.absent, confidence);
}

double CorrectLocalizationAt(const OperatingPoints& c, double fpf) {
  STEREOBS_CHECK(!c.fpf.empty() && fpf >= 0 && fpf <= 1);
  // The last point at or below fpf, and the first beyond it.
  size_t k = 0;
  while (k + 1 < c.fpf.size() && c.fpf[k + 1] <= fpf) ++k;
  if (c.fpf[k] == fpf || k + 1 == c.fpf.size()) return c.tpf[k];
  const double f = (fpf - c.fpf[k]) / (c.fpf[k + 1] - c.fpf[k]);
  return c.tpf[k] + f * (c.tpf[k + 1] - c.tpf[k]);
}

AucEstimate AfrocArea(const SearchScores& s, double confidence) {
  CheckScores(s);
  const size_t n0 = s.absent.size(), n1 = s.present.size(), n = n0 + n1;
  const std::vector<double> lesion = LocalizedRatings(s);
  std::vector<double> false_mark(s.absent);
  for (size_t j = 0; j < n1; ++j) false_mark.push_back(s.localized[j] ? kNone : s.present[j]);
  std::vector<double> row(n1, 0.0), col(n, 0.0);
  double sum = 0;
  for (size_t j = 0; j < n1; ++j)
    for (size_t k = 0; k < n; ++k) {
      const double psi = Psi(lesion[j], false_mark[k]);
      row[j] += psi;
      col[k] += psi;
      sum += psi;
    }
  AucEstimate e;
  e.confidence = confidence;
  e.auc = sum / static_cast<double>(n1 * n);
  // Leave one image out, by class: an absent image takes its non-lesion mark away; a present
  // image its lesion and its non-lesion mark.
  std::vector<double> out0(n0), out1(n1);
  for (size_t i = 0; i < n0; ++i) out0[i] = (sum - col[i]) / static_cast<double>(n1 * (n - 1));
  for (size_t j = 0; j < n1; ++j)
    out1[j] = n1 < 2 ? e.auc
                     : (sum - row[j] - col[n0 + j] + Psi(lesion[j], false_mark[n0 + j])) /
                           static_cast<double>((n1 - 1) * (n - 1));
  auto spread = [](const std::vector<double>& v) {
    double m = 0, ss = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    for (double x : v) ss += (x - m) * (x - m);
    return v.size() < 2 ? 0.0
                        : ss * static_cast<double>(v.size() - 1) / static_cast<double>(v.size());
  };
  e.variance = spread(out0) + spread(out1);
  const double z = NormalInterval(confidence);
  e.ci_low = std::max(0.0, e.auc - z * std::sqrt(e.variance));
  e.ci_high = std::min(1.0, e.auc + z * std::sqrt(e.variance));
  return e;
}

Difference LrocAreaDifference(const SearchScores& a, const SearchScores& b, bool paired,
                              double confidence) {
  const std::vector<double> la = LocalizedRatings(a), lb = LocalizedRatings(b);
  return AucDifference({&la, &a.absent}, {&lb, &b.absent}, paired, confidence);
}

}  // namespace stereobs::stats
