#include "stereobs/stats/estimation.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"

namespace stereobs::stats {
namespace {

// K^-1 by LDLT; an Error when K has no inverse.
Eigen::LDLT<Eigen::MatrixXd> Factor(const Eigen::MatrixXd& k, const char* what) {
  Eigen::LDLT<Eigen::MatrixXd> ldlt(k);
  const double scale = k.diagonal().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || scale == 0 ||
      ldlt.vectorD().minCoeff() <= 1e-12 * scale)
    throw Error(std::string("the covariance of ") + what +
                " is singular (an input with zero variance, or linearly dependent inputs)");
  return ldlt;
}

// The information about parameter k with the others unknown: the Schur complement
// J_kk - J_kr J_rr^+ J_rk (a pseudo-inverse: a parameter the images say nothing about costs
// nothing when unknown).
double SchurInformation(const Eigen::MatrixXd& j, int k) {
  const Eigen::Index m = j.rows();
  if (m == 1) return j(0, 0);
  std::vector<Eigen::Index> rest;
  for (Eigen::Index i = 0; i < m; ++i)
    if (i != k) rest.push_back(i);
  Eigen::MatrixXd jrr(rest.size(), rest.size());
  Eigen::VectorXd jrk(rest.size());
  for (size_t a = 0; a < rest.size(); ++a) {
    jrk[static_cast<Eigen::Index>(a)] = j(rest[a], k);
    for (size_t b = 0; b < rest.size(); ++b)
      jrr(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = j(rest[a], rest[b]);
  }
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(jrr);
  cod.setThreshold(1e-12);
  return j(k, k) - jrk.dot(cod.solve(jrk));
}

}  // namespace

FisherInformation::FisherInformation(Eigen::MatrixXd plug_in, Eigen::MatrixXd corrected, int64_t nu,
                                     int64_t p, double confidence)
    : plug_in_(std::move(plug_in)),
      corrected_(std::move(corrected)),
      nu_(nu),
      p_(p),
      confidence_(confidence) {
  STEREOBS_CHECK(plug_in_.rows() == plug_in_.cols() && corrected_.rows() == plug_in_.rows());
  STEREOBS_CHECK(nu_ > p_ + 1);
}

CramerRaoBound FisherInformation::Bound(double information, double plug_in, int64_t m) const {
  CramerRaoBound b;
  b.confidence = confidence_;
  // With D known and Gaussian data, nu [Jhat^-1]_kk / [J^-1]_kk ~ chi^2(nu - p + m): the
  // (D^T S^-1 D)^-1 of a Wishart S is Wishart with nu - p + m degrees of freedom.
  const auto df = static_cast<double>(nu_ - p_ + m);
  const double scale = std::max(plug_in_.diagonal().cwiseAbs().maxCoeff(), 1e-300);
  if (plug_in > 1e-12 * scale) {
    const boost::math::chi_squared chi2(df);
    const double alpha = 1 - confidence_;
    const double v_hat = 1 / plug_in, nu = static_cast<double>(nu_);
    b.ci_low = std::sqrt(nu * v_hat / boost::math::quantile(chi2, 1 - alpha / 2));
    b.ci_high = std::sqrt(nu * v_hat / boost::math::quantile(chi2, alpha / 2));
  } else {
    b.ci_high_unbounded = true;
  }
  if (!(information > 1e-12 * scale)) {
    b.ci_high_unbounded = true;
    return b;  // no information: unbounded
  }
  b.bounded = true;
  // Unbiased for the bound when D is exact: [J_c^-1]_kk (nu - p - 1) / (nu - p + m).
  b.variance = (1 / information) * static_cast<double>(nu_ - p_ - 1) / df;
  b.std_dev = std::sqrt(b.variance);
  return b;
}

CramerRaoBound FisherInformation::Marginal(int k) const {
  // The Wishart result holds for derivatives of full rank: parameters the images say nothing
  // about do not count.
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(plug_in_);
  cod.setThreshold(1e-12);
  CramerRaoBound b = Bound(SchurInformation(corrected_, k), SchurInformation(plug_in_, k),
                           std::max<int64_t>(1, cod.rank()));
  // Unknown parameters never tighten the bound: where the two estimates cross (a nuisance that
  // costs little, and each estimate's own correction), the marginal is the bound alone.
  const CramerRaoBound alone = Alone(k);
  if (b.bounded && alone.bounded && b.variance < alone.variance) {
    b.variance = alone.variance;
    b.std_dev = alone.std_dev;
    b.ci_low = std::max(b.ci_low, alone.ci_low);
    b.ci_high = std::max(b.ci_high, alone.ci_high);
  }
  return b;
}

CramerRaoBound FisherInformation::Alone(int k) const {
  return Bound(corrected_(k, k), plug_in_(k, k), 1);
}

FisherInformation FisherFromImages(const Eigen::MatrixXd& d_mean,
                                   const std::vector<std::vector<Eigen::MatrixXd>>& d_scatter,
                                   int64_t n_derivatives, const Eigen::MatrixXd& covariance,
                                   int64_t nu, double confidence) {
  const Eigen::Index p = d_mean.rows(), m = d_mean.cols();
  STEREOBS_CHECK_EQ(covariance.rows(), p);
  if (nu <= p + 1)
    throw Error("the Fisher information of " + std::to_string(p) + " inputs needs a covariance " +
                "from more than " + std::to_string(p + 2) + " images, it has " +
                std::to_string(nu + 1));
  if (!d_mean.allFinite() || !covariance.allFinite())
    throw Error("the Fisher information's inputs contain NaN or infinite values");
  const Eigen::LDLT<Eigen::MatrixXd> k = Factor(covariance, "the images");
  const Eigen::MatrixXd kd = k.solve(d_mean);
  Eigen::MatrixXd plug_in = d_mean.transpose() * kd;
  plug_in = (plug_in + plug_in.transpose()) / 2;
  Eigen::MatrixXd noise = Eigen::MatrixXd::Zero(m, m);
  if (!d_scatter.empty()) {
    STEREOBS_CHECK(n_derivatives > 1 && static_cast<Eigen::Index>(d_scatter.size()) == m);
    const auto n = static_cast<double>(n_derivatives);
    for (Eigen::Index a = 0; a < m; ++a)
      for (Eigen::Index b = 0; b < m; ++b)
        noise(a, b) = k.solve(d_scatter[static_cast<size_t>(a)][static_cast<size_t>(b)]).trace() /
                      (n * (n - 1));
  }
  const double factor = static_cast<double>(nu - p - 1) / static_cast<double>(nu);
  const Eigen::MatrixXd corrected = factor * (plug_in - noise);
  return FisherInformation(plug_in, corrected, nu, p, confidence);
}

LinearEstimator TrainLinearEstimator(const Eigen::VectorXd& mean, const Eigen::MatrixXd& c, int m) {
  const Eigen::Index p = mean.size() - m;
  STEREOBS_CHECK(m > 0 && p > 0 && c.rows() == mean.size());
  LinearEstimator e;
  e.theta_mean = mean.head(m);
  e.g_mean = mean.tail(p);
  const Eigen::LDLT<Eigen::MatrixXd> cg = Factor(c.bottomRightCorner(p, p), "the images");
  // gain = C_tg C_g^-1, from C_g gain^T = C_gt.
  e.gain = cg.solve(c.bottomLeftCorner(p, m)).transpose();
  return e;
}

ScanningEstimator::ScanningEstimator(std::vector<double> grid,
                                     const std::vector<Eigen::VectorXd>& means,
                                     const Eigen::MatrixXd& covariance)
    : ScanningEstimator(std::move(grid), std::vector<std::vector<Eigen::VectorXd>>{means},
                        covariance) {}

ScanningEstimator::ScanningEstimator(std::vector<double> grid,
                                     const std::vector<std::vector<Eigen::VectorXd>>& rows,
                                     const Eigen::MatrixXd& covariance)
    : grid_(std::move(grid)), rows_(static_cast<Eigen::Index>(rows.size())) {
  STEREOBS_CHECK(grid_.size() >= 2 && !rows.empty());
  for (size_t j = 1; j < grid_.size(); ++j) STEREOBS_CHECK(grid_[j] > grid_[j - 1]);
  const Eigen::LDLT<Eigen::MatrixXd> k = Factor(covariance, "the images");
  const auto n = static_cast<Eigen::Index>(grid_.size());
  templates_.resize(covariance.rows(), rows_ * n);
  offsets_.resize(rows_ * n);
  for (Eigen::Index r = 0; r < rows_; ++r) {
    STEREOBS_CHECK_EQ(rows[static_cast<size_t>(r)].size(), grid_.size());
    for (Eigen::Index j = 0; j < n; ++j) {
      const Eigen::VectorXd& mu = rows[static_cast<size_t>(r)][static_cast<size_t>(j)];
      templates_.col(r * n + j) = k.solve(mu);
      offsets_[r * n + j] = -0.5 * mu.dot(templates_.col(r * n + j));
    }
  }
}

double ScanningEstimator::operator()(const Eigen::VectorXd& g) const {
  const Eigen::VectorXd all = templates_.transpose() * g + offsets_;
  Eigen::Index at = 0;
  all.maxCoeff(&at);
  const auto n = static_cast<Eigen::Index>(grid_.size());
  const Eigen::VectorXd l = all.segment((at / n) * n, n);
  const Eigen::Index best = at % n;
  if (best == 0 || best == n - 1) return grid_[static_cast<size_t>(best)];
  // The vertex of the parabola through the three points (unequal spacing allowed).
  const double x0 = grid_[static_cast<size_t>(best - 1)], x1 = grid_[static_cast<size_t>(best)],
               x2 = grid_[static_cast<size_t>(best + 1)];
  const double y0 = l[best - 1], y1 = l[best], y2 = l[best + 1];
  const double a = (x1 - x0) * (y1 - y2), b = (x1 - x2) * (y1 - y0);
  if (!(a - b != 0)) return x1;
  const double vertex = x1 - 0.5 * ((x1 - x0) * a - (x1 - x2) * b) / (a - b);
  return std::clamp(vertex, x0, x2);
}

EstimationError ErrorOf(const std::vector<double>& estimates, const std::vector<double>& truths) {
  STEREOBS_CHECK_EQ(estimates.size(), truths.size());
  EstimationError e;
  e.n = static_cast<int64_t>(estimates.size());
  if (e.n < 2) return e;
  const auto n = static_cast<double>(e.n);
  double sum = 0, sum2 = 0, sum4 = 0;
  for (size_t i = 0; i < estimates.size(); ++i) {
    const double d = estimates[i] - truths[i];
    sum += d;
    sum2 += d * d;
    sum4 += d * d * d * d;
  }
  e.bias = sum / n;
  const double var = (sum2 - n * e.bias * e.bias) / (n - 1);
  e.bias_se = std::sqrt(var / n);
  const double mse = sum2 / n;
  e.rmse = std::sqrt(mse);
  // Var(mean of d^2) = (E d^4 - mse^2) / n; RMSE by the delta method.
  const double var_mse = std::max(0.0, sum4 / n - mse * mse) / n;
  e.rmse_se = e.rmse > 0 ? std::sqrt(var_mse) / (2 * e.rmse) : 0;
  return e;
}

MseDifference CompareMse(const std::vector<double>& ea, const std::vector<double>& ta,
                         const std::vector<double>& eb, const std::vector<double>& tb, bool paired,
                         double confidence) {
  STEREOBS_CHECK(ea.size() == ta.size() && eb.size() == tb.size());
  STEREOBS_CHECK(ea.size() >= 2 && eb.size() >= 2);
  MseDifference d;
  d.paired = paired;
  d.confidence = confidence;
  auto squared = [](const std::vector<double>& e, const std::vector<double>& t) {
    std::vector<double> s(e.size());
    for (size_t i = 0; i < e.size(); ++i) s[i] = (e[i] - t[i]) * (e[i] - t[i]);
    return s;
  };
  auto mean_var = [](const std::vector<double>& x) {
    const auto n = static_cast<double>(x.size());
    double m = 0;
    for (double v : x) m += v;
    m /= n;
    double ss = 0;
    for (double v : x) ss += (v - m) * (v - m);
    return std::pair{m, ss / (n - 1)};
  };
  const std::vector<double> a = squared(ea, ta), b = squared(eb, tb);
  if (paired) {
    STEREOBS_CHECK_EQ(a.size(), b.size());
    std::vector<double> diff(a.size());
    for (size_t i = 0; i < a.size(); ++i) diff[i] = a[i] - b[i];
    const auto [m, v] = mean_var(diff);
    d.estimate = m;
    d.standard_error = std::sqrt(v / static_cast<double>(diff.size()));
  } else {
    const auto [ma, va] = mean_var(a);
    const auto [mb, vb] = mean_var(b);
    d.estimate = ma - mb;
    d.standard_error =
        std::sqrt(va / static_cast<double>(a.size()) + vb / static_cast<double>(b.size()));
  }
  const boost::math::normal normal;
  const double z = boost::math::quantile(normal, 0.5 + confidence / 2);
  d.ci_low = d.estimate - z * d.standard_error;
  d.ci_high = d.estimate + z * d.standard_error;
  d.p_value = d.standard_error > 0 ? 2 * boost::math::cdf(boost::math::complement(
                                             normal, std::fabs(d.estimate) / d.standard_error))
                                   : (d.estimate == 0 ? 1.0 : 0.0);
  return d;
}

}  // namespace stereobs::stats
