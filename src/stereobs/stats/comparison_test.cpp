#include "stereobs/stats/comparison.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stereobs/core/random.h"
#include "stereobs/stats/snr.h"

namespace stereobs::stats {
namespace {

// Test statistics of two observers on the same cases: standard normal noise shared with
// correlation rho, class means separated by snr_a and snr_b.
struct Pair {
  std::vector<double> a_present, a_absent, b_present, b_absent;
  TestStatistics a() const { return {&a_present, &a_absent}; }
  TestStatistics b() const { return {&b_present, &b_absent}; }
};

Pair Simulate(int n, double snr_a, double snr_b, double rho, uint32_t replication) {
  Pair p;
  const RandomStream s{99, Stream::kBootstrap, 7, replication};
  for (int i = 0; i < 2 * n; ++i) {
    const double shared = s.NormalAt(static_cast<uint64_t>(3 * i));
    const double own = s.NormalAt(static_cast<uint64_t>(3 * i + 1));
    const double own_b = s.NormalAt(static_cast<uint64_t>(3 * i + 2));
    const double xa = std::sqrt(rho) * shared + std::sqrt(1 - rho) * own;
    const double xb = std::sqrt(rho) * shared + std::sqrt(1 - rho) * own_b;
    if (i < n) {
      p.a_present.push_back(xa + snr_a), p.b_present.push_back(xb + snr_b);
    } else {
      p.a_absent.push_back(xa), p.b_absent.push_back(xb);
    }
  }
  return p;
}

TEST(Placements, give_the_mann_whitney_auc_and_delong_variance) {
  const Pair p = Simulate(120, 1.0, 0.5, 0.5, 1);
  std::vector<double> tied = p.a_present;
  tied[3] = p.a_absent[5];  // a tie counts 1/2
  const Placements pl = ComputePlacements(tied, p.a_absent);
  const AucEstimate e = EstimateAuc(tied, p.a_absent);
  EXPECT_NEAR(pl.auc, e.auc, 1e-14);
  const Difference alone = AucDifference({&tied, &p.a_absent}, {&tied, &p.a_absent}, false, 0.95);
  // Unpaired, a set against itself: twice the DeLong variance of one AUC.
  EXPECT_NEAR(alone.standard_error * alone.standard_error, 2 * e.variance, 1e-15);
}

TEST(AucDifference, paired_variance_agrees_with_a_bootstrap) {
  const Pair p = Simulate(300, 1.1, 0.9, 0.9, 2);
  const Difference d = AucDifference(p.a(), p.b(), true, 0.95);
  const Resamples r = DrawResamples(300, 300, 2000, 5);
  double sum = 0, sum2 = 0;
  for (size_t k = 0; k < r.present.size(); ++k) {
    std::vector<double> ap, aa, bp, ba;
    for (uint32_t i : r.present[k]) ap.push_back(p.a_present[i]), bp.push_back(p.b_present[i]);
    for (uint32_t j : r.absent[k]) aa.push_back(p.a_absent[j]), ba.push_back(p.b_absent[j]);
    const double diff = EstimateAuc(ap, aa).auc - EstimateAuc(bp, ba).auc;
    sum += diff, sum2 += diff * diff;
  }
  const double n = static_cast<double>(r.present.size());
  const double bootstrap_variance = (sum2 - sum * sum / n) / (n - 1);
  EXPECT_NEAR(d.standard_error * d.standard_error / bootstrap_variance, 1.0, 0.10);
}

TEST(AucDifference, identical_statistics_differ_by_exactly_zero) {
  const Pair p = Simulate(100, 1.0, 1.0, 0.5, 3);
  for (bool paired : {true, false}) {
    const Difference d = AucDifference(p.a(), p.a(), paired, 0.95);
    EXPECT_EQ(d.estimate, 0.0);
    EXPECT_EQ(d.p_value, 1.0);
    if (paired) {
      EXPECT_EQ(d.standard_error, 0.0);
    }
  }
  const Difference s = SnrDifference(p.a(), p.a(), true, 0.95, 11, 200);
  EXPECT_EQ(s.estimate, 0.0);
  EXPECT_EQ(s.ci_low, 0.0);
  EXPECT_EQ(s.ci_high, 0.0);
  EXPECT_EQ(s.p_value, 1.0);
  const Difference g = SnrRatio(p.a(), p.a(), 1, 0.95, 11, 200);
  EXPECT_EQ(g.estimate, 1.0);
  EXPECT_EQ(g.ci_low, 1.0);
  EXPECT_EQ(g.ci_high, 1.0);
}

TEST(AucDifference, pairing_finds_an_effect_that_separate_intervals_miss) {
  // Strongly correlated statistics (as sweep points sharing their images) and a small effect.
  const Pair p = Simulate(500, 1.2, 1.05, 0.98, 4);
  const AucEstimate a = EstimateAuc(p.a_present, p.a_absent),
                    b = EstimateAuc(p.b_present, p.b_absent);
  EXPECT_LT(a.ci_low, b.ci_high);  // the separate intervals overlap
  const Difference paired = AucDifference(p.a(), p.b(), true, 0.95);
  EXPECT_GT(paired.ci_low, 0.0);  // the paired one excludes zero
  EXPECT_LT(paired.p_value, 0.001);
  const Difference unpaired = AucDifference(p.a(), p.b(), false, 0.95);
  EXPECT_LT(unpaired.ci_low, 0.0);
  const Difference snr = SnrDifference(p.a(), p.b(), true, 0.95, 3, 1000);
  EXPECT_GT(snr.ci_low, 0.0);
  EXPECT_LT(SnrDifference(p.a(), p.b(), false, 0.95, 3, 1000).ci_low, 0.0);
}

TEST(AucDifference, paired_interval_covers_the_true_difference_at_its_nominal_rate) {
  // Gaussian statistics: the true AUC of each is Phi(SNR / sqrt 2).
  const double truth = AucFromSnr(1.2) - AucFromSnr(1.0);
  constexpr int kReplications = 1000;
  int covered = 0;
  for (uint32_t r = 0; r < kReplications; ++r) {
    const Pair p = Simulate(150, 1.2, 1.0, 0.9, 100 + r);
    const Difference d = AucDifference(p.a(), p.b(), true, 0.95);
    covered += d.ci_low <= truth && truth <= d.ci_high;
  }
  const double rate = static_cast<double>(covered) / kReplications;
  // 95 % nominal; the binomial standard error of the rate is 0.7 %.
  EXPECT_GT(rate, 0.93) << rate;
  EXPECT_LT(rate, 0.97) << rate;
}

TEST(SnrRatio, the_gain_of_a_better_observer_is_above_one_and_reproducible) {
  const Pair p = Simulate(400, 1.4, 1.0, 0.7, 6);
  const Difference g = SnrRatio(p.a(), p.b(), 1, 0.95, 8, 500);
  EXPECT_NEAR(g.estimate,
              StatisticSnr(p.a_present, p.a_absent) / StatisticSnr(p.b_present, p.b_absent), 1e-15);
  EXPECT_GT(g.ci_low, 1.0);
  EXPECT_LT(g.p_value, 0.01);
  const Difference again = SnrRatio(p.a(), p.b(), 1, 0.95, 8, 500);
  EXPECT_EQ(again.ci_low, g.ci_low);
  EXPECT_EQ(again.ci_high, g.ci_high);
  const Difference efficiency = SnrRatio(p.a(), p.b(), 2, 0.95, 8, 500);
  EXPECT_NEAR(efficiency.estimate, g.estimate * g.estimate, 1e-12);
}

TEST(HeldOutSnr, interval_covers_the_true_snr_at_its_nominal_rate) {
  int covered = 0;
  constexpr int kReplications = 1000;
  for (uint32_t r = 0; r < kReplications; ++r) {
    const Pair p = Simulate(150, 1.3, 1.0, 0.5, 5000 + r);
    const Difference d = HeldOutSnr(p.a(), 0.95);
    covered += d.ci_low <= 1.3 && 1.3 <= d.ci_high;
  }
  const double rate = static_cast<double>(covered) / kReplications;
  EXPECT_GT(rate, 0.93) << rate;
  EXPECT_LT(rate, 0.97) << rate;
}

TEST(HolmAdjusted, steps_down_and_keeps_the_order_given) {
  const std::vector<double> adjusted = HolmAdjusted({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adjusted.size(), 4u);
  EXPECT_DOUBLE_EQ(adjusted[3], 0.02);  // 4 x 0.005
  EXPECT_DOUBLE_EQ(adjusted[0], 0.03);  // 3 x 0.01
  EXPECT_DOUBLE_EQ(adjusted[2], 0.06);  // 2 x 0.03
  EXPECT_DOUBLE_EQ(adjusted[1], 0.06);  // 1 x 0.04, raised to the step before
  EXPECT_EQ(HolmAdjusted({0.9, 0.8})[0], 1.0);
}

}  // namespace
}  // namespace stereobs::stats
