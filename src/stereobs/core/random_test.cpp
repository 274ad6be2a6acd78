#include "stereobs/core/random.h"

#include <Random123/philox.h>
#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "stereobs/core/philox_lanes.h"

namespace stereobs {
namespace {

TEST(Random, philox_matches_the_published_known_answer) {
  // Random123's kat_vectors: philox4x32 10 rounds, counter 0 and key 0.
  const r123::Philox4x32 philox;
  const auto out = philox({{0, 0, 0, 0}}, {{0, 0}});
  EXPECT_EQ(out[0], 0x6627e8d5u);
  EXPECT_EQ(out[1], 0xe169c58du);
  EXPECT_EQ(out[2], 0xbc57ac4cu);
  EXPECT_EQ(out[3], 0x9b00dbd8u);
}

TEST(Random, stream_layout_puts_seed_in_key_and_image_in_counter) {
  const r123::Philox4x32 philox;
  const RandomStream s{0x0000000200000001ull, Stream::kLumps, 1, 7};
  const auto expected = philox({{5, 0, 7, (2u << 8) | 1u}}, {{1, 2}});
  const auto got = s.Block(5);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(got[i], expected[i]);
}

TEST(Random, batched_words_equal_single_blocks) {
  const RandomStream s{123456789, Stream::kBackgroundVoxels, 1, 42};
  for (uint64_t first : {0ull, 3ull, (1ull << 32) - 5}) {
    for (size_t count : {1u, 15u, 16u, 17u, 47u, 48u, 100u, 130u}) {
      std::vector<uint32_t> words(4 * count);
      s.Words(first, count, words.data());
      for (size_t b = 0; b < count; ++b) {
        const auto block = s.Block(first + b);
        for (int w = 0; w < 4; ++w) ASSERT_EQ(words[4 * b + w], block[w]) << first << " " << b;
      }
    }
  }
}

TEST(Random, philox_blocks_in_simd_lanes_are_random123_s_on_every_instruction_set) {
  // Every count up to past four vectors of the widest target (the groups of four, two and one
  // vectors and the partial last one), counters near the 2^32 carry, on every instruction set.
  const r123::Philox4x32 philox;
  std::mt19937_64 rng(11);
  std::vector<uint32_t> lo(70), hi(70);
  for (size_t l = 0; l < lo.size(); ++l) {
    const uint64_t block = l % 3 == 0 ? (1ull << 32) - 1 - l : rng();
    lo[l] = static_cast<uint32_t>(block);
    hi[l] = static_cast<uint32_t>(block >> 32);
  }
  const uint32_t c2 = 12345, c3 = (4u << 8) | 1u, k0 = 0x89abcdefu, k1 = 0x01234567u;
  const int64_t supported = hwy::SupportedTargets();
  int tried = 0;
  for (int64_t target = 1; target != 0 && target <= supported; target <<= 1) {
    if ((supported & target) == 0) continue;
    hwy::SetSupportedTargetsForTest(target);
    for (size_t n = 0; n <= lo.size(); ++n) {
      std::vector<uint32_t> got(4 * n + 4, 0xdeadbeefu);
      PhiloxBlocks(lo.data(), hi.data(), n, c2, c3, k0, k1, got.data());
      for (size_t l = 0; l < n; ++l) {
        const auto expected = philox({{lo[l], hi[l], c2, c3}}, {{k0, k1}});
        for (int w = 0; w < 4; ++w)
          ASSERT_EQ(got[4 * l + w], expected[w]) << hwy::TargetName(target) << " n " << n;
      }
      for (size_t w = 4 * n; w < got.size(); ++w) ASSERT_EQ(got[w], 0xdeadbeefu);
    }
    ++tried;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(tried, 2);
}

TEST(Random, the_words_of_several_runs_are_each_run_s_words) {
  // Runs of every length up to 69 blocks (past four vectors of the widest target), empty runs
  // among them, together past the 256 blocks of a chunk, out of order and near a 2^32 carry:
  // the words Words gives each run, one run after another.
  const RandomStream s{987654321, Stream::kImagingNoise, 0, 9};
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const size_t runs = rng() % 40;
    std::vector<uint64_t> first(runs), count(runs);
    std::vector<uint32_t> expected;
    for (size_t r = 0; r < runs; ++r) {
      first[r] = rng() % 3 == 0 ? (1ull << 32) - 1 - rng() % 20 : rng() % 100000;
      count[r] = rng() % 5 == 0 ? 0 : rng() % 70;
      std::vector<uint32_t> words(4 * count[r]);
      s.Words(first[r], count[r], words.data());
      expected.insert(expected.end(), words.begin(), words.end());
    }
    std::vector<uint32_t> got(expected.size() + 4, 0xdeadbeefu);
    s.WordsOfRuns(first.data(), count.data(), runs, got.data());
    ASSERT_TRUE(std::equal(expected.begin(), expected.end(), got.begin())) << trial;
    for (size_t w = expected.size(); w < got.size(); ++w) ASSERT_EQ(got[w], 0xdeadbeefu);
  }
}

TEST(Random, uniforms_from_word_pairs_are_uniform_from_words_bit_for_bit) {
  // Random words, and the extremes: 0, the largest 52-bit integer, and each bit alone.
  const RandomStream s{5, Stream::kImagingNoise, 0, 1};
  std::vector<uint32_t> words(2 * 4000);
  s.Words(0, words.size() / 4, words.data());
  for (uint32_t hi : {0u, 1u, 0x80000000u, 0xffffffffu})
    for (uint32_t lo : {0u, 0xfffu, 0x1000u, 0x80000000u, 0xffffffffu})
      words.push_back(hi), words.push_back(lo);
  for (int b = 0; b < 32; ++b) words.push_back(1u << b), words.push_back(1u << b);
  const size_t n = words.size() / 2;
  std::vector<double> got(n + 1, -1.0);
  UniformsFromWordPairs(words.data(), n, got.data());
  for (size_t i = 0; i < n; ++i)
    ASSERT_EQ(got[i], UniformFromWords(words[2 * i], words[2 * i + 1])) << i;
  EXPECT_EQ(got[n], -1.0);
}

TEST(Random, different_images_hypotheses_streams_and_seeds_differ) {
  const RandomStream base{1, Stream::kBackgroundVoxels, 0, 0};
  RandomStream other_image = base, other_hypothesis = base, other_stream = base, other_seed = base;
  other_image.image_index = 1;
  other_hypothesis.hypothesis = 1;
  other_stream.stream = Stream::kImagingNoise;
  other_seed.seed = 2;
  for (const RandomStream& s : {other_image, other_hypothesis, other_stream, other_seed})
    EXPECT_NE(s.Block(0), base.Block(0));
}

TEST(Random, uniforms_lie_strictly_inside_the_unit_interval) {
  EXPECT_GT(UniformFromWord(0), 0.0);
  EXPECT_LT(UniformFromWord(0xffffffffu), 1.0);
  EXPECT_GT(UniformFromWords(0, 0), 0.0);
  EXPECT_LT(UniformFromWords(0xffffffffu, 0xffffffffu), 1.0);
}

TEST(Random, normal_draws_have_unit_moments) {
  // n = 200000: the standard error of the mean is 0.0022 and of the variance 0.0032; the bounds
  // are five of them.
  CounterRng rng(RandomStream{9, Stream::kImagingNoise, 0, 3});
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = rng.Normal();
    sum += z;
    sum2 += z * z;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5 * std::sqrt(1.0 / n));
  EXPECT_NEAR(var, 1.0, 5 * std::sqrt(2.0 / n));
}

TEST(Random, poisson_counts_have_mean_and_variance_equal_to_the_rate) {
  for (double rate : {0.5, 7.0, 300.0, 2000.0}) {
    CounterRng rng(RandomStream{3, Stream::kLumps, 0, 0});
    const int n = 4000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
      const double k = static_cast<double>(rng.Poisson(rate));
      sum += k;
      sum2 += k * k;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    // Standard errors: sqrt(rate/n) for the mean, about rate sqrt(2/n) for the variance.
    EXPECT_NEAR(mean, rate, 5 * std::sqrt(rate / n)) << rate;
    EXPECT_NEAR(var, rate, 5 * rate * std::sqrt(2.0 / n) + 5 * std::sqrt(rate / n)) << rate;
  }
}

TEST(Random, poisson_of_zero_rate_is_zero) {
  CounterRng rng(RandomStream{3, Stream::kLumps, 0, 0});
  EXPECT_EQ(rng.Poisson(0.0), 0u);
}

}  // namespace
}  // namespace stereobs
