#include "stereobs/stats/planning.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "stereobs/core/random.h"
#include "stereobs/observer/hotelling.h"
#include "stereobs/stats/snr.h"

namespace stereobs::stats {
namespace {

// The held-out SNR of Hotelling templates trained on n images per class of p-dimensional white
// Gaussian noise with a signal of SNR d along the first axis (whitened coordinates lose no
// generality for Gaussian data), each trained by the study's own TrainHotelling: the template's
// exact SNR on new images, w^T ds / |w|, averaged over `trials`.
double SimulatedHeldOutSnr(int64_t p, int64_t n, double d, int trials, uint64_t seed) {
  double sum = 0;
  for (int t = 0; t < trials; ++t) {
    CounterRng rng(RandomStream{seed, Stream::kImagingNoise, 0, static_cast<uint32_t>(t)});
    ClassMoments absent(p), present(p);
    Eigen::VectorXd x(p);
    for (int64_t i = 0; i < n; ++i) {
      for (int64_t k = 0; k < p; ++k) x[k] = rng.Normal();
      absent.Add(x);
      for (int64_t k = 0; k < p; ++k) x[k] = rng.Normal();
      x[0] += d;
      present.Add(x);
    }
    const observer::HotellingTemplate h = observer::TrainHotelling(absent, present, "sim");
    sum += d * h.w[0] / h.w.norm();
  }
  return sum / trials;
}

TEST(Planning, training_error_of_the_held_out_snr_matches_simulation) {
  // Dimensions and counts like a stereo region's: the ratio from 0.5 to 0.95.
  struct Case {
    int64_t p, n;
    double d;
  };
  for (const Case& c : {Case{50, 60, 2.0}, Case{50, 200, 2.0}, Case{100, 150, 3.0},
                        Case{20, 400, 1.0}, Case{128, 1100, 2.5}}) {
    const int trials = c.p * c.n > 50000 ? 20 : 60;
    const double simulated = SimulatedHeldOutSnr(c.p, c.n, c.d, trials, 11) / c.d;
    const double predicted = HeldOutSnrRatio(c.p, c.n, c.n, c.d);
    EXPECT_NEAR(predicted, simulated, 0.03)
        << "p " << c.p << ", n " << c.n << ", d " << c.d << ": predicted " << predicted
        << ", simulated " << simulated;
    EXPECT_LT(predicted, 1.0);
  }
}

TEST(Planning, the_images_for_five_percent_give_five_percent_in_simulation) {
  const int64_t p = 64;
  const double d = 2.0;
  const int64_t n = TrainingImagesForRatio(p, d, 0.95);
  EXPECT_GE(HeldOutSnrRatio(p, n, n, d), 0.95);
  EXPECT_LT(HeldOutSnrRatio(p, n - 1, n - 1, d), 0.95);
  EXPECT_NEAR(SimulatedHeldOutSnr(p, n, d, 20, 5) / d, 0.95, 0.015) << n;
  // More dimensions or a weaker signal need more images.
  EXPECT_GT(TrainingImagesForRatio(2 * p, d, 0.95), n);
  EXPECT_GT(TrainingImagesForRatio(p, d / 2, 0.95), n);
}

TEST(Planning, auc_variance_is_that_of_simulated_binormal_studies) {
  // The spread of the Mann-Whitney AUC over simulated studies of n per class, against
  // Hanley-McNeil's variance at the true AUC Phi(d / sqrt 2).
  for (double d : {0.5, 1.5, 2.5}) {
    const int64_t n = 200;
    const int trials = 400;
    std::vector<double> aucs;
    CounterRng rng(RandomStream{3, Stream::kImagingNoise, 1, 0});
    for (int t = 0; t < trials; ++t) {
      std::vector<double> a(n), b(n);
      for (int64_t i = 0; i < n; ++i) a[i] = rng.Normal(), b[i] = rng.Normal() + d;
      aucs.push_back(EstimateAuc(b, a).auc);
    }
    double mean = 0, var = 0;
    for (double v : aucs) mean += v / trials;
    for (double v : aucs) var += (v - mean) * (v - mean) / (trials - 1);
    const double predicted = AucVariance(AucFromSnr(d), n, n);
    EXPECT_NEAR(std::sqrt(predicted), std::sqrt(var), 0.12 * std::sqrt(var)) << d;
  }
}

TEST(Planning, interval_widths_shrink_as_one_over_root_n_and_match_the_estimates) {
  // The held-out SNR's half-width is HeldOutSnr's interval at those counts.
  EXPECT_NEAR(HeldOutSnrHalfWidth(1.5, 400, 0.95) / HeldOutSnrHalfWidth(1.5, 1600, 0.95), 2.0,
              1e-12);
  EXPECT_NEAR(AucHalfWidth(0.8, 400, 0.95) / AucHalfWidth(0.8, 1600, 0.95), 2.0, 0.01);
  // The ideal SNR's half-width at the expected D^2 is that of the exact interval.
  const double w = IdealSnrHalfWidth(2.0, 50, 500, 0.95);
  EXPECT_GT(w, 0);
  EXPECT_GT(IdealSnrHalfWidth(2.0, 50, 250, 0.95), w);
  EXPECT_TRUE(std::isinf(IdealSnrHalfWidth(2.0, 50, 20, 0.95)));
  EXPECT_EQ(SmallestCount(1, 1000, [](int64_t n) { return n * n >= 400; }), 20);
  EXPECT_EQ(SmallestCount(1, 10, [](int64_t) { return false; }), 10);
}

}  // namespace
}  // namespace stereobs::stats
