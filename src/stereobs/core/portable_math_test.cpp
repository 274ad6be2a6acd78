#include "stereobs/core/portable_math.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>
#include <limits>
#include <vector>

#include "stereobs/core/check.h"
#include "stereobs/core/random.h"

namespace stereobs {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

TEST(PortableMath, log_agrees_with_libm_to_a_few_ulp) {
  for (double x : {1e-300, 1e-10, 0.1, 0.5, 0.70710678, 0.9999999, 1.0, 1.0000001, 2.0, 3.0, 10.0,
                   12345.678, 1e100, 1e300}) {
    EXPECT_NEAR(PortableLog(x), std::log(x), 4 * kEps * std::max(1.0, std::fabs(std::log(x)))) << x;
  }
  for (int i = 1; i < 20000; ++i) {
    const double x = i * 0.0137;
    EXPECT_NEAR(PortableLog(x), std::log(x), 4 * kEps * std::max(1.0, std::fabs(std::log(x))));
  }
}

TEST(PortableMath, log_of_exact_powers_of_two_is_exact_multiple_of_ln2) {
  EXPECT_EQ(PortableLog(1.0), 0.0);
  EXPECT_NEAR(PortableLog(1024.0), 10 * std::log(2.0), 2 * kEps * 10);
}

TEST(PortableMath, exp_agrees_with_libm_to_a_few_ulp) {
  for (int i = -7000; i <= 7000; ++i) {
    const double x = i * 0.1;
    const double expected = std::exp(x);
    if (expected == 0 || std::isinf(expected)) continue;
    EXPECT_NEAR(PortableExp(x), expected, 4 * kEps * expected) << x;
  }
  EXPECT_EQ(PortableExp(0.0), 1.0);
  EXPECT_EQ(PortableExp(-800.0), 0.0);
  EXPECT_TRUE(std::isinf(PortableExp(800.0)));
}

TEST(PortableMath, normal_quantile_matches_known_percentage_points) {
  // Values of Phi^-1 to 16 digits (Abramowitz & Stegun 26.2; Wichura 1988, table 2).
  EXPECT_EQ(NormalQuantile(0.5), 0.0);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-15);
  EXPECT_NEAR(NormalQuantile(0.025), -1.959963984540054, 1e-15);
  EXPECT_NEAR(NormalQuantile(0.9), 1.2815515655446004, 1e-15);
}

TEST(PortableMath, normal_quantile_is_accurate_far_in_the_tails) {
  for (double p : {1e-5, 1e-10, 1e-20, 1e-100, 1e-300}) {
    const double z = NormalQuantile(p);
    EXPECT_NEAR(0.5 * std::erfc(-z / std::sqrt(2.0)) / p, 1.0, 1e-12) << p;
  }
}

TEST(PortableMath, normal_quantile_is_odd_about_one_half) {
  // Dyadic p, so that 1 - p is exact.
  for (double p : {0.25, 0.0625, 0.001953125, 0x1p-30, 0x1p-40})
    EXPECT_EQ(NormalQuantile(1 - p), -NormalQuantile(p)) << p;
}

TEST(PortableMath, normal_quantile_inverts_the_normal_cdf) {
  for (int i = 1; i < 2000; ++i) {
    const double p = i / 2000.0;
    const double z = NormalQuantile(p);
    const double cdf = 0.5 * std::erfc(-z / std::sqrt(2.0));
    EXPECT_NEAR(cdf, p, 1e-15) << p;
  }
}

TEST(PortableMath, normal_quantile_steps_back_by_no_more_than_rounding) {
  // Neighbouring p a few ulp apart, across the branch points |p - 1/2| = 0.425 and
  // sqrt(-log p) = 5: any decrease is rounding, below 8 ulp of z.
  for (double split : {0.075, 0.925, std::exp(-25.0), 0.3}) {
    double previous = -std::numeric_limits<double>::infinity();
    for (int i = -2000; i <= 2000; ++i) {
      const double p = split * (1 + i * 1e-15);
      const double z = NormalQuantile(p);
      EXPECT_GE(z, previous - 8 * kEps * std::fabs(z)) << p;
      previous = z;
    }
    // Over a wider step the increase is real.
    EXPECT_LT(NormalQuantile(split * (1 - 1e-9)), NormalQuantile(split * (1 + 1e-9)));
  }
}

// The arguments the batched quantile must give the scalar bits for: the uniforms of random words
// (as the imaging noise draws them), both branch points with their neighbours, the far tails,
// subnormals, and arguments outside (0, 1) left to the scalar function's check.
std::vector<double> QuantileArguments() {
  std::vector<double> p;
  const RandomStream stream{11, Stream::kImagingNoise, 0, 3};
  std::vector<uint32_t> words(4 * 50000);
  stream.Words(0, 50000, words.data());
  for (size_t i = 0; i + 1 < words.size(); i += 2)
    p.push_back(UniformFromWords(words[i], words[i + 1]));
  for (double split : {0.075, 0.925, std::exp(-25.0), 1 - std::exp(-25.0)})
    for (int i = -300; i <= 300; ++i) p.push_back(split * (1 + i * 1e-15));
  for (double x : {0.5, 0x1p-53, 1 - 0x1p-53, 1e-300, 1e-310, 4.9e-324, 0x1p-1022, 0.0750000001})
    p.push_back(x);
  return p;
}

TEST(PortableMath, batched_normal_quantiles_equal_the_scalar_bits_on_every_target) {
  const std::vector<double> p = QuantileArguments();
  std::vector<double> want(p.size());
  for (size_t i = 0; i < p.size(); ++i) want[i] = NormalQuantile(p[i]);
  const int64_t supported = hwy::SupportedTargets();
  int tried = 0;
  for (int64_t target = 1; target != 0 && target <= supported; target <<= 1) {
    if ((supported & target) == 0) continue;
    hwy::SetSupportedTargetsForTest(target);
    // Every length up to a few vectors (partial vectors at the end), then all at once, and
    // from an odd start (unaligned loads).
    for (size_t n = 0; n <= 40; ++n) {
      std::vector<double> z(n);
      NormalQuantiles(p.data() + p.size() - n, n, z.data());
      for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(z[i], want[p.size() - n + i]) << hwy::TargetName(target) << " " << n;
    }
    std::vector<double> z(p.size() - 1);
    NormalQuantiles(p.data() + 1, z.size(), z.data());
    for (size_t i = 0; i < z.size(); ++i)
      ASSERT_EQ(z[i], want[i + 1]) << hwy::TargetName(target) << " p = " << p[i + 1];
    ++tried;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(tried, 2);
}

TEST(PortableMath, batched_normal_quantiles_refuse_what_the_scalar_function_refuses) {
  const double bad[] = {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
  double z[8];
  EXPECT_THROW(NormalQuantiles(bad, 8, z), InternalError);
}

}  // namespace
}  // namespace stereobs
