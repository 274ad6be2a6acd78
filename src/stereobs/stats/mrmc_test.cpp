#include "stereobs/stats/mrmc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "stereobs/core/random.h"
#include "stereobs/core/test_support.h"

namespace stereobs::stats {
namespace {

using stereobs::testing::ErrorOf;

const std::string kVanDyke = std::string(STEREOBS_TEST_DATA) + "/VanDyke";

// Van Dyke et al. (1993), 5 readers, 2 modalities, 69 + 45 cases: the published
// Obuchowski-Rockette results with Hillis's df and jackknife covariances (OR-DBM MRMC's own
// example; tests/data/README.md).
TEST(Mrmc, van_dyke_matches_the_published_obuchowski_rockette_analysis) {
  for (const char* file : {".csv", ".imrmc"}) {
    const MrmcAnalysis a = AnalyzeMrmc(ReadReadings(kVanDyke + file), 0.95);
    EXPECT_EQ(a.absent, 69);
    EXPECT_EQ(a.present, 45);
    ASSERT_EQ(a.modality.size(), 2u);
    EXPECT_NEAR(a.modality[0].auc, 0.89703704, 1e-8) << file;
    EXPECT_NEAR(a.modality[1].auc, 0.94083736, 1e-8) << file;
    ASSERT_EQ(a.random.differences.size(), 1u);
    const MrmcDifference& d = a.random.differences[0];
    EXPECT_NEAR(d.estimate, -0.04380032, 1e-8);
    EXPECT_NEAR(a.random.statistic, 4.46, 0.005);
    EXPECT_NEAR(a.random.df2, 15.26, 0.005);
    EXPECT_NEAR(a.random.p_value, 0.0517, 0.00005);
    EXPECT_NEAR(d.ci_low, -0.08796, 0.000005);
    EXPECT_NEAR(d.ci_high, 0.00036, 0.000005);
    EXPECT_NEAR(a.fixed.statistic, 5.48, 0.005);
    EXPECT_NEAR(a.fixed.p_value, 0.0193, 0.00005);
    // The F test of two modalities is the t test of their difference.
    EXPECT_NEAR(d.p_value, a.random.p_value, 1e-12);
  }
}

// Simulated readers of a binormal task with a known AUC and no reader or modality effect: the
// random-reader test holds its size (about 5 % of studies reject at 95 %), and the modality
// interval covers the true AUC about 95 % of the time.
TEST(Mrmc, test_size_and_coverage_hold_for_readers_with_no_difference) {
  const int studies = 400, readers = 4, n0 = 40, n1 = 40;
  // A reading is the case's value c (N(0, 1), plus d when present) plus the reading's own N(0, 1)
  // noise: present minus absent is N(d, 4), and each reader's expected AUC is Phi(d / 2).
  const double d = 1.5, truth = 0.77337264762313174;  // Phi(0.75)
  int rejected = 0, covered = 0;
  for (int s = 0; s < studies; ++s) {
    Readings r;
    r.modalities = {"a", "b"};
    for (int j = 0; j < readers; ++j) r.readers.push_back(std::to_string(j));
    for (int k = 0; k < n0 + n1; ++k) {
      r.cases.push_back(std::to_string(k));
      r.truth.push_back(k >= n0 ? 1 : 0);
    }
    r.rating.assign(2, std::vector<std::vector<double>>(readers, std::vector<double>(n0 + n1)));
    const RandomStream stream{static_cast<uint64_t>(s + 1), Stream::kInternalNoise, 7, 0};
    uint64_t draw = 0;
    for (int k = 0; k < n0 + n1; ++k) {
      // A case's own difficulty, shared by every reader and modality, and each reading's noise.
      const double c = stream.NormalAt(draw++) + (k >= n0 ? d : 0);
      for (int m = 0; m < 2; ++m)
        for (int j = 0; j < readers; ++j) r.rating[m][j][k] = c + stream.NormalAt(draw++);
    }
    const MrmcAnalysis a = AnalyzeMrmc(r, 0.95);
    rejected += a.random.p_value < 0.05;
    covered += a.modality[0].ci_low <= truth && truth <= a.modality[0].ci_high;
  }
  // Binomial(400, 0.05) lies within [6, 36] with probability above 0.999; Binomial(400, 0.95)
  // within [360, 394].
  std::printf("rejected %d, covered %d of %d\n", rejected, covered, studies);
  EXPECT_GE(rejected, 6);
  EXPECT_LE(rejected, 36);
  EXPECT_GE(covered, 360);
  EXPECT_LE(covered, 394);
}

// Written as CSV and as iMRMC and read back, the readings are the same, and so is the analysis.
TEST(Mrmc, readings_written_in_either_layout_read_back_the_same) {
  const Readings r = ReadReadings(kVanDyke + ".csv");
  for (const std::string& text : {ReadingsCsv(r), ReadingsImrmc(r, "Van Dyke, again")}) {
    const Readings back = ParseReadings(text, "the written readings");
    EXPECT_EQ(back.readers, r.readers);
    EXPECT_EQ(back.modalities, r.modalities);
    EXPECT_EQ(back.cases, r.cases);
    EXPECT_EQ(back.truth, r.truth);
    EXPECT_EQ(back.rating, r.rating);
    EXPECT_EQ(AnalyzeMrmc(back, 0.95).random.p_value, AnalyzeMrmc(r, 0.95).random.p_value);
  }
}

TEST(Mrmc, incomplete_or_repeated_readings_are_errors_naming_the_line) {
  EXPECT_NE(ErrorOf([] {
              ParseReadings("reader,modality,case,truth,rating\n0,0,1,0,1\n0,0,1,0,2\n", "x");
            }).find("line 3: reader '0' rated case '1' in modality '0' twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseReadings("reader,modality,case,truth,rating\n0,0,1,0,1\n0,0,2,1,2\n1,0,1,0,1\n",
                            "x");
            }).find("reader '1' has no rating of case '2'"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseReadings("reader,modality,case,truth,rating\n0,0,1,0,high\n", "x");
            }).find("line 2: 'high' is not a finite number"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseReadings("hello\n", "x"); }).find("neither a CSV"),
            std::string::npos);
}

}  // namespace
}  // namespace stereobs::stats
