// How many images a study needs: the training error of a trained linear template, and the
// widths of the intervals the study reports, as functions of the image counts.
//
// - Training error (Raudys & Pikelis, IEEE PAMI 2, 1980; Fukunaga & Hayes, IEEE PAMI 11,
//   1989): a Hotelling-rule template w = S^-1 ds trained on n0 and n1 images of p dimensions
//   has, on new images, an SNR below the ideal SNR d by the factor
//       rho = sqrt((1 - p / nu) / (1 + (1/n0 + 1/n1) p / d^2)),   nu = n0 + n1 - 2:
//   the first factor from the covariance's Wishart estimate, the second from the mean
//   difference's noise. Checked by simulation in planning_test.cpp.
// - The ideal SNR's exact interval (stats/snr.h) at the D^2 expected for n0, n1 images.
// - The held-out SNR's large-sample interval, and the AUC's: the exact variance of the
//   Mann-Whitney AUC (which DeLong's estimates) for a binormal statistic of that AUC.
#pragma once

#include <cstdint>
#include <functional>

namespace stereobs::stats {

// rho above; 0 when nu <= p.
double HeldOutSnrRatio(int64_t p, int64_t n0, int64_t n1, double ideal_snr);

// The smallest count n in [lo, hi] for which ok(n) holds, ok monotone (false then true); hi
// when none does.
int64_t SmallestCount(int64_t lo, int64_t hi, const std::function<bool(int64_t)>& ok);

// The training images per class (n0 = n1) at which rho reaches `ratio`.
int64_t TrainingImagesForRatio(int64_t p, double ideal_snr, double ratio);

// Half-widths of the intervals at the given image counts (per class).
double IdealSnrHalfWidth(double ideal_snr, int64_t p, int64_t train_per_class, double confidence);
double HeldOutSnrHalfWidth(double held_out_snr, int64_t test_per_class, double confidence);
// The variance of the Mann-Whitney AUC of a binormal statistic (equal variances) of AUC `auc`.
double AucVariance(double auc, int64_t n0, int64_t n1);
double AucHalfWidth(double auc, int64_t test_per_class, double confidence);

}  // namespace stereobs::stats
