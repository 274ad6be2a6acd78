#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>
#include <limits>
#include <vector>

#include "stereobs/core/parallel.h"
#include "stereobs/object/backgrounds.h"
#include "test_util.h"

namespace stereobs::object {
namespace {

using testing::As;
using testing::MakeModel;

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// Probability of each gray level of round(clip(mean + sd z)): level g collects [g - 1/2, g + 1/2),
// level 0 everything below 1/2 and level 255 everything from 254.5 up.
std::vector<double> GrayLevelProbabilities(double mean, double sd) {
  std::vector<double> p(256);
  for (int g = 0; g < 256; ++g) {
    const double lo = g == 0 ? 0.0 : Phi((g - 0.5 - mean) / sd);
    const double hi = g == 255 ? 1.0 : Phi((g + 0.5 - mean) / sd);
    p[g] = hi - lo;
  }
  return p;
}

struct Moments {
  double mean = 0, variance = 0, fourth = 0;  // fourth central moment
};

Moments ExactMoments(const std::vector<double>& p) {
  Moments m;
  for (int g = 0; g < 256; ++g) m.mean += g * p[g];
  for (int g = 0; g < 256; ++g) {
    const double d = g - m.mean;
    m.variance += d * d * p[g];
    m.fourth += d * d * d * d * p[g];
  }
  return m;
}

TEST(WhiteNoise, table_thresholds_are_the_exact_clipped_rounded_gaussian_cdf) {
  const WhiteNoise white(128, 32, 1, RandomEngine::kPhilox);
  const auto& t = white.thresholds();
  for (int g = 1; g < 256; ++g) {
    // The fraction of 32-bit words below threshold g is P(level < g), up to 2^-32 and the
    // 1e-16 accuracy of Phi^-1.
    EXPECT_NEAR(static_cast<double>(t[g]) * 0x1p-32, Phi((g - 0.5 - 128) / 32), 1e-9) << g;
  }
}

// Why checking a few words around each threshold covers all 2^32 words: consecutive words move
// x = mean + sd Phi^-1(u) by at least sd 2^-32 / phi(0) = 1.9e-8 gray levels, while rounding in
// Phi^-1 is below 1e-13. So the gray level of w can only disagree with the table's ordering
// within a word of a threshold, and those words are all checked.
TEST(WhiteNoise, table_lookup_equals_direct_evaluation_for_every_boundary_word) {
  const WhiteNoise white(128, 32, 1, RandomEngine::kPhilox);
  const auto& t = white.thresholds();
  for (int g = 1; g < 256; ++g) {
    for (int64_t d = -3; d <= 3; ++d) {
      const int64_t w = static_cast<int64_t>(t[g]) + d;
      if (w < 0 || w > 0xffffffffLL) continue;
      const auto word = static_cast<uint32_t>(w);
      ASSERT_EQ(white.GrayFromWord(word), QuantizeGray(white.ValueFromWord(word))) << w;
    }
  }
  const RandomStream s{77, Stream::kBackgroundVoxels, 0, 0};
  std::vector<uint32_t> words(1000000);
  for (uint64_t n = 0; n < words.size(); ++n) {
    const uint32_t w = words[n] = s.WordAt(n);
    ASSERT_EQ(white.GrayFromWord(w), QuantizeGray(white.ValueFromWord(w))) << w;
  }
  // The array form, as the volumes use it, word by word the same.
  for (int g = 1; g < 256; ++g)
    for (int64_t d = -3; d <= 3; ++d) {
      const int64_t w = static_cast<int64_t>(t[g]) + d;
      if (w >= 0 && w <= 0xffffffffLL) words.push_back(static_cast<uint32_t>(w));
    }
  std::vector<uint8_t> gray(words.size());
  white.GrayLevelsFromWords(words.data(), words.size(), gray.data());
  for (size_t n = 0; n < words.size(); ++n) ASSERT_EQ(gray[n], white.GrayFromWord(words[n])) << n;
}

TEST(WhiteNoise, gray_levels_have_the_exact_mean_and_variance_of_the_clipped_gaussian) {
  // 8 volumes of 64^3: n = 2.1e6 voxels. Bounds are 5 standard errors: sqrt(var / n) for the
  // mean (0.11 gray levels) and sqrt((mu4 - var^2) / n) for the variance (1.4 gray levels^2).
  const ObjectModel model = MakeModel({"volume.size=64", "signal.type=none"});
  const Moments exact = ExactMoments(GrayLevelProbabilities(128, 32));
  double n = 0, sum = 0, sum2 = 0;
  for (uint32_t i = 0; i < 8; ++i) {
    const auto& g = As<uint8_t>(model.Generate({Hypothesis::kAbsent, i}));
    for (int64_t v = 0; v < g.size(); ++v) {
      sum += g[v];
      sum2 += static_cast<double>(g[v]) * g[v];
    }
    n += static_cast<double>(g.size());
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, exact.mean, 5 * std::sqrt(exact.variance / n));
  EXPECT_NEAR(var, exact.variance,
              5 * std::sqrt((exact.fourth - exact.variance * exact.variance) / n));
  // The figures docs/volumes.md quotes: clipping takes a little more mass off the top (254.5 is
  // nearer 128 than 0.5 is) and rounding adds 1/12 to the variance, clipping takes more away.
  EXPECT_NEAR(exact.mean, 127.999966, 1e-6);
  EXPECT_NEAR(exact.variance, 1023.9514, 1e-4);
}

TEST(WhiteNoise, gray_level_frequencies_match_their_probabilities) {
  // Pearson's chi-square over the levels with expected count >= 5; 255 degrees of freedom at
  // most, and 400 is beyond its 99.999th percentile.
  const ObjectModel model = MakeModel({"volume.size=128", "signal.type=none"});
  const auto& g = As<uint8_t>(model.Generate({Hypothesis::kAbsent, 0}));
  std::vector<double> counts(256);
  for (int64_t v = 0; v < g.size(); ++v) ++counts[g[v]];
  const std::vector<double> p = GrayLevelProbabilities(128, 32);
  double chi2 = 0;
  for (int level = 0; level < 256; ++level) {
    const double expected = p[level] * static_cast<double>(g.size());
    if (expected < 5) continue;
    chi2 += (counts[level] - expected) * (counts[level] - expected) / expected;
  }
  EXPECT_LT(chi2, 400.0);
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

TEST(WhiteNoise, neighbouring_voxels_are_uncorrelated) {
  // Under independence the sample correlation has standard error 1/sqrt(n); bound 5/sqrt(n).
  const ObjectModel model = MakeModel({"volume.size=96", "signal.type=none"});
  const auto& g = As<uint8_t>(model.Generate({Hypothesis::kAbsent, 3}));
  const Extent3 e = g.extent();
  for (const auto& [di, dj, dk] : {std::array<int, 3>{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}}) {
    std::vector<double> a, b;
    for (int64_t k = 0; k + dk < e.nz; ++k)
      for (int64_t j = 0; j + dj < e.ny; ++j)
        for (int64_t i = 0; i + di < e.nx; ++i) {
          a.push_back(g(i, j, k));
          b.push_back(g(i + di, j + dj, k + dk));
        }
    EXPECT_LT(std::fabs(Correlation(a, b)), 5 / std::sqrt(static_cast<double>(a.size())))
        << di << dj << dk;
  }
}

TEST(WhiteNoise, images_and_hypotheses_are_uncorrelated) {
  const ObjectModel model = MakeModel({"volume.size=64", "signal.type=none"});
  auto values = [&](Hypothesis h, uint32_t index) {
    const auto& g = As<uint8_t>(model.Generate({h, index}));
    return std::vector<double>(g.data(), g.data() + g.size());
  };
  const auto a0 = values(Hypothesis::kAbsent, 0);
  const double bound = 5 / std::sqrt(static_cast<double>(a0.size()));
  EXPECT_LT(std::fabs(Correlation(a0, values(Hypothesis::kAbsent, 1))), bound);
  EXPECT_LT(std::fabs(Correlation(a0, values(Hypothesis::kPresent, 0))), bound);
  EXPECT_LT(std::fabs(Correlation(a0, values(Hypothesis::kAbsent, 1000000))), bound);
}

TEST(WhiteNoise, float_voxels_keep_the_unclipped_gaussian) {
  const ObjectModel model =
      MakeModel({"volume.size=64", "signal.type=none", "volume.voxel_type=float32"});
  const auto& g = As<float>(model.Generate({Hypothesis::kAbsent, 0}));
  const VolumeStats s = ComputeStats(Volume(g));
  const double n = static_cast<double>(g.size());
  EXPECT_NEAR(s.mean, 128.0, 5 * 32 / std::sqrt(n));
  EXPECT_NEAR(s.variance, 1024.0, 5 * 1024 * std::sqrt(2 / n));
  EXPECT_LT(s.min, 0.0);  // not clipped: 4 sigma below the mean happens among 262144 voxels
  // Float voxels are the same draws as the gray levels, before rounding.
  const ObjectModel gray = MakeModel({"volume.size=64", "signal.type=none"});
  const auto& q = As<uint8_t>(gray.Generate({Hypothesis::kAbsent, 0}));
  for (int64_t v = 0; v < 1000; ++v) EXPECT_EQ(q[v], QuantizeGray(g[v])) << v;
}

void ExpectQuantizedRows(const std::vector<double>& x) {
  for (size_t n = 0; n <= x.size(); ++n) {
    std::vector<uint8_t> out(n);
    const int64_t clipped =
        QuantizeGrayRow(x.data() + x.size() - n, static_cast<int64_t>(n), out.data());
    int64_t expected = 0;
    for (size_t v = 0; v < n; ++v) {
      const double value = x[x.size() - n + v];
      ASSERT_EQ(out[v], QuantizeGray(value)) << value;
      expected += value < 0.0 || value > 255.0;
    }
    ASSERT_EQ(clipped, expected) << n;
  }
}

TEST(QuantizeGray, a_row_gives_each_value_its_gray_level_and_counts_the_clipped) {
  // Both ends, the half-way points, NaN, signed zeros, subnormals, and every length up to a few
  // vectors (the clones' remainders).
  std::vector<double> x = {-1e300,
                           -256.0,
                           -0.5,
                           -0.0,
                           0.0,
                           4.9e-324,
                           0.25,
                           0.49999999999999994,
                           0.5,
                           0.5000000000000001,
                           1.5,
                           127.5,
                           254.49999999999997,
                           254.5,
                           254.99999999999997,
                           255.0,
                           255.00000000000003,
                           1e300,
                           std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()};
  for (int i = 0; i < 200; ++i) x.push_back(-20.0 + 1.4 * i);
  const int64_t supported = hwy::SupportedTargets();
  int tried = 0;
  for (int64_t target = 1; target != 0 && target <= supported; target <<= 1) {
    if ((supported & target) == 0) continue;
    hwy::SetSupportedTargetsForTest(target);
    ExpectQuantizedRows(x);
    ++tried;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(tried, 2);
}

TEST(WhiteNoise, mersenne_twister_option_is_reproducible_with_the_right_moments) {
  const ObjectModel model =
      MakeModel({"volume.size=64", "signal.type=none"}, {1, RandomEngine::kMt19937});
  const Volume a = model.Generate({Hypothesis::kAbsent, 5});
  EXPECT_EQ(a, model.Generate({Hypothesis::kAbsent, 5}));
  EXPECT_NE(a, model.Generate({Hypothesis::kAbsent, 6}));
  const VolumeStats s = ComputeStats(a);
  const Moments exact = ExactMoments(GrayLevelProbabilities(128, 32));
  EXPECT_NEAR(s.mean, exact.mean, 5 * std::sqrt(exact.variance / static_cast<double>(s.count)));
}

}  // namespace
}  // namespace stereobs::object
