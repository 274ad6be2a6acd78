// The Hotelling observer (eq 9): the ideal linear observer for two classes with a common
// covariance. Its template is w = K^-1 ds, with ds the class-mean difference and K the pooled
// covariance; its test statistic is t = w^T x; its detectability SNR^2 = ds^T K^-1 ds.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <string>

#include "stereobs/stats/moments.h"

namespace stereobs::observer {

struct HotellingTemplate {
  Eigen::VectorXd w;  // K^-1 ds (or another rule's template)
  Eigen::VectorXd mean_difference;
  double d2 = 0;  // ds^T K^-1 ds, the plug-in SNR^2 (another rule's: (w^T ds)^2 / w^T K w)
};

// Trains on the two classes' moments. internal_noise > 0 adds that fraction of each input's
// variance as independent noise (K + diag(internal_noise diag K)), the anthropomorphic observer.
// Errors (naming the observer) when there are too few images for the dimension, when the
// inputs hold NaN or infinity, and when the covariance is singular (an input of zero variance,
// or fewer images than dimensions).
HotellingTemplate TrainHotelling(const stats::ClassMoments& absent,
                                 const stats::ClassMoments& present, const std::string& name,
                                 double internal_noise = 0);

// A template that does not prewhiten: w = filter(ds), the non-prewhitening matched filter with
// the identity, NPWE with filter(ds) = E^T E ds. d2 is its plug-in SNR^2 on the training
// moments, (w^T ds)^2 / (w^T K w + internal noise), the internal noise as TrainHotelling's.
// Errors as TrainHotelling's, without the dimension's limit: nothing is inverted.
HotellingTemplate TrainMatched(const stats::ClassMoments& absent,
                               const stats::ClassMoments& present, const std::string& name,
                               const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& filter,
                               double internal_noise = 0);

// The two-stage multi-slice CHO (Platisa et al. 2011): the features are `slices` blocks of
// equal size (one slice's channel outputs each). Stage one: a Hotelling template per block on
// that block's moments (`shared`: the central block's, slices / 2, for every block); stage two:
// a Hotelling observer on the vector of block statistics, whose moments follow from the
// features' (W^T ds, W^T K W with W the block templates). w is the whole on the features.
HotellingTemplate TrainTwoStage(const stats::ClassMoments& absent,
                                const stats::ClassMoments& present, const std::string& name,
                                int64_t slices, bool shared, double internal_noise = 0);

}  // namespace stereobs::observer
