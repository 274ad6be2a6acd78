#include "stereobs/stats/lroc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

namespace stereobs::stats {
namespace {

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double Density(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI); }

// The integral of f over the real line, by the trapezoidal rule on [-12, 16].
double Integral(const std::function<double(double)>& f) {
  const int steps = 56000;
  const double lo = -12, hi = 16, h = (hi - lo) / steps;
  double s = 0.5 * (f(lo) + f(hi));
  for (int i = 1; i < steps; ++i) s += f(lo + i * h);
  return s * h;
}

// The scanning observer's textbook model: G candidate locations, each location's statistic
// independent N(0, 1), N(d, 1) at the lesion. The image's rating is the maximum, its mark the
// arg-max; localized when the lesion's location holds the maximum.
struct ScanModel {
  int g;
  double d;
  SearchScores Draw(int n0, int n1, std::mt19937_64& engine) const {
    std::normal_distribution<double> z;
    SearchScores s;
    for (int i = 0; i < n0; ++i) {
      double m = -INFINITY;
      for (int k = 0; k < g; ++k) m = std::max(m, z(engine));
      s.absent.push_back(m);
    }
    for (int j = 0; j < n1; ++j) {
      const double lesion = z(engine) + d;
      double other = -INFINITY;
      for (int k = 1; k < g; ++k) other = std::max(other, z(engine));
      s.present.push_back(std::max(lesion, other));
      s.localized.push_back(lesion > other);
    }
    return s;
  }
  // Closed forms by one-dimensional integrals.
  double LocalizedDensity(double x) const { return Density(x - d) * std::pow(Phi(x), g - 1); }
  double LrocArea() const {
    return Integral([&](double x) { return LocalizedDensity(x) * std::pow(Phi(x), g); });
  }
  double Pcl(double fpf) const {
    // The threshold whose absent maximum exceeds it with probability fpf.
    const double t = fpf >= 1 ? -12 : [&] {
      double lo = -12, hi = 12;
      for (int i = 0; i < 200; ++i) {
        const double m = 0.5 * (lo + hi);
        (1 - std::pow(Phi(m), g) > fpf ? lo : hi) = m;
      }
      return 0.5 * (lo + hi);
    }();
    return Integral([&](double x) { return x > t ? LocalizedDensity(x) : 0.0; });
  }
};

TEST(Lroc, the_curve_s_trapezoidal_area_is_the_mann_whitney_area) {
  std::mt19937_64 engine(4);
  std::uniform_int_distribution<int> level(0, 9);  // ties, within and across classes
  SearchScores s;
  for (int i = 0; i < 80; ++i) s.absent.push_back(level(engine));
  for (int j = 0; j < 90; ++j) {
    s.present.push_back(level(engine) + 2);
    s.localized.push_back(level(engine) < 7);
  }
  const OperatingPoints c = LrocCurve(s);
  double area = 0;
  for (size_t i = 1; i < c.fpf.size(); ++i)
    area += (c.fpf[i] - c.fpf[i - 1]) * (c.tpf[i] + c.tpf[i - 1]) / 2;
  EXPECT_NEAR(area, LrocArea(s, 0.95).auc, 1e-12);
  EXPECT_EQ(c.fpf.back(), 1.0);
  int localized = 0;
  for (char l : s.localized) localized += l;
  EXPECT_DOUBLE_EQ(CorrectLocalizationAt(c, 1.0), localized / 90.0);
  // At FPF 0: the localized present images rated above every absent one.
  const double top = *std::max_element(s.absent.begin(), s.absent.end());
  int above = 0;
  for (size_t j = 0; j < s.present.size(); ++j) above += s.localized[j] && s.present[j] > top;
  EXPECT_DOUBLE_EQ(CorrectLocalizationAt(c, 0.0), above / 90.0);
}

TEST(Lroc, area_pcl_and_afroc_match_the_scanning_model_s_closed_forms) {
  const ScanModel model{9, 2.0};
  std::mt19937_64 engine(21);
  // The truth of the AFROC area at n0 = n1 = n, by its definition's pairs (docs: the lesions
  // against every image's non-lesion mark, the image's own included).
  const double p_loc = model.Pcl(1.0);
  // Q: a localized lesion of one present image against another present image's non-lesion
  // mark (none when that image is localized; its maximum, below the lesion, when not). On one
  // grid, with the localized density's running integral.
  double q = 0.5 * (1 - p_loc) * p_loc, below = 0;
  const int steps = 56000;
  const double lo = -12, h = 28.0 / steps;
  for (int i = 0; i <= steps; ++i) {
    const double x = lo + i * h, f = model.LocalizedDensity(x);
    const double f1 = Phi(x - model.d) * std::pow(Phi(x), model.g - 1);
    if (i > 0) below += 0.5 * h * (f + model.LocalizedDensity(x - h));
    q += (i == 0 || i == steps ? 0.5 : 1.0) * h * f * (p_loc + f1 - below);
  }
  const int n = 150, runs = 300;
  const double lroc = model.LrocArea();
  const double afroc = (n * lroc + (n - 1) * q + p_loc) / (2.0 * n);
  int covered_lroc = 0, covered_afroc = 0;
  double mean_lroc = 0, mean_afroc = 0, mean_pcl = 0;
  for (int r = 0; r < runs; ++r) {
    const SearchScores s = model.Draw(n, n, engine);
    const AucEstimate a = LrocArea(s, 0.95), f = AfrocArea(s, 0.95);
    covered_lroc += a.ci_low <= lroc && lroc <= a.ci_high;
    covered_afroc += f.ci_low <= afroc && afroc <= f.ci_high;
    mean_lroc += a.auc / runs;
    mean_afroc += f.auc / runs;
    mean_pcl += CorrectLocalizationAt(LrocCurve(s), 0.2) / runs;
  }
  // Means within about 3 standard errors (each run's s.d. is about 0.03).
  EXPECT_NEAR(mean_lroc, lroc, 0.006);
  EXPECT_NEAR(mean_afroc, afroc, 0.006);
  EXPECT_NEAR(mean_pcl, model.Pcl(0.2), 0.008);
  // 95 % intervals: coverage within 3 binomial standard errors (0.013 at 300 runs).
  EXPECT_GE(covered_lroc, static_cast<int>(runs * 0.91));
  EXPECT_GE(covered_afroc, static_cast<int>(runs * 0.91));
}

TEST(Lroc, with_no_signal_localization_is_at_chance) {
  const ScanModel model{25, 0.0};
  std::mt19937_64 engine(8);
  const SearchScores s = model.Draw(100, 4000, engine);
  int localized = 0;
  for (char l : s.localized) localized += l;
  const double pcl = localized / 4000.0, se = std::sqrt(0.04 * 0.96 / 4000);
  EXPECT_NEAR(pcl, 1.0 / 25, 3 * se);
  EXPECT_NEAR(model.Pcl(1.0), 1.0 / 25, 1e-6);
  EXPECT_NEAR(model.LrocArea(), 1.0 / 50, 1e-6);  // 1/G times the AUC of 1/2
}

TEST(Lroc, a_paired_difference_of_an_observer_with_itself_is_zero) {
  const ScanModel model{9, 1.5};
  std::mt19937_64 engine(2);
  const SearchScores s = model.Draw(200, 200, engine);
  const Difference d = LrocAreaDifference(s, s, true, 0.95);
  EXPECT_EQ(d.estimate, 0);
  EXPECT_NEAR(d.standard_error, 0, 1e-12);
  // Two observers of different strength on independent images: the difference's interval
  // covers the closed forms' difference.
  const ScanModel weaker{9, 1.0};
  const SearchScores w = weaker.Draw(400, 400, engine);
  const Difference e = LrocAreaDifference(model.Draw(400, 400, engine), w, false, 0.99);
  EXPECT_LT(e.ci_low, model.LrocArea() - weaker.LrocArea());
  EXPECT_GT(e.ci_high, model.LrocArea() - weaker.LrocArea());
}

}  // namespace
}  // namespace stereobs::stats
