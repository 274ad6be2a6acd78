// Differences between figures of merit, for the question users bring: does this setting, or
// this observer, change detectability?
//
// Two sets of test statistics on the same test images (the same image indices, in the same
// order) are paired: their AUCs and SNRs are correlated, often strongly (sweep points share
// their random streams), and a paired interval for the difference is far narrower than two
// separate intervals. Unpaired sets get independent-sample intervals.
//
// - AUC: the difference of the Mann-Whitney AUCs with DeLong's variance, for correlated ROC
//   curves when paired (DeLong, DeLong & Clarke-Pearson, Biometrics 44, 1988: the covariance
//   of the two AUCs from the placement values of each case), normal interval and p-value.
// - SNR of the test statistics (the held-out SNR): a bootstrap over image indices, stratified
//   by class, that resamples the same indices for both sets when paired; percentile interval,
//   and a two-sided p-value from the share of resampled differences beyond zero.
// - Ratios of SNRs (the stereo gain SNR_stereo / SNR_left, the efficiency
//   (SNR / SNR_volume)^2): the same paired bootstrap.
// - Holm's step-down correction of a family of p-values (Holm, Scand. J. Stat. 6, 1979).
//
//   const TestStatistics a{&present_a, &absent_a}, b{&present_b, &absent_b};
//   Difference d = AucDifference(a, b, /*paired=*/true, 0.95);
#pragma once

#include <cstdint>
#include <vector>

namespace stereobs::stats {

// One observer's test statistics, by class.
struct TestStatistics {
  const std::vector<double>* present = nullptr;
  const std::vector<double>* absent = nullptr;
};

// An estimate of a - b (or of a ratio) with its interval.
struct Difference {
  double estimate = 0;
  double standard_error = 0;
  double ci_low = 0, ci_high = 0;
  double p_value = 1;  // two-sided, for "no difference" (a ratio: for a ratio of 1)
  double confidence = 0.95;
  bool paired = true;
};

// DeLong's placement values: V10[i] = P(present i beats an absent case), V01[j] = P(a present
// case beats absent j), ties 1/2; their means are the AUC. O(n log n) by midranks.
struct Placements {
  std::vector<double> v10, v01;
  double auc = 0;
};
Placements ComputePlacements(const std::vector<double>& present, const std::vector<double>& absent);

// AUC_a - AUC_b. Paired needs the same numbers of present and absent cases in a and b.
Difference AucDifference(const TestStatistics& a, const TestStatistics& b, bool paired,
                         double confidence);

// The bootstrap's resamples of case indices, by class: reproducible from `seed` (counter-based
// streams), the same for any thread count and any order of comparisons.
struct Resamples {
  std::vector<std::vector<uint32_t>> present, absent;  // [resample][case]
};
Resamples DrawResamples(int64_t n_present, int64_t n_absent, int resamples, uint64_t seed);

// StatisticSnr of `s` on each resample: the bootstrap distribution of its held-out SNR. With
// the same resamples for two sets of statistics the two distributions are paired.
std::vector<double> BootstrapSnr(const TestStatistics& s, const Resamples& resamples);

// An estimate with the percentile interval of its bootstrap values and the two-sided p-value
// of `null`, 2 min(P(v <= null), P(v >= null)), at least 1 / (number of values).
Difference FromBootstrap(double estimate, std::vector<double> values, double null,
                         double confidence, bool paired);

// SNR_a - SNR_b of the test statistics (StatisticSnr). Paired uses the same resamples for both;
// unpaired draws b's from seed + 1.
Difference SnrDifference(const TestStatistics& a, const TestStatistics& b, bool paired,
                         double confidence, uint64_t seed, int resamples = 2000);

// (SNR_a / SNR_b)^power on the same images (power 1: a gain; 2: an efficiency), percentile
// interval; p_value tests a ratio of 1.
Difference SnrRatio(const TestStatistics& a, const TestStatistics& b, int power, double confidence,
                    uint64_t seed, int resamples = 2000);

// The held-out SNR (StatisticSnr) with a normal interval from the large-sample variance of a
// standardized mean difference, (n1 + n0) / (n1 n0) + SNR^2 / (2 (n1 + n0)) (Hedges & Olkin,
// Statistical Methods for Meta-Analysis, 1985, eq. 5.14).
Difference HeldOutSnr(const TestStatistics& a, double confidence);
// Its standard error for a statistic of SNR `snr` on n1 present and n0 absent images.
double HeldOutSnrStandardError(double snr, double n1, double n0);

// Holm-adjusted p-values, in the order given: the k-th smallest p becomes
// max over j <= k of min(1, (m - j + 1) p_(j)).
std::vector<double> HolmAdjusted(const std::vector<double>& p);

}  // namespace stereobs::stats
