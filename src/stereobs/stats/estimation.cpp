#include "stereobs/stats/estimation.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <array>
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

BoundRatio MarginalBoundRatio(const FisherInformation& a, const FisherInformation& b, int k,
                              double confidence) {
  BoundRatio r;
  r.confidence = confidence;
  const CramerRaoBound ba = a.Marginal(k), bb = b.Marginal(k);
  if (!ba.bounded || !bb.bounded) return r;
  r.defined = true;
  r.ratio = ba.std_dev / bb.std_dev;
  const double each = 1 - (1 - confidence) / 2;
  const CramerRaoBound wa = a.WithConfidence(each).Marginal(k),
                       wb = b.WithConfidence(each).Marginal(k);
  r.ci_low = wb.ci_high_unbounded ? 0.0 : wa.ci_low / wb.ci_high;
  r.ci_high_unbounded = wa.ci_high_unbounded || !(wb.ci_low > 0);
  r.ci_high = r.ci_high_unbounded ? 0.0 : wa.ci_high / wb.ci_low;
  return r;
}

namespace {

// The cubic Hermite basis on [0, 1] and its derivatives.
struct Hermite {
  double h00, h10, h01, h11, d00, d10, d01, d11;
  explicit Hermite(double t)
      : h00(2 * t * t * t - 3 * t * t + 1),
        h10(t * t * t - 2 * t * t + t),
        h01(-2 * t * t * t + 3 * t * t),
        h11(t * t * t - t * t),
        d00(6 * t * t - 6 * t),
        d10(3 * t * t - 4 * t + 1),
        d01(-6 * t * t + 6 * t),
        d11(3 * t * t - 2 * t) {}
};

}  // namespace

SmoothMeanModel::SmoothMeanModel(std::vector<double> depths, std::vector<Reference> references,
                                 std::vector<double> centres)
    : depths_(std::move(depths)), centres_(std::move(centres)) {
  STEREOBS_CHECK(depths_.size() >= 2 && references.size() == depths_.size());
  for (size_t j = 1; j < depths_.size(); ++j) STEREOBS_CHECK(depths_[j] > depths_[j - 1]);
  m_ = static_cast<int>(references[0].slope.cols());
  STEREOBS_CHECK(m_ >= 1 && static_cast<int>(centres_.size()) == m_);
  const Eigen::Index p = references[0].mean.size(), block = 3 * m_ - 1;
  basis_.resize(p, block * static_cast<Eigen::Index>(depths_.size()));
  for (size_t j = 0; j < references.size(); ++j) {
    const Reference& r = references[j];
    STEREOBS_CHECK(r.mean.size() == p && r.slope.rows() == p && r.slope.cols() == m_ &&
                   r.curvature.rows() == p && r.curvature.cols() == m_ && r.third.rows() == p &&
                   r.third.cols() == m_);
    const Eigen::Index at = block * static_cast<Eigen::Index>(j);
    basis_.col(at) = r.mean;
    basis_.middleCols(at + 1, m_) = r.slope;
    if (m_ > 1) {
      basis_.middleCols(at + 1 + m_, m_ - 1) = r.curvature.rightCols(m_ - 1);
      basis_.middleCols(at + 2 * m_, m_ - 1) = r.third.rightCols(m_ - 1);
    }
  }
}

SmoothMeanModel::Coefficients SmoothMeanModel::CoefficientsAt(const Eigen::VectorXd& theta) const {
  STEREOBS_CHECK_EQ(theta.size(), m_);
  const size_t last = depths_.size() - 1;
  const double d = std::clamp(theta[0], depths_.front(), depths_.back());
  size_t j = 0;
  while (j + 1 < last && d >= depths_[j + 1]) ++j;
  const double span = depths_[j + 1] - depths_[j], t = (d - depths_[j]) / span;
  // Beyond the ends the model is held at the end: no slope in depth there.
  const bool inside = theta[0] >= depths_.front() && theta[0] <= depths_.back();
  const Hermite h(t);
  const Eigen::Index block = 3 * m_ - 1;
  Coefficients out;
  out.first = block * static_cast<Eigen::Index>(j);
  out.c = Eigen::VectorXd::Zero(2 * block);
  out.dc = Eigen::MatrixXd::Zero(2 * block, m_);
  // Block a (0: j, 1: j + 1): [mean, slope 0..m-1, second 1..m-1, third 1..m-1].
  const std::array<double, 2> value = {h.h00, h.h01}, slope = {span * h.h10, span * h.h11},
                              dvalue = {h.d00 / span, h.d01 / span}, dslope = {h.d10, h.d11},
                              w = {1 - t, t}, dw = {-1 / span, 1 / span};
  for (int a = 0; a < 2; ++a) {
    const Eigen::Index at = block * a;
    out.c[at] = value[static_cast<size_t>(a)];
    out.c[at + 1] = slope[static_cast<size_t>(a)];
    if (inside) {
      out.dc(at, 0) = dvalue[static_cast<size_t>(a)];
      out.dc(at + 1, 0) = dslope[static_cast<size_t>(a)];
    }
    for (int k = 1; k < m_; ++k) {
      const double u = theta[k] - centres_[static_cast<size_t>(k)];
      const double wa = w[static_cast<size_t>(a)];
      const double da = dw[static_cast<size_t>(a)];
      const Eigen::Index first = at + 1 + k, second = at + m_ + k, third = at + 2 * m_ - 1 + k;
      out.c[first] = wa * u;
      out.c[second] = wa * u * u / 2;
      out.c[third] = wa * u * u * u / 6;
      out.dc(first, k) = wa;
      out.dc(second, k) = wa * u;
      out.dc(third, k) = wa * u * u / 2;
      if (inside) {
        out.dc(first, 0) = da * u;
        out.dc(second, 0) = da * u * u / 2;
        out.dc(third, 0) = da * u * u * u / 6;
      }
    }
  }
  return out;
}

