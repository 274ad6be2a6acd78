#include "stereobs/observer/hotelling.h"

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/stats/snr.h"

namespace stereobs::observer {

HotellingTemplate TrainHotelling(const stats::ClassMoments& absent,
                                 const stats::ClassMoments& present, const std::string& name,
                                 double internal_noise) {
  const Eigen::Index p = absent.dimension();
  STEREOBS_CHECK_EQ(present.dimension(), p);
  const int64_t n = absent.count() + present.count();
  const int64_t needed = stats::MinimumTrainingImages(p);
  if (n < needed || absent.count() < 2 || present.count() < 2)
    throw Error("observer '" + name + "': " + std::to_string(p) + " dimensions need at least " +
                std::to_string(needed) + " training images (" + std::to_string(needed / 2) +
                " per class), it has " + std::to_string(n) +
                "; raise study.images_per_class or shrink observer.roi_size");
  if (!absent.mean().allFinite() || !present.mean().allFinite() || !absent.scatter().allFinite() ||
      !present.scatter().allFinite())
    throw Error("observer '" + name + "': its inputs contain NaN or infinite values");
  Eigen::MatrixXd k = stats::PooledCovariance(absent, present);
  if (internal_noise > 0) k.diagonal() *= 1 + internal_noise;
  HotellingTemplate t;
  t.mean_difference = present.mean() - absent.mean();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(k);
  // A covariance with an input of (nearly) zero variance, or rank below p, has no inverse.
  const double scale = k.diagonal().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || scale == 0 ||
      ldlt.vectorD().minCoeff() <= 1e-12 * scale)
    throw Error("observer '" + name + "': the covariance of its " + std::to_string(p) +
                " inputs is singular (an input with zero variance, or linearly dependent "
                "inputs); no Hotelling template exists. Add noise, or use fewer inputs");
  t.w = ldlt.solve(t.mean_difference);
  t.d2 = t.mean_difference.dot(t.w);
  return t;
}

}  // namespace stereobs::observer
