#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/stats/moments.h"
#include "stereobs/stats/snr.h"

namespace stereobs::stats {
namespace {

// Draws x = mean + L z, z standard normal, from a counter-based stream.
Eigen::VectorXd DrawNormal(CounterRng& rng, const Eigen::VectorXd& mean,
                           const Eigen::MatrixXd& chol) {
  Eigen::VectorXd z(mean.size());
  for (Eigen::Index i = 0; i < z.size(); ++i) z[i] = rng.Normal();
  return mean + chol * z;
}

// A fixed, non-diagonal covariance and a signal with known SNR^2 = ds^T K^-1 ds.
struct Problem {
  Eigen::MatrixXd k, chol;
  Eigen::VectorXd ds;
  double snr2;
};
Problem MakeProblem(Eigen::Index p, double snr) {
  Problem pr;
  pr.k = Eigen::MatrixXd::Identity(p, p);
  for (Eigen::Index i = 0; i + 1 < p; ++i) pr.k(i, i + 1) = pr.k(i + 1, i) = 0.4;
  pr.chol = pr.k.llt().matrixL();
  pr.ds = Eigen::VectorXd::LinSpaced(p, 1.0, 2.0);
  const double raw = pr.ds.dot(pr.k.ldlt().solve(pr.ds));
  pr.ds *= snr / std::sqrt(raw);
  pr.snr2 = pr.ds.dot(pr.k.ldlt().solve(pr.ds));
  return pr;
}

double PluginD2(const ClassMoments& a, const ClassMoments& b) {
  const Eigen::VectorXd d = b.mean() - a.mean();
  return d.dot(PooledCovariance(a, b).ldlt().solve(d));
}

TEST(Moments, match_the_two_pass_mean_and_covariance) {
  CounterRng rng(RandomStream{1, Stream::kImagingNoise, 0, 0});
  const Problem pr = MakeProblem(3, 1.0);
  std::vector<Eigen::VectorXd> xs;
  ClassMoments m(3);
  for (int i = 0; i < 500; ++i) {
    xs.push_back(DrawNormal(rng, Eigen::Vector3d(100, -5, 1e6), pr.chol));
    m.Add(xs.back());
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : xs) mean += x / 500.0;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (const auto& x : xs) s += (x - mean) * (x - mean).transpose();
  EXPECT_LT((m.mean() - mean).norm(), 1e-9);
  EXPECT_LT((m.scatter() - s).norm(), 1e-7 * s.norm());
  EXPECT_EQ(m.count(), 500);
}

TEST(Moments, added_in_parallel_are_the_same_bits_as_added_alone) {
  // Dimensions below, at and across the column blocks, on one thread and on two.
  for (const int threads : {1, 2}) {
    const ThreadLimit limit(threads);
    for (const Eigen::Index n : {1, 7, 64, 65, 300, 1030}) {
      CounterRng rng(RandomStream{9, Stream::kImagingNoise, 0, static_cast<uint32_t>(n)});
      ClassMoments alone(n), parallel(n);
      for (int i = 0; i < 40; ++i) {
        Eigen::VectorXd x(n);
        for (Eigen::Index k = 0; k < n; ++k)
          x(k) = 1e3 * rng.Uniform() - 3.0 * static_cast<double>(k);
        alone.Add(x);
        parallel.AddInParallel(x);
      }
      EXPECT_EQ(parallel.count(), alone.count());
      EXPECT_TRUE(parallel.mean() == alone.mean()) << n;
      EXPECT_TRUE(parallel.scatter() == alone.scatter()) << n << " on " << threads;
    }
  }
}

TEST(Moments, merging_in_any_order_gives_the_same_result_to_rounding) {
  CounterRng rng(RandomStream{2, Stream::kImagingNoise, 0, 0});
  const Problem pr = MakeProblem(4, 1.0);
  std::vector<ClassMoments> parts(5, ClassMoments(4));
  ClassMoments all(4);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::VectorXd x = DrawNormal(rng, Eigen::VectorXd::Constant(4, 50.0), pr.chol);
    parts[static_cast<size_t>(i % 5 == 0 ? 0 : i % 3 + 1)].Add(x);  // uneven parts, one empty
    all.Add(x);
  }
  ClassMoments forward(4), backward(4), tree(4);
  for (size_t i = 0; i < parts.size(); ++i) forward.Merge(parts[i]);
  for (size_t i = parts.size(); i-- > 0;) backward.Merge(parts[i]);
  ClassMoments left = parts[0], right = parts[3];
  left.Merge(parts[1]);
  right.Merge(parts[2]);
  right.Merge(parts[4]);
  tree.Merge(right);
  tree.Merge(left);
  for (const ClassMoments* m : {&forward, &backward, &tree}) {
    EXPECT_EQ(m->count(), 1000);
    EXPECT_LT((m->mean() - all.mean()).norm(), 1e-10);
    EXPECT_LT((m->scatter() - all.scatter()).norm(), 1e-9 * all.scatter().norm());
  }
}

TEST(HotellingSnr, corrected_estimate_is_unbiased_and_the_interval_covers_at_its_level) {
  // 1000 trials of p = 4, 40 images per class, true SNR 1.5. Plug-in D^2 is biased up by about
  // p (1/n1 + 1/n2) + more; the corrected estimate's mean must be within 4 standard errors of
  // the truth, and the 95 % interval must cover it in 95 % +- 2 % of trials (3 binomial sd).
  const Eigen::Index p = 4;
  const int n = 40, trials = 1000;
  const Problem pr = MakeProblem(p, 1.5);
  CounterRng rng(RandomStream{7, Stream::kImagingNoise, 0, 1});
  double sum_corrected = 0, sum_corrected2 = 0, sum_plugin = 0;
  int covered = 0;
  for (int t = 0; t < trials; ++t) {
    ClassMoments a(p), b(p);
    for (int i = 0; i < n; ++i) {
      a.Add(DrawNormal(rng, Eigen::VectorXd::Zero(p), pr.chol));
      b.Add(DrawNormal(rng, pr.ds, pr.chol));
    }
    const SnrEstimate e = EstimateHotellingSnr(PluginD2(a, b), n, n, p);
    sum_corrected += e.snr2_corrected;
    sum_corrected2 += e.snr2_corrected * e.snr2_corrected;
    sum_plugin += e.d2;
    covered += e.ci_low <= std::sqrt(pr.snr2) && std::sqrt(pr.snr2) <= e.ci_high;
    ASSERT_LE(e.ci_low, e.snr);
    ASSERT_GE(e.ci_high, e.snr_corrected);
  }
  const double mean = sum_corrected / trials;
  const double sd = std::sqrt(sum_corrected2 / trials - mean * mean);
  EXPECT_NEAR(mean, pr.snr2, 4 * sd / std::sqrt(trials));
  EXPECT_GT(sum_plugin / trials, pr.snr2 + 0.15);  // the plug-in really is biased
  EXPECT_NEAR(covered / static_cast<double>(trials), 0.95, 0.02);
}

TEST(HotellingSnr, white_noise_snr_is_the_signal_norm_over_sigma) {
  // K = sigma^2 I: SNR = |ds| / sigma. With 20000 images per class the estimate is tight.
  const Eigen::Index p = 10;
  const double sigma = 3;
  Eigen::VectorXd ds = Eigen::VectorXd::Zero(p);
  ds[2] = 2, ds[7] = -1.5;  // |ds| = 2.5
  const Eigen::MatrixXd chol = sigma * Eigen::MatrixXd::Identity(p, p);
  CounterRng rng(RandomStream{11, Stream::kImagingNoise, 0, 2});
  ClassMoments a(p), b(p);
  for (int i = 0; i < 20000; ++i) {
    a.Add(DrawNormal(rng, Eigen::VectorXd::Zero(p), chol));
    b.Add(DrawNormal(rng, ds, chol));
  }
  const SnrEstimate e = EstimateHotellingSnr(PluginD2(a, b), 20000, 20000, p);
  const double truth = 2.5 / sigma;
  EXPECT_GE(truth, e.ci_low);
  EXPECT_LE(truth, e.ci_high);
  EXPECT_LT(e.ci_high - e.ci_low, 0.05);
}

TEST(HotellingSnr, interval_starts_at_zero_for_no_signal) {
  // D^2 = 0.05 with 100 + 100 images and p = 5 is below what no signal typically gives.
  const SnrEstimate e = EstimateHotellingSnr(0.05, 100, 100, 5);
  EXPECT_EQ(e.ci_low, 0.0);
  EXPECT_GT(e.ci_high, 0.0);
  EXPECT_EQ(e.snr_corrected, 0.0);  // negative corrected SNR^2 clips to 0 for the SNR
  EXPECT_LT(e.snr2_corrected, 0.0);
}

TEST(Auc, mann_whitney_and_delong_match_a_hand_computed_table_with_ties) {
  // present {3, 2, 2, 1}, absent {1, 2, 0}. psi(x, y): 1 above, 1/2 tied, 0 below.
  //   x = 3: 1 1 1 -> 3;   x = 2: 1 .5 1 -> 2.5 (twice);   x = 1: .5 0 1 -> 1.5
  // AUC = (3 + 2.5 + 2.5 + 1.5) / 12 = 9.5 / 12.
  // V10 = {1, 5/6, 5/6, 1/2}; V01 (per absent y over the 4 x) = {3.5/4, 2/4, 4/4}.
  // S10 = var(V10) = (25 + 1 + 1 + 49) / 576 / 3 = 19/432, S01 = var(V01) = (4 + 49 + 25) / 576
  // / 2 = 13/192; Var = S10 / 4 + S01 / 3.
  const AucEstimate e = EstimateAuc({3, 2, 2, 1}, {1, 2, 0});
  EXPECT_DOUBLE_EQ(e.auc, 9.5 / 12);
  const double m10 = 9.5 / 12;
  const double v10[] = {1, 5.0 / 6, 5.0 / 6, 0.5}, v01[] = {0.875, 0.5, 1.0};
  double s10 = 0, s01 = 0;
  for (double v : v10) s10 += (v - m10) * (v - m10) / 3;
  for (double v : v01) s01 += (v - m10) * (v - m10) / 2;
  EXPECT_NEAR(s10, 19.0 / 432, 1e-15);
  EXPECT_NEAR(s01, 13.0 / 192, 1e-15);
  EXPECT_NEAR(e.variance, s10 / 4 + s01 / 3, 1e-15);
  EXPECT_LE(e.ci_high, 1.0);
  EXPECT_GE(e.ci_low, 0.0);
}

TEST(Auc, separated_and_identical_samples) {
  EXPECT_EQ(EstimateAuc({5, 6, 7}, {1, 2}).auc, 1.0);
  EXPECT_EQ(EstimateAuc({1, 2}, {5, 6, 7}).auc, 0.0);
  EXPECT_EQ(EstimateAuc({4, 4}, {4, 4, 4}).auc, 0.5);
}

TEST(Auc, agrees_with_phi_of_snr_over_root_two_for_gaussian_statistics) {
  CounterRng rng(RandomStream{5, Stream::kImagingNoise, 0, 3});
  std::vector<double> present, absent;
  for (int i = 0; i < 4000; ++i) {
    present.push_back(1.2 + rng.Normal());
    absent.push_back(rng.Normal());
  }
  const AucEstimate e = EstimateAuc(present, absent);
  EXPECT_NEAR(e.auc, AucFromSnr(1.2), 3 * std::sqrt(e.variance));
  EXPECT_NEAR(StatisticSnr(present, absent), 1.2, 0.1);
  EXPECT_NEAR(AucFromSnr(0), 0.5, 1e-15);
  EXPECT_NEAR(AucFromSnr(1.8123876), 0.9, 1e-6);
}

}  // namespace
}  // namespace stereobs::stats
