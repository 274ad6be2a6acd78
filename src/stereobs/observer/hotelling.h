// The Hotelling observer (eq 9): the ideal linear observer for two classes with a common
// covariance. Its template is w = K^-1 ds, with ds the class-mean difference and K the pooled
// covariance; its test statistic is t = w^T x; its detectability SNR^2 = ds^T K^-1 ds.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "stereobs/stats/moments.h"

namespace stereobs::observer {

struct HotellingTemplate {
  Eigen::VectorXd w;  // K^-1 ds
  Eigen::VectorXd mean_difference;
  double d2 = 0;  // ds^T K^-1 ds, the plug-in SNR^2
};

// Trains on the two classes' moments. internal_noise > 0 adds that fraction of each input's
// variance as independent noise (K + diag(internal_noise diag K)), the anthropomorphic observer.
// Errors (naming the observer) when there are too few images for the dimension, when the
// inputs hold NaN or infinity, and when the covariance is singular (an input of zero variance,
// or fewer images than dimensions).
HotellingTemplate TrainHotelling(const stats::ClassMoments& absent,
                                 const stats::ClassMoments& present, const std::string& name,
                                 double internal_noise = 0);

}  // namespace stereobs::observer
