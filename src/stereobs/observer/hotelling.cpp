#include "stereobs/observer/hotelling.h"

#include <algorithm>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/stats/snr.h"

namespace stereobs::observer {

namespace {

void CheckInputs(const stats::ClassMoments& absent, const stats::ClassMoments& present,
                 const std::string& name, int64_t needed, Eigen::Index p) {
  STEREOBS_CHECK_EQ(present.dimension(), absent.dimension());
  const int64_t n = absent.count() + present.count();
  if (n < needed || absent.count() < 2 || present.count() < 2)
    throw Error("observer '" + name + "': " + std::to_string(p) + " dimensions need at least " +
                std::to_string(needed) + " training images (" + std::to_string(needed / 2) +
                " per class), it has " + std::to_string(n) +
                "; raise study.images_per_class or shrink observer.roi_size");
  if (!absent.mean().allFinite() || !present.mean().allFinite() || !absent.scatter().allFinite() ||
      !present.scatter().allFinite())
    throw Error("observer '" + name + "': its inputs contain NaN or infinite values");
}

// K^-1 ds by LDLT; an Error naming the observer when K has no inverse.
Eigen::VectorXd Solve(const Eigen::MatrixXd& k, const Eigen::VectorXd& ds, const std::string& name,
                      const char* what) {
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(k);
  // A covariance with an input of (nearly) zero variance, or rank below p, has no inverse.
  const double scale = k.diagonal().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || scale == 0 ||
      ldlt.vectorD().minCoeff() <= 1e-12 * scale)
    throw Error("observer '" + name + "': the covariance of its " + std::to_string(k.rows()) + " " +
                what +
                " is singular (an input with zero variance, or linearly dependent "
                "inputs); no Hotelling template exists. Add noise, or use fewer inputs");
  return ldlt.solve(ds);
}

}  // namespace

HotellingTemplate TrainHotelling(const stats::ClassMoments& absent,
                                 const stats::ClassMoments& present, const std::string& name,
                                 double internal_noise) {
  const Eigen::Index p = absent.dimension();
  CheckInputs(absent, present, name, stats::MinimumTrainingImages(p), p);
  Eigen::MatrixXd k = stats::PooledCovariance(absent, present);
  if (internal_noise > 0) k.diagonal() *= 1 + internal_noise;
  HotellingTemplate t;
  t.mean_difference = present.mean() - absent.mean();
  t.w = Solve(k, t.mean_difference, name, "inputs");
  t.d2 = t.mean_difference.dot(t.w);
  return t;
}

HotellingTemplate TrainMatched(const stats::ClassMoments& absent,
                               const stats::ClassMoments& present, const std::string& name,
                               const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& filter,
                               double internal_noise) {
  CheckInputs(absent, present, name, 4, absent.dimension());
  const Eigen::MatrixXd k = stats::PooledCovariance(absent, present);
  HotellingTemplate t;
  t.mean_difference = present.mean() - absent.mean();
  t.w = filter(t.mean_difference);
  const double signal = t.w.dot(t.mean_difference);
  const double variance = t.w.dot(k * t.w) + internal_noise * t.w.cwiseAbs2().dot(k.diagonal());
  if (!(variance > 0))
    throw Error("observer '" + name +
                "': its statistic has no variance on the training images (a noiseless "
                "background, or no signal through the template)");
  t.d2 = signal * signal / variance;
  return t;
}

HotellingTemplate TrainTwoStage(const stats::ClassMoments& absent,
                                const stats::ClassMoments& present, const std::string& name,
                                int64_t slices, bool shared, double internal_noise) {
  const Eigen::Index p = absent.dimension();
  STEREOBS_CHECK(slices > 0 && p % slices == 0);
  const Eigen::Index j = p / slices;
  CheckInputs(absent, present, name,
              stats::MinimumTrainingImages(std::max<Eigen::Index>(j, slices)),
              std::max<Eigen::Index>(j, slices));
  Eigen::MatrixXd k = stats::PooledCovariance(absent, present);
  if (internal_noise > 0) k.diagonal() *= 1 + internal_noise;
  const Eigen::VectorXd ds = present.mean() - absent.mean();
  // W: block s holds slice s's template in rows s j .. (s + 1) j - 1 of column s.
  Eigen::MatrixXd w_slices = Eigen::MatrixXd::Zero(p, slices);
  const int64_t centre = slices / 2;
  const Eigen::VectorXd shared_w =
      Solve(k.block(centre * j, centre * j, j, j), ds.segment(centre * j, j), name,
            "central slice's channels");
  for (int64_t s = 0; s < slices; ++s)
    w_slices.block(s * j, s, j, 1) =
        shared ? shared_w
               : Solve(k.block(s * j, s * j, j, j), ds.segment(s * j, j), name, "slice's channels");
  const Eigen::VectorXd dt = w_slices.transpose() * ds;
  const Eigen::MatrixXd kt = w_slices.transpose() * k * w_slices;
  const Eigen::VectorXd a = Solve(kt, dt, name, "slice statistics");
  HotellingTemplate t;
  t.mean_difference = ds;
  t.w = w_slices * a;
  t.d2 = dt.dot(a);
  return t;
}

}  // namespace stereobs::observer
