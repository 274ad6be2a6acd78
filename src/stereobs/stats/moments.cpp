#include "stereobs/stats/moments.h"

#include <algorithm>

#include "stereobs/core/check.h"
#include "stereobs/core/parallel.h"

namespace stereobs::stats {

ClassMoments::ClassMoments(Eigen::Index dimension)
    : mean_(Eigen::VectorXd::Zero(dimension)),
      scatter_(Eigen::MatrixXd::Zero(dimension, dimension)) {}

Eigen::VectorXd ClassMoments::Step(const Eigen::VectorXd& x) {
  STEREOBS_CHECK_EQ(x.size(), mean_.size());
  ++count_;
  const Eigen::VectorXd delta = x - mean_;
  mean_ += delta / static_cast<double>(count_);
  return delta;
}

void ClassMoments::Add(const Eigen::VectorXd& x) {
  const Eigen::VectorXd delta = Step(x);
  // Welford: S += (x - old mean)(x - new mean)^T = (1 - 1/n) delta delta^T.
  scatter_.noalias() += (1.0 - 1.0 / static_cast<double>(count_)) * delta * delta.transpose();
}

void ClassMoments::AddInParallel(const Eigen::VectorXd& x) {
  const Eigen::VectorXd delta = Step(x);
  // Add's outer product element by element: column j gains delta_j (c delta), c delta
  // evaluated once, as Eigen evaluates it.
  const Eigen::VectorXd scaled = (1.0 - 1.0 / static_cast<double>(count_)) * delta;
  constexpr Eigen::Index kColumns = 64;
  const Eigen::Index n = delta.size();
  ParallelFor(0, (n + kColumns - 1) / kColumns, [&](int64_t b) {
    const Eigen::Index end = std::min(n, (static_cast<Eigen::Index>(b) + 1) * kColumns);
    for (Eigen::Index j = static_cast<Eigen::Index>(b) * kColumns; j < end; ++j)
      scatter_.col(j) += delta(j) * scaled;
  });
}

void ClassMoments::Merge(const ClassMoments& o) {
  if (o.count_ == 0) return;
  if (count_ == 0) {
    *this = o;
    return;
  }
  STEREOBS_CHECK_EQ(o.dimension(), dimension());
  const double n1 = static_cast<double>(count_), n2 = static_cast<double>(o.count_), n = n1 + n2;
  const Eigen::VectorXd delta = o.mean_ - mean_;
  mean_ += delta * (n2 / n);
  scatter_ += o.scatter_ + (n1 * n2 / n) * delta * delta.transpose();
  count_ += o.count_;
}

Eigen::MatrixXd ClassMoments::Covariance() const {
  STEREOBS_CHECK_GT(count_, 1);
  return scatter_ / static_cast<double>(count_ - 1);
}

void ClassMoments::Write(ByteWriter& w) const {
  w.Put<int64_t>(count_);
  w.PutVector(mean_);
  w.PutMatrix(scatter_);
}

void ClassMoments::Read(ByteReader& r) {
  count_ = r.Get<int64_t>();
  if (!r.GetVectorInto(mean_) || !r.GetMatrixInto(scatter_))
    r.Fail("moments of another dimension than " + std::to_string(mean_.size()));
  if (count_ < 0) r.Fail("a negative count");
}

Eigen::MatrixXd PooledCovariance(const ClassMoments& a, const ClassMoments& b) {
  STEREOBS_CHECK_EQ(a.dimension(), b.dimension());
  STEREOBS_CHECK_GT(a.count() + b.count(), 2);
  return (a.scatter() + b.scatter()) / static_cast<double>(a.count() + b.count() - 2);
}

}  // namespace stereobs::stats
