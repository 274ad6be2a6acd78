// Figures of merit of a linear observer and their uncertainty.
//
// Hotelling SNR estimates (Wunderlich, Noo, Gallas & Heilbrun, IEEE TMI 2015): with n1 and n2
// training images and p dimensions, the plug-in D^2 = ds^T S^-1 ds is biased upward; the
// corrected ((n - p - 3) / (n - 2)) D^2 - p (1/n1 + 1/n2) is unbiased for SNR^2 (n = n1 + n2);
// and (n1 n2 / n) (n - p - 1) / (p (n - 2)) D^2 follows a noncentral F(p, n - p - 1) with
// noncentrality (n1 n2 / n) SNR^2, which gives an exact confidence interval for SNR.
#pragma once

#include <cstdint>
#include <vector>

namespace stereobs::stats {

struct SnrEstimate {
  double d2 = 0;   // plug-in D^2
  double snr = 0;  // sqrt(D^2)
  double snr2_corrected = 0;
  double snr_corrected = 0;        // sqrt(max(0, corrected SNR^2))
  double ci_low = 0, ci_high = 0;  // exact interval for SNR
  double confidence = 0.95;
};

// The estimates from D^2; needs n1 + n2 > p + 3.
SnrEstimate EstimateHotellingSnr(double d2, int64_t n1, int64_t n2, int64_t p,
                                 double confidence = 0.95);

// The minimum total number of training images for p dimensions (n - p - 3 > 0 with a margin:
// 2 (p + 4)).
int64_t MinimumTrainingImages(int64_t p);

// Area under the ROC curve from two samples of a test statistic (Mann-Whitney, ties count 1/2),
// with DeLong's variance and a normal confidence interval clipped to [0, 1].
struct AucEstimate {
  double auc = 0;
  double variance = 0;
  double ci_low = 0, ci_high = 0;
  double confidence = 0.95;
};
AucEstimate EstimateAuc(const std::vector<double>& present, const std::vector<double>& absent,
                        double confidence = 0.95);

// The SNR of a test statistic, (mean1 - mean0) / sqrt((var1 + var0) / 2).
double StatisticSnr(const std::vector<double>& present, const std::vector<double>& absent);

// AUC = Phi(SNR / sqrt 2): what a Gaussian test statistic of that SNR gives.
double AucFromSnr(double snr);

}  // namespace stereobs::stats