Eigen::VectorXd SmoothMeanModel::Mean(const Eigen::VectorXd& theta) const {
  const Coefficients c = CoefficientsAt(theta);
  return basis_.middleCols(c.first, c.c.size()) * c.c;
}

MaximumLikelihoodEstimator::MaximumLikelihoodEstimator(
    SmoothMeanModel model, std::vector<std::pair<double, double>> ranges,
    const Eigen::MatrixXd& covariance)
    : model_(std::move(model)), ranges_(std::move(ranges)) {
  const int m = model_.parameters();
  STEREOBS_CHECK(static_cast<int>(ranges_.size()) == m);
  STEREOBS_CHECK_EQ(covariance.rows(), model_.dimension());
  weights_ = Factor(covariance, "the images").solve(model_.basis());
  gram_ = model_.basis().transpose() * weights_;
  gram_ = (gram_ + gram_.transpose()) / 2;
  // The starting grid: depth at an eighth of the reference spacing, 5 values per nuisance.
  std::vector<std::vector<double>> axes(static_cast<size_t>(m));
  const std::vector<double>& depths = model_.depths();
  for (size_t j = 0; j + 1 < depths.size(); ++j)
    for (int s = 0; s < 8; ++s)
      axes[0].push_back(depths[j] + (depths[j + 1] - depths[j]) * s / 8.0);
  axes[0].push_back(depths.back());
  for (int k = 1; k < m; ++k) {
    const auto [lo, hi] = ranges_[static_cast<size_t>(k)];
    for (int s = 0; s < 5; ++s) axes[static_cast<size_t>(k)].push_back(lo + (hi - lo) * s / 4.0);
  }
  std::vector<size_t> at(static_cast<size_t>(m), 0);
  while (true) {
    Eigen::VectorXd theta(m);
    for (int k = 0; k < m; ++k) theta[k] = axes[static_cast<size_t>(k)][at[static_cast<size_t>(k)]];
    grid_.push_back(theta);
    int k = 0;
    while (k < m && ++at[static_cast<size_t>(k)] == axes[static_cast<size_t>(k)].size())
      at[static_cast<size_t>(k++)] = 0;
    if (k == m) break;
  }
}

double MaximumLikelihoodEstimator::LogLikelihood(const Eigen::VectorXd& y,
                                                 const Eigen::VectorXd& theta) const {
  const SmoothMeanModel::Coefficients c = model_.CoefficientsAt(theta);
  const Eigen::Index n = c.c.size();
  return c.c.dot(y.segment(c.first, n)) - 0.5 * c.c.dot(gram_.block(c.first, c.first, n, n) * c.c);
}

Eigen::VectorXd MaximumLikelihoodEstimator::operator()(const Eigen::VectorXd& g) const {
  const Eigen::VectorXd y = weights_.transpose() * g;
  const int m = model_.parameters();
  Eigen::VectorXd theta = grid_.front();
  double best = LogLikelihood(y, theta);
  for (const Eigen::VectorXd& t : grid_) {
    const double l = LogLikelihood(y, t);
    if (l > best) best = l, theta = t;
  }
  auto project = [&](Eigen::VectorXd t) {
    for (int k = 0; k < m; ++k)
      t[k] = std::clamp(t[k], ranges_[static_cast<size_t>(k)].first,
                        ranges_[static_cast<size_t>(k)].second);
    return t;
  };
  for (int iteration = 0; iteration < 50; ++iteration) {
    // Gauss-Newton on the linearized mean: (dmu^T K^-1 dmu) delta = dmu^T K^-1 (g - mu), all in
    // the coefficients: dmu = B dc.
    const SmoothMeanModel::Coefficients c = model_.CoefficientsAt(theta);
    const Eigen::Index n = c.c.size();
    const Eigen::MatrixXd gb = gram_.block(c.first, c.first, n, n);
    const Eigen::MatrixXd normal = c.dc.transpose() * gb * c.dc;
    const Eigen::VectorXd gradient = c.dc.transpose() * (y.segment(c.first, n) - gb * c.c);
    const Eigen::VectorXd delta = normal.ldlt().solve(gradient);
    if (!delta.allFinite()) break;
    bool moved = false;
    for (double scale = 1; scale > 1e-6; scale /= 2) {
      const Eigen::VectorXd next = project(theta + scale * delta);
      const double l = LogLikelihood(y, next);
      if (l > best) {
        moved = (next - theta).cwiseAbs().maxCoeff() > 1e-9;
        best = l;
        theta = next;
        break;
      }
    }
    if (!moved) break;
  }
  return theta;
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

Difference CompareMse(const std::vector<double>& ea, const std::vector<double>& ta,
                      const std::vector<double>& eb, const std::vector<double>& tb, bool paired,
                      double confidence) {
  STEREOBS_CHECK(ea.size() == ta.size() && eb.size() == tb.size());
  STEREOBS_CHECK(ea.size() >= 2 && eb.size() >= 2);
  Difference d;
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
