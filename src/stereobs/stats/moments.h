// Mergeable sufficient statistics of one class of observer inputs: count, mean and scatter
// matrix sum (x - mean)(x - mean)^T, accumulated in double precision by Welford's update and
// merged by Chan et al.'s formula, so that threads and processes can reduce in any order to
// the same answer up to rounding.
//
//   ClassMoments m(p);
//   m.Add(x);                 // x: an Eigen::VectorXd of length p
//   m.Merge(other);           // as if other's samples had been added here
//   Eigen::MatrixXd K = m.Covariance();
#pragma once

#include <Eigen/Dense>
#include <cstdint>

#include "stereobs/core/bytes.h"

namespace stereobs::stats {

class ClassMoments {
 public:
  explicit ClassMoments(Eigen::Index dimension = 0);

  void Add(const Eigen::VectorXd& x);
  // Add with the scatter's columns split over the threads: the same bits, for a large
  // dimension added outside a parallel loop (the estimation task's fold).
  void AddInParallel(const Eigen::VectorXd& x);
  void Merge(const ClassMoments& other);

  int64_t count() const { return count_; }
  Eigen::Index dimension() const { return mean_.size(); }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::MatrixXd& scatter() const { return scatter_; }
  // Scatter / (count - 1).
  Eigen::MatrixXd Covariance() const;

  // Exactly these moments as bytes, and back into these moments' storage: Read is an Error
  // when the dimension read is not this one or the count is negative.
  void Write(ByteWriter& w) const;
  void Read(ByteReader& r);

 private:
  // Add's and AddInParallel's count and mean: x less the mean before it.
  Eigen::VectorXd Step(const Eigen::VectorXd& x);

  int64_t count_ = 0;
  Eigen::VectorXd mean_;
  Eigen::MatrixXd scatter_;
};

// The pooled covariance of two classes: (S_0 + S_1) / (n_0 + n_1 - 2).
Eigen::MatrixXd PooledCovariance(const ClassMoments& a, const ClassMoments& b);

}  // namespace stereobs::stats
